"""``accuracy bench``: how fast every method and ground truth run, against the machine's floor.

    accuracy bench [--quick] [--json FILE] [--markdown FILE] [--methods a,b]
                   [--backends jax,numpy] [--dtypes float32,...] [--scanlines S] [--k K]
    accuracy bench --report FILE.json [--markdown FILE]     (tables from an earlier run)

In one run, on a grid of S scanlines x (k+1) samples (default 4096 x 1025, ``--quick``
256 x 129):

- floors: the time to write an output of the same shape and dtype - jitted ``full``
  into a fresh buffer (the regime every kernel is in: it writes a fresh output), in
  rounds interleaved with numpy's ``fill`` ("fresh") and back to back ("hot": the
  allocator hands the same memory back, still in cache); into a donated buffer, back to
  back ("warm"); the same after 512 MB of other memory traffic ("cold"); and numpy's
  ``fill`` into a preallocated array;
- every method x backend x dtype: the compiled pipeline (``shading.pipeline``: setup,
  kernel, fallback) after warm-up and compilation, median over repeated runs, each run
  on the next of several input sets (so that no run finds its inputs in cache), rounds
  interleaved across methods so that a shared machine's load falls on all alike; then
  (jax) the same runs back to back ("hot"), against the hot floor; and
  ``accuracy.shade`` end to end (input checks, host copy) beside it.
  ``floor_ratio`` is interleaved over the interleaved fresh floor, ``floor_ratio_hot``
  back to back over back to back: each compares like with like. Between interleaved
  runs the other programs' outputs (16.8 MB each at the default size) push this one's
  out of the caches, the floor's included, so ``floor_ratio`` can be below 1 where a
  kernel writes its output in a more cache-friendly order than XLA's fill;
- scaling: seconds against k and against S, with the fitted exponent of a power law;
- the paper's inner-loop argument: De Moivre's six multiplies against Phong's square
  root and division, as measured;
- ground truth (``accuracy.truth``) in pixels a second on one core, fast and plain;
- memory: the peak resident memory of a sweep streamed in chunks, at two sizes.

The benchmark is a measurement, not a test: nothing here asserts a time.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import native

RECORD_FIELDS = ("method", "backend", "dtype", "scanlines", "k", "seconds", "pixels_per_second",
                 "floor_ratio")
COLD_BYTES = 512 * 2 ** 20


@dataclass(frozen=True)
class BenchConfig:
    scanlines: int = 4096
    k: int = 1024
    repeats: int = 9
    input_sets: int = 3
    methods: tuple = ()
    backends: tuple = ("jax", "numpy")
    dtypes: tuple = ("float32", "float64", "float16", "bfloat16")
    numpy_repeats: int = 3
    # the largest outputs (4096 x 1537, 6144 x 1025 float32: 25 MB) stay below 32 MB, glibc's
    # largest mmap threshold: past it every fresh output is new pages that fault in (at
    # k = 2048 or 8192 scanlines the fitted line missed its last point by 60 %)
    scaling_k: tuple = (128, 256, 512, 1024, 1536)
    scaling_s: tuple = (512, 1024, 2048, 4096, 6144)
    scaling_methods: tuple = ("demoivre", "phong")
    truth_methods: tuple = ("demoivre", "slerp", "chebyshev")
    truth_scanlines: int = 256
    truth_plain_scanlines: int = 8
    truth_k: int = 1024
    truth_digits: int = 50
    truth_repeats: int = 5
    cold_bytes: int = COLD_BYTES
    seed: int = 0


QUICK = dict(scanlines=256, k=128, repeats=3, input_sets=2, numpy_repeats=1,
             scaling_k=(32, 64, 128), scaling_s=(64, 128, 256), truth_scanlines=8,
             truth_plain_scanlines=1, truth_k=64, truth_repeats=1, cold_bytes=32 * 2 ** 20)


# -- the machine --------------------------------------------------------------------------

def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _cpu_flags() -> list:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = line.split(":", 1)[1].split()
                return sorted(f for f in flags if f.startswith(("avx", "fma")))
    except OSError:
        pass
    return []


def _git_commit() -> str | None:
    try:
        root = Path(__file__).resolve().parents[1]
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                             timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def environment() -> dict:
    """Machine, versions and flags: every results file carries them."""
    import jax
    import jaxlib
    import mpmath

    from . import __version__

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count()
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": {"cpu": _cpu_model(), "cores": os.cpu_count(), "usable_cores": affinity,
                    "simd": _cpu_flags(), "platform": platform.platform(),
                    "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
                    "jax_devices": [str(d) for d in jax.devices()]},
        "versions": {"python": platform.python_version(), "accuracy": __version__, "jax": jax.__version__,
                     "jaxlib": jaxlib.__version__, "numpy": np.__version__, "mpmath": mpmath.__version__,
                     "mpmath_backend": mpmath.libmp.BACKEND},
        "git_commit": _git_commit(),
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "native": native.describe(),
    }


# -- timing -------------------------------------------------------------------------------

def _block(x):
    import jax

    return jax.block_until_ready(x)


def _inputs(cfg: BenchConfig, scanlines: int, n_sets: int):
    from . import samples

    sets = []
    for j in range(n_sets):
        na, nb, light, _ = samples.scanlines(scanlines, seed=cfg.seed + 1000 * j + scanlines)
        sets.append((na, nb, light))
    return sets


class Interleaved:
    """Candidates timed in rounds, one run of each a round, so that load falls on all alike."""

    def __init__(self):
        self.cands = {}     # name -> (callable that runs once and blocks, list of seconds)

    def add(self, name, once):
        once()                                # compile and warm up
        once()
        self.cands[name] = (once, [])

    def run(self, rounds: int):
        faults = {name: [] for name in self.cands}
        for _ in range(rounds):
            for name, (once, times) in self.cands.items():
                f0 = _minor_faults()
                t0 = time.perf_counter()
                once()
                times.append(time.perf_counter() - t0)
                faults[name].append(_minor_faults() - f0)
        return {name: _stats(times, faults[name]) for name, (_, times) in self.cands.items()}


def _minor_faults() -> int:
    """Page faults of this process so far (a fresh output in new pages faults once a page)."""
    try:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    except (ImportError, OSError):
        return 0


def back_to_back(once, runs: int) -> dict:
    """``once`` run ``runs`` times in a row (after one untimed run): the hot regime."""
    once()
    times, faults = [], []
    for _ in range(runs):
        f0 = _minor_faults()
        t0 = time.perf_counter()
        once()
        times.append(time.perf_counter() - t0)
        faults.append(_minor_faults() - f0)
    return _stats(times, faults)


FAULTED = 64      # page faults above which a run counts as faulted (16.8 MB is 4100 pages)


def _stats(times, faults=None) -> dict:
    """Median and fastest run; with ``faults``, how many runs faulted and the median of the rest.

    This machine pages out memory that has not been touched for a while (the kernel's
    DAMON with a pageout scheme was on, /sys/kernel/mm/damon), so now and then a fresh
    output lands in pages that fault in on first write, one 4 KB page at a time: 4100
    faults and about 3 ms for 16.8 MB, in any program, the floor's included. The plain
    median is the figure; the fault-free median says what the program costs without.
    """
    t = np.asarray(times, np.float64)
    st = {"seconds": float(np.median(t)), "seconds_min": float(t.min()), "runs": int(t.size)}
    if faults is not None:
        f = np.asarray(faults, np.float64)
        clean = t[f <= FAULTED]
        st["page_faults"] = float(np.median(f))          # a run's minor faults, median
        st["runs_faulted"] = int((f > FAULTED).sum())
        st["seconds_fault_free"] = float(np.median(clean)) if clean.size else None
    return st


def _rotating(run, argsets, block=True):
    state = {"i": 0}

    def once():
        a = argsets[state["i"] % len(argsets)]
        state["i"] += 1
        out = run(*a)
        if block:
            _block(out)
        return out

    return once


# -- floors -------------------------------------------------------------------------------

def _touch(buf):
    """Stream ``buf`` through the caches (read and write), evicting what was there."""
    buf += 1.0


def fresh_floor(shape, dtype: str):
    """A callable that writes a fresh jitted ``full`` of ``shape`` and ``dtype`` and blocks."""
    import jax
    import jax.numpy as jnp

    from . import backends
    from .dtypes import resolve

    fmt = resolve(dtype)
    with backends.precision_scope(fmt):
        fresh = jax.jit(lambda x: jnp.full(shape, x, fmt.np_dtype))
        vals = [jnp.asarray(v, fmt.np_dtype) for v in (1.0, 2.0, 3.0)]
    state = {"i": 0}

    def once():
        state["i"] += 1
        with backends.precision_scope(fmt):
            _block(fresh(vals[state["i"] % 3]))
    return once


def floors(shape, dtype: str, cfg: BenchConfig) -> dict:
    """Seconds to write an array of ``shape`` and ``dtype``, in four regimes (see module doc)."""
    import jax
    import jax.numpy as jnp

    from . import backends
    from .dtypes import resolve

    fmt = resolve(dtype)
    res = {}
    once_fresh = fresh_floor(shape, dtype)
    with backends.precision_scope(fmt):
        donated = jax.jit(lambda buf, x: jnp.full_like(buf, x), donate_argnums=0)
        vals = [jnp.asarray(v, fmt.np_dtype) for v in (1.0, 2.0, 3.0)]
        state = {"buf": jnp.zeros(shape, fmt.np_dtype), "i": 0}

        def once_warm():
            state["i"] += 1
            state["buf"] = donated(state["buf"], vals[state["i"] % 3])
            _block(state["buf"])

        host = np.empty(shape, fmt.np_dtype)

        def once_numpy():
            state["i"] += 1
            host.fill(state["i"] % 3)

        bench = Interleaved()
        bench.add("fresh", once_fresh)
        bench.add("numpy", once_numpy)
        got = bench.run(max(cfg.repeats, 5))
        got["hot"] = back_to_back(once_fresh, max(cfg.repeats, 5))
        got["warm"] = back_to_back(once_warm, max(cfg.repeats, 5))
        evict = np.zeros(cfg.cold_bytes // 8)
        cold = []
        for _ in range(max(cfg.repeats // 2, 3)):
            _touch(evict)
            t0 = time.perf_counter()
            once_warm()
            cold.append(time.perf_counter() - t0)
        got["cold"] = _stats(cold)
    for name, st in got.items():
        res[name] = st
    return res


# -- methods ------------------------------------------------------------------------------

def _pixels(scanlines, k):
    return scanlines * (k + 1)


def _record(method, backend, dtype, scanlines, k, st, floor, extra=None) -> dict:
    px = _pixels(scanlines, k)
    rec = {"method": method, "backend": backend, "dtype": dtype, "scanlines": scanlines, "k": k,
           "seconds": st["seconds"], "seconds_min": st["seconds_min"], "runs": st["runs"],
           "pixels_per_second": px / st["seconds"]}
    if floor:
        rec["floor_seconds"] = floor["fresh"]["seconds"]
        rec["floor_ratio"] = st["seconds"] / floor["fresh"]["seconds"]
        rec["floor_ratio_of_minima"] = st["seconds_min"] / floor["fresh"]["seconds_min"]
        rec["floor_ratio_cold"] = st["seconds"] / floor["cold"]["seconds"]
        a, b = st.get("seconds_fault_free"), floor["fresh"].get("seconds_fault_free")
        rec["floor_ratio_fault_free"] = a / b if a and b else None
        if "seconds_hot" in (extra or {}) and "hot" in floor:
            rec["floor_ratio_hot"] = extra["seconds_hot"] / floor["hot"]["seconds"]
            a, b = extra.get("seconds_hot_fault_free"), floor["hot"].get("seconds_fault_free")
            rec["floor_ratio_hot_fault_free"] = a / b if a and b else None
    else:
        rec["floor_ratio"] = None
    rec.update(extra or {})
    return rec


def kernel_program(method: str, k: int, dtype: str, cfg: BenchConfig, scanlines: int):
    """A recurrence's kernel alone, compiled, on seeded per-scanline fields: (run, argsets).

    The fields are what the pipeline's setup hands the kernel (wa, wt of shape (1, S);
    cos_phi, sin_phi, sin_half_phi of shape (S,)), from angles phi uniform in (0, pi/k)
    and weights uniform in (-1, 1): the kernel's work without the setup's acos, sin and
    cos (the issue's "lax.scan + vmap De Moivre at about 3x the floor" was this).
    """
    import jax
    import jax.numpy as jnp

    from . import backends, methods
    from .dtypes import resolve

    meth, fmt = methods.resolve(method), resolve(dtype)
    bk = backends.resolve("jax")
    rng = np.random.default_rng(cfg.seed + 77)
    argsets = []
    with backends.precision_scope(fmt):
        fn = jax.jit(lambda *a: meth.kernel(*a, k, bk=bk, fmt=fmt))
        for _ in range(cfg.input_sets):
            phi = rng.uniform(0, np.pi / k, scanlines)
            f = {"wa": rng.uniform(-1, 1, (1, scanlines)), "wt": rng.uniform(-1, 1, (1, scanlines)),
                 "cos_phi": np.cos(phi), "sin_phi": np.sin(phi), "sin_half_phi": np.sin(phi / 2)}
            argsets.append(tuple(jnp.asarray(f[name], fmt.np_dtype) for name in meth.inputs))

    def run(*a):
        with backends.precision_scope(fmt):
            return fn(*a)
    return run, argsets


def time_methods(cfg: BenchConfig, methods_, dtype: str, backend: str, floor, log) -> list:
    from . import shading
    from .methods import METHODS

    sets = _inputs(cfg, cfg.scanlines, cfg.input_sets)
    S, k = cfg.scanlines, cfg.k
    bench = Interleaved()
    ends = {}
    kernels = [m for m in methods_ if backend == "jax" and METHODS[m].recurrence]
    if backend == "jax":
        # the floor again, as one more candidate of the same rounds: every ratio compares
        # runs that the same traffic went through (the standalone floors are for reference)
        bench.add("floor", fresh_floor((1, S, k + 1), dtype))
    for m in methods_:
        pipes = [shading.pipeline(m, *s, k, dtype=dtype, backend=backend) for s in sets]
        run = pipes[0][0]
        bench.add(m, _rotating(run, [p[1] for p in pipes], block=backend == "jax"))
        ends[m] = (lambda m=m: [shading.shade(m, *s, k, dtype=dtype, backend=backend) for s in sets[:1]])
        if m in kernels:
            bench.add(f"{m}/kernel", _rotating(*kernel_program(m, k, dtype, cfg, S)))
            if m in native.METHODS and native.wanted() and dtype in native.dtypes():
                # the same pipeline with the recurrence as an XLA loop
                xla = [shading.pipeline(m, *s, k, dtype=dtype, backend=backend, native=False) for s in sets]
                bench.add(f"{m}/xla", _rotating(xla[0][0], [p[1] for p in xla]))
    rounds = cfg.repeats if backend == "jax" else cfg.numpy_repeats
    got = bench.run(rounds)
    hot = {name: back_to_back(bench.cands[name][0], rounds) for name in bench.cands} if backend == "jax" else {}
    if backend == "jax":
        floor = dict(floor, fresh=got["floor"], hot=hot["floor"])
    recs = []
    for m in methods_:
        e2e = Interleaved()
        e2e.cands["shade"] = (ends[m], [])
        ends[m]()
        st_e2e = e2e.run(max(1, min(3, rounds)))["shade"]
        floor_b = floor if backend == "jax" else _numpy_floor(floor)
        extra = {"seconds_shade": st_e2e["seconds"], "timed": "shading.pipeline"}
        extra.update(page_faults=got[m].get("page_faults"), runs_faulted=got[m].get("runs_faulted"),
                     seconds_fault_free=got[m].get("seconds_fault_free"))
        if m in hot:
            extra.update(seconds_hot=hot[m]["seconds"], seconds_hot_min=hot[m]["seconds_min"],
                         page_faults_hot=hot[m].get("page_faults"), runs_faulted_hot=hot[m].get("runs_faulted"),
                         seconds_hot_fault_free=hot[m].get("seconds_fault_free"))
        if m in kernels:
            kin, khot = got[f"{m}/kernel"], hot[f"{m}/kernel"]
            ratio = lambda a, b: a / b if a and b else None  # noqa: E731
            extra.update(kernel_seconds=kin["seconds"], kernel_seconds_hot=khot["seconds"],
                         kernel_floor_ratio=kin["seconds"] / floor["fresh"]["seconds"],
                         kernel_floor_ratio_hot=khot["seconds"] / floor["hot"]["seconds"],
                         kernel_floor_ratio_fault_free=ratio(kin.get("seconds_fault_free"),
                                                             floor["fresh"].get("seconds_fault_free")),
                         kernel_floor_ratio_hot_fault_free=ratio(khot.get("seconds_fault_free"),
                                                                 floor["hot"].get("seconds_fault_free")),
                         kernel_runs_faulted=kin.get("runs_faulted"))
            if f"{m}/xla" in got:        # the pipeline with the recurrence as an XLA loop
                xin = got[f"{m}/xla"]
                extra.update(xla_loop_seconds=xin["seconds"], xla_loop_seconds_fault_free=xin.get("seconds_fault_free"),
                             native_speedup=ratio(xin.get("seconds_fault_free"), got[m].get("seconds_fault_free")))
        rec = _record(m, backend, dtype, S, k, got[m], floor_b, extra)
        recs.append(rec)
        log(_row(rec))
    return recs


def _numpy_floor(floor):
    """The numpy backend writes with numpy: its floor is numpy's fill, in every column."""
    if not floor:
        return floor
    f = dict(floor)
    f["fresh"] = f["numpy"]
    return f


# -- scaling ------------------------------------------------------------------------------

def fit_exponent(sizes, seconds) -> dict:
    """Power law and straight line through (size, seconds).

    ``exponent``: least-squares slope of log(seconds) on log(size) (and over the upper
    half of the sizes). A cost that is linear with a fixed part, a + b size (the
    per-scanline setup is fixed in k), has a power-law exponent below 1 over a range
    where a matters, so the straight line is fitted too (weighted by 1/seconds, i.e.
    relative residuals): ``fixed_seconds`` a, ``seconds_per_unit`` b, and
    ``max_rel_residual``, the largest relative miss of a + b size.
    """
    sz, sec = np.asarray(sizes, float), np.asarray(seconds, float)
    x, y = np.log(sz), np.log(sec)
    slope, icpt = np.polyfit(x, y, 1)
    hi = slice(len(x) // 2, None)
    slope_hi = np.polyfit(x[hi], y[hi], 1)[0] if len(x[hi]) >= 2 else slope
    A = np.stack([np.ones_like(sz), sz], axis=1) / sec[:, None]
    (a, b), *_ = np.linalg.lstsq(A, np.ones_like(sec), rcond=None)
    resid = np.abs(a + b * sz - sec) / sec
    return {"exponent": float(slope), "exponent_upper_half": float(slope_hi), "fixed_seconds": float(a),
            "seconds_per_unit": float(b), "max_rel_residual": float(resid.max())}


def scaling(cfg: BenchConfig, log) -> dict:
    from . import shading

    out = {}
    for m in cfg.scaling_methods:
        for axis, values in (("k", cfg.scaling_k), ("scanlines", cfg.scaling_s)):
            bench = Interleaved()
            for v in values:
                S, k = (cfg.scanlines, v) if axis == "k" else (v, cfg.k)
                sets = _inputs(cfg, S, 2)
                pipes = [shading.pipeline(m, *s, k, dtype="float32") for s in sets]
                bench.add(v, _rotating(pipes[0][0], [p[1] for p in pipes]))
            # twice the rounds: the largest outputs (25 MB) fault in on about half the runs
            # (see _stats), and a line through five medians is judged on each of them
            got = bench.run(2 * cfg.repeats)
            # fault-free medians where there are some (see _stats), else all runs
            secs = [got[v]["seconds_fault_free"] or got[v]["seconds"] for v in values]
            fit = fit_exponent(values, secs)
            out[f"{m}/{axis}"] = {"method": m, "axis": axis, "values": list(values), "seconds": secs,
                                  "runs_faulted": [got[v]["runs_faulted"] for v in values],
                                  "fixed": {"scanlines": cfg.scanlines} if axis == "k" else {"k": cfg.k},
                                  **fit}
            log(f"  scaling {m} vs {axis}: exponent {fit['exponent']:.3f} "
                f"(upper half {fit['exponent_upper_half']:.3f})")
    return out


# -- ground truth -------------------------------------------------------------------------

def time_truth(cfg: BenchConfig, log) -> list:
    """Ground truth's throughput: each method, fast path and plain mpmath, timed
    ``truth_repeats`` times in interleaved rounds; the records carry the medians.

    One thread of Python: pixels per CPU second is the rate of one core. It is not free
    of the machine's other load, since a virtual core whose physical core is busy with
    another thread runs slower per CPU second (seen here: 0.77 M against 1.1-1.5 M px per
    CPU second in other runs), hence the medians and the per-run rates beside them.
    """
    import mpmath

    from . import truth

    prec = mpmath.libmp.dps_to_prec(cfg.truth_digits)
    cases = [(m, fast, S) for m in cfg.truth_methods
             for fast, S in ((True, cfg.truth_scanlines), (False, cfg.truth_plain_scanlines))]
    inputs_ = {S: _inputs(cfg, S, 1)[0] for _, _, S in cases}
    runs = {c: [] for c in cases}
    for _ in range(max(1, cfg.truth_repeats)):
        for c in cases:
            m, fast, S = c
            na, nb, light = inputs_[S]
            t0, c0 = time.perf_counter(), time.process_time()
            truth.shade(m, na, nb, light, cfg.truth_k, prec=prec, fast=fast)
            runs[c].append((time.perf_counter() - t0, time.process_time() - c0))
    recs = []
    for c in cases:
        m, fast, S = c
        px = _pixels(S, cfg.truth_k)
        wall, cpu = (np.array(v) for v in zip(*runs[c]))
        rec = {"method": m, "fast": fast, "digits": cfg.truth_digits, "prec_bits": prec,
               "scanlines": S, "k": cfg.truth_k, "runs": len(wall),
               "seconds": float(np.median(wall)), "cpu_seconds": float(np.median(cpu)),
               "pixels_per_second": float(px / np.median(wall)),
               "pixels_per_cpu_second": float(px / np.median(cpu)),
               "pixels_per_cpu_second_runs": [float(px / t) for t in cpu], "processes": 1}
        recs.append(rec)
        log(f"  truth {m:<10} {'fast ' if fast else 'plain'} {cfg.truth_digits} digits: "
            f"{rec['pixels_per_second']:>12,.0f} px/s wall, {rec['pixels_per_cpu_second']:>12,.0f} "
            f"px per CPU second (one core; median of {len(wall)})")
    return recs


# -- memory -------------------------------------------------------------------------------

def stream(method: str, total: int, chunk: int, k: int, dtype: str = "float32", seed: int = 0) -> dict:
    """Shade ``total`` scanlines ``chunk`` at a time, keeping only a running reduction.

    The shape of every sweep: inputs drawn per chunk, one compiled program (the chunk
    shape never changes), results reduced before the next chunk. Returns the reduction
    and this process's peak resident memory.
    """
    import resource

    from . import samples, shading

    worst, done, i = 0.0, 0, 0
    while done < total:
        n = min(chunk, total - done)
        na, nb, light, _ = samples.scanlines(chunk, seed=seed + i)    # a last short chunk is cut
        out = shading.shade(method, na, nb, light, k, dtype=dtype)[:n]
        worst = max(worst, float(np.abs(out.astype(np.float64)).max()))
        done, i = done + n, i + 1
        del out
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"max_abs": worst, "chunks": i, "peak_rss_bytes": int(peak_kb) * 1024}


def memory(cfg: BenchConfig, log, method="demoivre", chunk=None, multiples=(2, 8)) -> list:
    """Peak memory of a streamed sweep at two sizes, each in a fresh process."""
    chunk = chunk or cfg.scanlines
    recs = []
    for mult in multiples:
        code = ("import json, sys; from accuracy.bench import stream; "
                f"print(json.dumps(stream({method!r}, {mult * chunk}, {chunk}, {cfg.k})))")
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=1800)
        if proc.returncode != 0:
            raise RuntimeError(f"memory probe failed: {proc.stderr[-2000:]}")
        got = json.loads(proc.stdout.strip().splitlines()[-1])
        rec = {"method": method, "scanlines": mult * chunk, "chunk": chunk, "k": cfg.k,
               "peak_rss_bytes": got["peak_rss_bytes"], "chunks": got["chunks"],
               "output_bytes_if_held": mult * chunk * (cfg.k + 1) * 4}
        recs.append(rec)
        log(f"  memory: {mult * chunk} scanlines in chunks of {chunk}: peak RSS "
            f"{rec['peak_rss_bytes'] / 2 ** 20:.0f} MiB (the whole output would be "
            f"{rec['output_bytes_if_held'] / 2 ** 20:.0f} MiB)")
    return recs


