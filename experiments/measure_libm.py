"""Measure the library functions the setups and kernels call: accuracy/data/libm_errors.json.

For acos, atan2, cos, sin, sqrt and pow, in float16, bfloat16, float32 and float64, on the
numpy and jax backends (rsqrt, XLA's rewrite of x / sqrt(z), on jax only), ``accuracy.libm.measure`` finds the worst error against mpmath
(every input of float16 and bfloat16, every pair in atan2's domain; every float32 for
acos, cos, sin and rsqrt, by a float64 screen; 2^20 seeded arguments for float32 atan2 and sqrt,
2^18 in float64), and ``accuracy.libm.declare`` adds the documented
worst cases and the bound an analysis should use (``declared_ulps``,
``declared_abs_floor``). One record per (function, dtype, backend), with the machine and
versions they were measured on. Run::

    python experiments/measure_libm.py            # 15-60 min on 2 cores (the float32 screens)
    python experiments/measure_libm.py --functions cos --dtypes float32    # one part
    python experiments/measure_libm.py --quick --out /tmp/libm.json    # seconds: a smoke test

The file keeps one measurement a machine (schema 2: ``"measurements"``, each with its
machine, date, config and records): numpy's loops dispatch on the CPU's features, so a
measurement holds for the implementation it was made on (``libm.implementation``), and an
analysis reads the one made on the implementation it runs (``libm.declared_ulps``; the
documented worst cases + 1 ulp where none was). Writing to a file that exists merges:
the new records replace those of the measurement made on the same implementations (a
partial run, ``--functions``/``--dtypes``, replaces just its records), or are appended
as another machine's measurement.

``--quick`` samples every format and strides the atan2 grid: its records are not
exhaustive and must not replace the committed file (refused there).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path


from accuracy import libm, provenance
from accuracy.dtypes import DTYPES

CPU_FLAGS = ("avx2", "fma", "f16c", "avx512f", "avx512bw", "avx512dq", "avx512vl", "avx512_fp16",
             "avx512_bf16")


@dataclass(frozen=True)
class Config:
    functions: tuple = tuple(libm.FUNCTIONS)
    dtypes: tuple = DTYPES
    backends: tuple = libm.BACKENDS
    samples_float32: int = libm.SAMPLES["float32"]
    samples_float64: int = libm.SAMPLES["float64"]
    exhaustive_16bit: bool = True      # False: sample float16 and bfloat16 too (quick)
    samples_16bit: int = 1 << 12
    grid_y_stride: int = 1             # atan2 in 16-bit formats: every y (1) or every n-th
    exhaustive_float32: bool = True    # every float32 for libm.EXHAUSTIVE_FLOAT32 (minutes each)
    seed: int = 0


QUICK = Config(samples_float32=1 << 12, samples_float64=1 << 10, exhaustive_16bit=False, grid_y_stride=64,
               exhaustive_float32=False)


def machine() -> dict:
    """The facts the numbers depend on: CPU features (numpy's loops and XLA dispatch on
    them), libraries, flags."""
    from accuracy.bench import machine as probe       # the one place /proc/cpuinfo is read

    flags = set(probe.cpu_flags())
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
        dispatch = sorted(k for k, v in features.items() if v and k.startswith("AVX512"))
    except ImportError:
        dispatch = None
    import jax

    model = probe.cpu_model()
    return {"platform": f"{platform.system()} {platform.machine()}", "cpu": model,
            "cpu_flags": {f: f in flags for f in CPU_FLAGS}, "numpy_avx512_dispatch": dispatch,
            "libc": " ".join(platform.libc_ver()), "jax_backend": jax.default_backend(),
            "xla_flags": os.environ.get("XLA_FLAGS", ""), "versions": provenance.versions(),
            **provenance.git_state()}


def run(cfg: Config, log=print) -> dict:
    t0 = time.perf_counter()
    records = []
    for fn in cfg.functions:
        for dt in cfg.dtypes:
            samples = None
            if dt == "float32":
                samples = cfg.samples_float32
            elif dt == "float64":
                samples = cfg.samples_float64
            elif not cfg.exhaustive_16bit and not (fn == "atan2" and cfg.grid_y_stride > 1):
                samples = cfg.samples_16bit
            t = time.perf_counter()
            backends = tuple(b for b in cfg.backends if b in libm.FUNCTIONS[fn].backends)
            out = libm.measure_backends(fn, dt, backends, samples=samples, seed=cfg.seed,
                                        grid_y_stride=cfg.grid_y_stride,
                                        exhaustive_float32=cfg.exhaustive_float32)
            for b in backends:
                rec = libm.declare(out[b])
                records.append(rec)
                log(f"{fn:6s} {dt:9s} {b:6s} n={rec['n_inputs']:>10d} exhaustive={str(rec['exhaustive']):5s} "
                    f"max_ulps_normal={rec['max_ulps_normal']:.4f} max_ulps={rec['max_ulps']:.4g} "
                    f"declared={rec['declared_ulps']:.4f} floor={rec['declared_abs_floor']:.3g}")
            log(f"        ({time.perf_counter() - t:.1f} s)")
    return {"generated_by": "experiments/measure_libm.py", "config": dataclasses.asdict(cfg),
            "date": datetime.date.today().isoformat(), "seconds": round(time.perf_counter() - t0, 1),
            "machine": machine(), "records": records}


UNIT = ("ulps of the exact value: |computed - exact| / 2^(max(floor(log2|exact|), emin) - p + 1); "
        "0.5 = correctly rounded")
BOUND = ("|computed - exact| <= declared_ulps ulp(exact) where every argument and the exact "
         "result are normal or zero; + declared_abs_floor where one is subnormal")


def _key(r):
    return (r["function"], r["dtype"], r["backend"])


def same_implementations(a: dict, b: dict) -> bool:
    """Whether two measurements were made on the same implementations: they share a record
    (function, format, backend; a measurement in the file is whole, so a run always does)
    and every record they share names the same known ``implementation`` (one that cannot
    be told, None, is no evidence)."""
    ia = {_key(r): r.get("implementation") for r in a["records"]}
    shared = [(ia[_key(r)], r.get("implementation")) for r in b["records"] if _key(r) in ia]
    if not shared:
        # a function measured for the first time (rsqrt, 2026-12-25): jax's implementation
        # names no function (jax, jaxlib, the C library, the CPU's flags), so the records of
        # its format on jax tell whether the machine is the same
        by_jax = {r["dtype"]: r.get("implementation") for r in a["records"] if r["backend"] == "jax"}
        shared = [(by_jax[r["dtype"]], r.get("implementation")) for r in b["records"]
                  if r["backend"] == "jax" and r["dtype"] in by_jax]
    # the new record may name more than the old one (rsqrt's names the CPU model since
    # 2026-12-25): what the old one names must agree
    return bool(shared) and all(x is not None and y is not None and all(y.get(k) == v for k, v in x.items())
                                for x, y in shared)


def _complete(meas: dict) -> bool:
    keys = {_key(r) for r in meas["records"]}
    return all((f, d, b) in keys for f, fn in libm.FUNCTIONS.items() for d in DTYPES for b in fn.backends)


def merge(old: dict | None, new: dict) -> dict:
    """The schema-2 file with the measurement ``new`` in it: its records replace those of
    the measurement made on the same implementations (the rest of it kept), or it is
    appended as another machine's, which needs a whole run (every function, format and
    backend: an analysis on that machine reads every record from it). ``old`` of schema 1
    is read as one measurement."""
    kept = libm.measurements(old) if old else []
    for i, meas in enumerate(kept):
        if same_implementations(meas, new):
            by_key = {_key(r): r for r in meas["records"]}
            by_key.update({_key(r): r for r in new["records"]})
            full = {_key(r) for r in meas["records"]} <= {_key(r) for r in new["records"]}
            merged = dict(new if full else meas, records=list(by_key.values()))
            if not full:
                merged["partial_updates"] = meas.get("partial_updates", []) + [
                    {"date": new["date"], "config": new["config"], "seconds": new["seconds"],
                     "git_commit": new["machine"].get("git_commit")}]
            kept[i] = merged
            break
    else:
        if not _complete(new):
            raise ValueError("a partial run (--functions, --dtypes) updates a machine's measurement; this "
                             "machine has none in the file yet: measure every function, format and backend")
        kept.append(new)
    return {"schema": 2, "unit": UNIT, "bound": BOUND, "measurements": kept}


def write(data: dict, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    with os.fdopen(fd, "w") as fh:
        json.dump(data, fh, indent=1, allow_nan=False)
        fh.write("\n")
    os.chmod(tmp, provenance.file_mode())
    os.replace(tmp, path)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=libm.DATA, help=f"where to write (default {libm.DATA})")
    ap.add_argument("--quick", action="store_true", help="small samples, strided atan2 grid (a smoke test)")
    ap.add_argument("--functions", default=None,
                    help=f"comma-separated subset of {','.join(libm.FUNCTIONS)} (merged into --out)")
    ap.add_argument("--dtypes", default=None, help=f"comma-separated subset of {','.join(DTYPES)}")
    args = ap.parse_args(argv)
    if args.quick and args.out.resolve() == libm.DATA.resolve():
        ap.error("--quick records are not exhaustive: give --out elsewhere, not the committed file")
    cfg = QUICK if args.quick else Config()
    for name, valid in (("functions", libm.FUNCTIONS), ("dtypes", DTYPES)):
        chosen = getattr(args, name)
        if chosen is not None:
            items = tuple(x.strip() for x in chosen.split(",") if x.strip())
            bad = [x for x in items if x not in valid]
            if bad or not items:
                ap.error(f"--{name}: unknown {', '.join(bad) or '(none given)'}; valid: {', '.join(valid)}")
            cfg = dataclasses.replace(cfg, **{name: items})
    old = json.loads(args.out.read_text()) if args.out.exists() else None
    new = run(cfg)
    data = merge(old, new)
    path = write(data, args.out)
    print(f"wrote {path} ({len(new['records'])} records measured, {new['seconds']} s; "
          f"{len(data['measurements'])} measurement(s) in the file)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