# -- report -------------------------------------------------------------------------------

def _row(rec) -> str:
    fr = rec.get("floor_ratio")
    frs = "   -  " if fr is None else f"{fr:6.2f}"
    frh = rec.get("floor_ratio_hot")
    frc = rec.get("floor_ratio_cold")
    extra = "" if frc is None else f"  cold {frc:6.2f}"
    if frh is not None:
        extra += f"  hot {rec['seconds_hot'] * 1e3:7.2f} ms x {frh:5.2f}"
    if rec.get("kernel_seconds") is not None:
        extra += (f"  kernel {rec['kernel_seconds'] * 1e3:.2f} ms x {rec['kernel_floor_ratio']:.2f} "
                  f"(hot x {rec['kernel_floor_ratio_hot']:.2f})")
    if rec.get("native_speedup") is not None:
        extra += f"  XLA loop {rec['xla_loop_seconds'] * 1e3:.2f} ms (native x {rec['native_speedup']:.1f})"
    if rec.get("floor_ratio_fault_free") is not None:
        extra += f"  fault-free x {rec['floor_ratio_fault_free']:.2f}"
    if rec.get("runs_faulted") is not None:
        extra += f"  faulted {rec['runs_faulted']}/{rec['runs']}"
    return (f"  {rec['method']:<16} {rec['backend']:<6} {rec['dtype']:<9} {rec['seconds'] * 1e3:9.2f} ms "
            f"{rec['pixels_per_second'] / 1e6:9.1f} Mpx/s  floor x{frs}{extra}")


def inner_loop(records) -> list:
    """De Moivre against Phong, per backend and dtype, from the method records."""
    out = []
    by = {(r["method"], r["backend"], r["dtype"]): r for r in records}
    for (m, b, d), r in sorted(by.items()):
        if m != "demoivre" or ("phong", b, d) not in by:
            continue
        p = by[("phong", b, d)]
        out.append({"backend": b, "dtype": d, "demoivre_seconds": r["seconds"], "phong_seconds": p["seconds"],
                    "demoivre_over_phong": r["seconds"] / p["seconds"],
                    "faster": "demoivre" if r["seconds"] < p["seconds"] else "phong"})
    return out


def _targets(result: dict) -> list:
    """The issue's targets, each with the measured value beside it (met or not)."""
    from .methods import METHODS

    c = result["config"]
    by = {(r["method"], r["backend"], r["dtype"]): r for r in result["records"]}
    rows = []

    def add(what, target, value, ok):
        rows.append(f"| {what} | {target} | {value} | {ok if isinstance(ok, str) else ('met' if ok else 'not met')} |")

    def mm(r):
        return f"; min/min {r['floor_ratio_of_minima']:.2f}" if r.get("floor_ratio_of_minima") else ""

    def judged(r, key):
        """The fault-free ratio where there is one (see _stats), else the plain one."""
        ff = r.get(f"{key}_fault_free")
        return (ff, "fault-free") if ff is not None else (r.get(key), "all runs")

    def cell(r, prefix, faulted):
        inter, how = judged(r, f"{prefix}floor_ratio")
        hot, how_hot = judged(r, f"{prefix}floor_ratio_hot")
        hot_s = "-" if hot is None else f"{hot:.2f} x ({how_hot})"
        return inter, (f"{inter:.2f} x ({how}; all runs {r[f'{prefix}floor_ratio']:.2f} x, "
                       f"{faulted}/{r['runs']} runs faulted); back to back {hot_s}")

    def kernel_rows(m, target, limit):
        r = by.get((m, "jax", "float32"))
        if not r:
            return
        v, text = cell(r, "", r.get("runs_faulted"))
        add(f"{m}, jax, float32: pipeline", target, f"{text}{mm(r)}", v <= limit if limit else "-")
        if r.get("kernel_floor_ratio") is not None:
            v, text = cell(r, "kernel_", r.get("kernel_runs_faulted"))
            add(f"{m}, jax, float32: kernel alone", target, text, v <= limit if limit else "-")

    kernel_rows("demoivre", "<= 1.5 x floor", 1.5)
    for m, meth in METHODS.items():
        if meth.recurrence and m != "demoivre":
            kernel_rows(m, "<= 2 x floor", 2)
    for m in ("phong", "slerp"):
        kernel_rows(m, "reported", None)
    for t in result.get("truth", []):
        if t["fast"]:
            rate = t.get("pixels_per_cpu_second", t["pixels_per_second"])
            per = t.get("pixels_per_cpu_second_runs") or [rate]
            add(f"truth {t['method']}, {t['digits']} digits", ">= 1,000,000 px/s a core",
                f"{rate:,.0f} px per CPU second, median of {len(per)} (runs {min(per):,.0f} - {max(per):,.0f}; "
                f"{t['pixels_per_second']:,.0f} px/s wall)", rate >= 1e6)
    for s in result.get("scaling", {}).values():
        if "max_rel_residual" in s:    # linear: a + b size within 15 % at every size, b > 0
            add(f"{s['method']} cost vs {s['axis']}", "linear",
                f"a + b {s['axis']}: a = {s['fixed_seconds'] * 1e3:.3f} ms, b = {s['seconds_per_unit'] * 1e9:.1f} ns, "
                f"worst miss {100 * s['max_rel_residual']:.0f} %; power-law exponent {s['exponent']:.2f} "
                f"(upper half {s['exponent_upper_half']:.2f})",
                s["seconds_per_unit"] > 0 and s["max_rel_residual"] <= 0.15)
        else:
            add(f"{s['method']} cost vs {s['axis']}", "linear (exponent 1)",
                f"{s['exponent']:.2f} (upper half {s['exponent_upper_half']:.2f})",
                abs(s["exponent"] - 1) <= 0.25)
    mem = result.get("memory", [])
    if len(mem) >= 2:
        a, b = mem[0], mem[-1]
        grow = b["peak_rss_bytes"] / a["peak_rss_bytes"]
        add("streamed sweep peak memory", "flat in the number of scanlines",
            f"x{grow:.2f} for x{b['scanlines'] / a['scanlines']:.0f} the scanlines", grow <= 1.25)
    if not rows:
        return []
    note = ["Ratios over the floor timed in the same rounds. A target is judged on the medians of the "
            "runs whose output did not fault in (both sides; see `bench._stats`: this machine pages out "
            "memory left untouched, so any program's fresh output, the floor's included, sometimes "
            "faults in page by page); the median of all runs and the count of faulted runs are beside it.", ""]
    return ([f"## The targets ({c['scanlines']} x {c['k'] + 1}, this machine, this run)", ""] + note +
            ["| what | target | measured | |", "|---|---|---|---|"] + rows + [""])


def _alloc_words(env) -> str:
    a = env.get("allocator") or {}
    if a.get("mmap_threshold"):
        return (f"{a['malloc']}, M_MMAP_THRESHOLD {a['mmap_threshold'] // 2 ** 20} MB, M_TRIM_THRESHOLD "
                f"{a['trim_threshold'] // 2 ** 20} MB (`bench.steady_allocator`)")
    return a.get("malloc", "not recorded")


def _native_words(env) -> str:
    n = env.get("native") or {}
    if n.get("native"):
        formats = ", ".join(n.get("dtypes") or ("float32", "float64", "bfloat16"))
        return (f"native kernels in {formats} (`accuracy.native`, {n.get('compiler')}, `{n.get('flags')}`; "
                "bitwise the XLA program's values, within a few ulps where XLA itself fuses "
                "differently: `tests/test_native.py`)")
    return f"XLA loops ({n.get('reason', 'native kernels not recorded')})"


def markdown(result: dict) -> str:
    """paper/performance.md, generated from a benchmark's JSON: no number typed in."""
    env, c = result["environment"], result["config"]
    L = ["# Performance", "",
         f"Generated by `accuracy bench` from `{result.get('json_path', 'its JSON')}`; do not edit by hand.",
         "",
         f"- machine: {env['machine']['cpu']}, {env['machine']['cores']} cores "
         f"(SIMD: {', '.join(env['machine']['simd']) or 'unknown'}); load average at start "
         f"{', '.join(f'{x:.2f}' for x in (env['machine'].get('load_average') or []))}, at the end "
         f"{', '.join(f'{x:.2f}' for x in (env['machine'].get('load_average_end') or []))} "
         "(1, 5, 15 min; above the core count the machine was shared and every time is inflated)",
         "- versions: " + ", ".join(f"{k} {v}" for k, v in env["versions"].items()),
         f"- commit {env.get('git_commit')}, {env['date']}; XLA_FLAGS='{env.get('xla_flags', '')}'; "
         f"allocator: {_alloc_words(env)}",
         f"- grid: {c['scanlines']} scanlines x {c['k'] + 1} samples; median of {c['repeats']} interleaved "
         f"rounds (jax), {c['numpy_repeats']} (numpy), inputs rotating over {c['input_sets']} sets",
         "- timed: `shading.pipeline` (setup + kernel + fallback, compiled); `shade` adds input checks,",
         "  the non-finite check and the host copy (column e2e)",
         ""]
    L += _targets(result)
    L += ["## Floors: writing the output once", "",
          "Median (fastest) of the runs.", "",
          "| dtype | jitted, fresh buffer, interleaved | the same, back to back (hot) | donated buffer, "
          f"back to back (warm) | cold (after {c['cold_bytes'] // 2 ** 20} MB traffic) | numpy fill |",
          "|---|---|---|---|---|---|"]
    for d, f in result["floors"].items():
        cell = lambda st: "-" if st is None else f"{st['seconds'] * 1e3:.3f} ms ({st['seconds_min'] * 1e3:.3f})"  # noqa: E731
        L.append(f"| {d} | {cell(f['fresh'])} | {cell(f.get('hot'))} | {cell(f['warm'])} | {cell(f['cold'])} | "
                 f"{cell(f['numpy'])} |")
    L += ["", "These standalone floors are for reference. Each method's `floor_ratio` is over the fresh-"
          "buffer floor timed again as one more candidate of the method's own interleaved rounds "
          "(the kernels write fresh outputs too), so that both went through the same traffic; `hot` "
          "is the method's runs back to back over that floor's runs back to back. Numpy-backend "
          "ratios are over numpy's fill. Float64's output passes 32 MB, glibc's largest mmap "
          "threshold, so its fresh buffers are new pages each call, the floor's as the methods'.", ""]
    L += ["## Methods", "",
          "Medians; `min/min` is the fastest run over the fastest floor run, less moved by a shared machine. "
          "Recurrences on the jax backend ran as " + _native_words(env) + ".", "",
          "`kernel` is a recurrence's kernel alone (`bench.kernel_program`: no setup), interleaved with the rest.",
          "",
          "`faulted`: runs (of the interleaved rounds) whose output faulted in (more than "
          f"{FAULTED} page faults; see `bench._stats`), and the ratio of the fault-free medians.", "",
          "`XLA loop ms`: the same pipeline with the recurrence as an XLA loop (`ACCURACY_NATIVE=0`), in "
          "the same rounds; `speedup` is its fault-free median over the native one's.", "",
          "| method | backend | dtype | ms | e2e ms | Mpx/s | floor_ratio | cold | min/min | hot ms | hot ratio | "
          "kernel ms | kernel ratio | faulted | fault-free ratio | XLA loop ms | speedup |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["records"]:
        fr = lambda key: "-" if r.get(key) is None else f"{r[key]:.2f}"  # noqa: E731
        mm = fr("floor_ratio_of_minima")
        ms = lambda key: "-" if r.get(key) is None else f"{r[key] * 1e3:.2f}"  # noqa: E731
        faults = "-" if r.get("runs_faulted") is None else f"{r['runs_faulted']}/{r['runs']}"
        L.append(f"| {r['method']} | {r['backend']} | {r['dtype']} | {r['seconds'] * 1e3:.2f} | "
                 f"{r.get('seconds_shade', float('nan')) * 1e3:.1f} | {r['pixels_per_second'] / 1e6:.1f} | "
                 f"{fr('floor_ratio')} | {fr('floor_ratio_cold')} | {mm} | {ms('seconds_hot')} | "
                 f"{fr('floor_ratio_hot')} | {ms('kernel_seconds')} | {fr('kernel_floor_ratio')} | {faults} | "
                 f"{fr('floor_ratio_fault_free')} | {ms('xla_loop_seconds')} | {fr('native_speedup')} |")
    L += ["", "## The paper's inner-loop argument, measured", "",
          "| backend | dtype | De Moivre ms | Phong ms | De Moivre / Phong | faster |", "|---|---|---|---|---|---|"]
    for r in result["inner_loop"]:
        L.append(f"| {r['backend']} | {r['dtype']} | {r['demoivre_seconds'] * 1e3:.2f} | "
                 f"{r['phong_seconds'] * 1e3:.2f} | {r['demoivre_over_phong']:.2f} | {r['faster']} |")
    L += ["", "## Scaling (jax, float32)", "",
          "Fault-free medians (see `bench._stats`). `a`, `b`: the straight line a + b size through the "
          "times (`bench.fit_exponent`); the power-law exponent is below 1 where the fixed part a "
          "(the per-scanline setup, when k varies) is a large share.", "",
          "| method | axis | values | ms | exponent | upper half | a (ms) | b (ns a unit) | worst miss |",
          "|---|---|---|---|---|---|---|---|---|"]
    for s in result["scaling"].values():
        line = (f"| {s['method']} | {s['axis']} | {', '.join(map(str, s['values']))} | "
                f"{', '.join(f'{t * 1e3:.2f}' for t in s['seconds'])} | {s['exponent']:.3f} | "
                f"{s['exponent_upper_half']:.3f} | ")
        if "fixed_seconds" in s:
            line += (f"{s['fixed_seconds'] * 1e3:.3f} | {s['seconds_per_unit'] * 1e9:.1f} | "
                     f"{100 * s['max_rel_residual']:.0f} % |")
        else:
            line += "- | - | - |"
        L.append(line)
    L += ["", "## Ground truth, one core", "",
          "Medians of the runs (`bench.time_truth`); the slowest and fastest run's px per CPU second beside.", "",
          "| method | path | digits | scanlines x k | runs | px/s (wall) | px per CPU second | range |",
          "|---|---|---|---|---|---|---|---|"]
    for r in result["truth"]:
        cpu = r.get("pixels_per_cpu_second")
        per = r.get("pixels_per_cpu_second_runs") or []
        span = f"{min(per):,.0f} - {max(per):,.0f}" if per else "-"
        L.append(f"| {r['method']} | {'fast (truth_fast)' if r['fast'] else 'plain mpmath'} | {r['digits']} | "
                 f"{r['scanlines']} x {r['k']} | {r.get('runs', 1)} | {r['pixels_per_second']:,.0f} | "
                 f"{'-' if cpu is None else f'{cpu:,.0f}'} | {span} |")
    if result.get("memory"):
        L += ["", "## Memory of a streamed sweep (each size in a fresh process)", "",
              "| method | scanlines | chunk | k | peak RSS | whole output if held |", "|---|---|---|---|---|---|"]
        for r in result["memory"]:
            L.append(f"| {r['method']} | {r['scanlines']} | {r['chunk']} | {r['k']} | "
                     f"{r['peak_rss_bytes'] / 2 ** 20:.0f} MiB | {r['output_bytes_if_held'] / 2 ** 20:.0f} MiB |")
    L.append("")
    return "\n".join(L)


# -- the run ------------------------------------------------------------------------------

def run_bench(cfg: BenchConfig, log=print, truth=True, do_scaling=True, do_memory=True,
              allocator=None) -> dict:
    """The whole benchmark; ``allocator`` records the malloc regime (``steady_allocator``)."""
    from .methods import METHODS

    methods_ = cfg.methods or tuple(METHODS)
    env = environment()
    env["allocator"] = allocator or {"malloc": "default"}
    log(f"# accuracy bench: {cfg.scanlines} scanlines x {cfg.k + 1} samples on {env['machine']['cpu']} "
        f"({env['machine']['cores']} cores), jax {env['versions']['jax']}")
    shape = (1, cfg.scanlines, cfg.k + 1)
    fl, recs = {}, []
    for d in cfg.dtypes:
        fl[d] = floors(shape, d, cfg)
        f = fl[d]
        log(f"floor {d}: fresh {f['fresh']['seconds'] * 1e3:.3f} ms, hot {f['hot']['seconds'] * 1e3:.3f} ms, "
            f"warm {f['warm']['seconds'] * 1e3:.3f} ms, "
            f"cold {f['cold']['seconds'] * 1e3:.3f} ms, numpy fill {f['numpy']['seconds'] * 1e3:.3f} ms")
        for b in cfg.backends:
            recs += time_methods(cfg, methods_, d, b, fl[d], log)
    result = {"environment": env, "config": _config_dict(cfg), "floors": fl, "records": recs,
              "inner_loop": inner_loop(recs)}
    for r in result["inner_loop"]:
        log(f"  De Moivre / Phong ({r['backend']}, {r['dtype']}): {r['demoivre_over_phong']:.2f} "
            f"-> {r['faster']} is faster")
    result["scaling"] = scaling(cfg, log) if do_scaling else {}
    result["truth"] = time_truth(cfg, log) if truth else []
    result["memory"] = memory(cfg, log) if do_memory else []
    if hasattr(os, "getloadavg"):
        env["machine"]["load_average_end"] = list(os.getloadavg())
    return result


MMAP_THRESHOLD = 32 * 2 ** 20     # glibc's largest (DEFAULT_MMAP_THRESHOLD_MAX, 64-bit)
TRIM_THRESHOLD = 2 ** 30


def steady_allocator() -> dict:
    """Fix glibc's malloc so that a fresh output is reused memory, not new pages.

    By default glibc serves a large request from mmap or from its heap depending on what
    was freed before (its mmap threshold moves), and may give freed memory back to the
    OS; a fresh 16.8 MB output is then new pages, faulted and zeroed on first write, in
    some runs and not others. Measured here (pipeline, 4096 x 1025 float32, 60 runs back
    to back): Phong median 4.65 ms (min 1.32) by default, 1.15 ms with the thresholds
    fixed; every method showed the same two modes. The bench fixes them for itself (the
    process running ``accuracy bench``, not the library): M_MMAP_THRESHOLD at 32 MB, its
    maximum, M_TRIM_THRESHOLD at 1 GB, and one arena (M_ARENA_MAX; XLA's worker threads
    otherwise grow and shrink arenas of their own, which faulted whole outputs in even
    with both thresholds fixed: 4100 faults a run, one 4 KB page each). With the three set,
    the methods' runs measured 0 faults (each record carries its median faults a run).
    Outputs above 32 MB (float64 at the default size) still come from mmap.
    """
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name or "libc.so.6")
        M_TRIM_THRESHOLD, M_MMAP_THRESHOLD, M_ARENA_MAX = -1, -3, -8
        ok = (bool(libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD))
              and bool(libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD)) and bool(libc.mallopt(M_ARENA_MAX, 1)))
    except (OSError, AttributeError):
        ok = False
    return {"malloc": "glibc mallopt" if ok else "default (mallopt unavailable)",
            "mmap_threshold": MMAP_THRESHOLD if ok else None, "trim_threshold": TRIM_THRESHOLD if ok else None,
            "arena_max": 1 if ok else None}


def _config_dict(cfg: BenchConfig) -> dict:
    from dataclasses import asdict

    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()}


def _csv(text):
    return tuple(x for x in text.split(",") if x)


def main(args) -> int:
    if args.report:
        result = json.loads(Path(args.report).read_text())
        result["json_path"] = args.report
        text = markdown(result)
        if args.markdown:
            Path(args.markdown).write_text(text)
        else:
            print(text)
        return 0
    kw = dict(QUICK) if args.quick else {}
    for name in ("scanlines", "k", "repeats"):
        if getattr(args, name) is not None:
            kw[name] = getattr(args, name)
    from .backends import BACKENDS
    from .dtypes import DTYPES
    from .methods import METHODS

    for name, valid in (("methods", METHODS), ("backends", BACKENDS), ("dtypes", DTYPES)):
        if getattr(args, name):
            vals = _csv(getattr(args, name))
            bad = [v for v in vals if v not in valid]
            if bad:
                raise ValueError(f"--{name}: unknown {', '.join(bad)}; valid: {', '.join(valid)}")
            kw[name] = vals
    cfg = BenchConfig(**kw)
    alloc = {"malloc": "default (--default-malloc)"} if args.default_malloc else steady_allocator()
    result = run_bench(cfg, truth=not args.no_truth, do_scaling=not args.no_scaling,
                       do_memory=not args.no_memory, allocator=alloc)
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        result["json_path"] = str(path)
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(json.dumps(result, indent=1))
        tmp.replace(path)
        print(f"wrote {path}")
    if args.markdown:
        Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(args.markdown).write_text(markdown(result))
        print(f"wrote {args.markdown}")
    return 0


def register(subparsers):
    p = subparsers.add_parser("bench", help="time every method and ground truth against the floor")
    p.add_argument("--default-malloc", action="store_true",
                   help="leave glibc's malloc thresholds alone (see bench.steady_allocator)")
    p.add_argument("--quick", action="store_true", help="a small grid, few repeats (a smoke run)")
    p.add_argument("--json", metavar="FILE", help="write the records here (e.g. results/bench.json)")
    p.add_argument("--markdown", metavar="FILE", help="write the tables here (e.g. paper/performance.md)")
    p.add_argument("--report", metavar="FILE", help="only render tables from an earlier --json file")
    p.add_argument("--methods", help="comma-separated (default: all)")
    p.add_argument("--backends", help="comma-separated (default: jax,numpy)")
    p.add_argument("--dtypes", help="comma-separated (default: all four)")
    p.add_argument("--scanlines", type=int)
    p.add_argument("--k", type=int)
    p.add_argument("--repeats", type=int)
    p.add_argument("--no-truth", action="store_true", help="skip the ground-truth timing")
    p.add_argument("--no-scaling", action="store_true", help="skip the k and S scaling runs")
    p.add_argument("--no-memory", action="store_true", help="skip the streamed-sweep memory probe")
    p.set_defaults(func=main)


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(prog="accuracy bench")
    register(ap.add_subparsers(dest="command", required=True))
    a = ap.parse_args(["bench"] + sys.argv[1:])
    sys.exit(a.func(a))
