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
    scaling_k: tuple = (128, 256, 512, 1024, 2048)
    scaling_s: tuple = (512, 1024, 2048, 4096, 8192)
    scaling_methods: tuple = ("demoivre", "phong")
    truth_methods: tuple = ("demoivre", "slerp", "chebyshev")
    truth_scanlines: int = 256
    truth_plain_scanlines: int = 8
    truth_k: int = 1024
    truth_digits: int = 50
    cold_bytes: int = COLD_BYTES
    seed: int = 0


QUICK = dict(scanlines=256, k=128, repeats=3, input_sets=2, numpy_repeats=1,
             scaling_k=(32, 64, 128), scaling_s=(64, 128, 256), truth_scanlines=8,
             truth_plain_scanlines=1, truth_k=64, cold_bytes=32 * 2 ** 20)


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
        for _ in range(rounds):
            for once, times in self.cands.values():
                t0 = time.perf_counter()
                once()
                times.append(time.perf_counter() - t0)
        return {name: _stats(times) for name, (_, times) in self.cands.items()}


def back_to_back(once, runs: int) -> dict:
    """``once`` run ``runs`` times in a row (after one untimed run): the hot regime."""
    once()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        once()
        times.append(time.perf_counter() - t0)
    return _stats(times)


def _stats(times) -> dict:
    t = np.asarray(times, np.float64)
    return {"seconds": float(np.median(t)), "seconds_min": float(t.min()), "runs": int(t.size)}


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


def floors(shape, dtype: str, cfg: BenchConfig) -> dict:
    """Seconds to write an array of ``shape`` and ``dtype``, in four regimes (see module doc)."""
    import jax
    import jax.numpy as jnp

    from . import backends
    from .dtypes import resolve

    fmt = resolve(dtype)
    res = {}
    with backends.precision_scope(fmt):
        fresh = jax.jit(lambda x: jnp.full(shape, x, fmt.np_dtype))
        donated = jax.jit(lambda buf, x: jnp.full_like(buf, x), donate_argnums=0)
        vals = [jnp.asarray(v, fmt.np_dtype) for v in (1.0, 2.0, 3.0)]
        state = {"buf": jnp.zeros(shape, fmt.np_dtype), "i": 0}

        def once_fresh():
            state["i"] += 1
            _block(fresh(vals[state["i"] % 3]))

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
        rec["floor_ratio"] = st["seconds"] / floor["fresh"]["seconds"]
        rec["floor_ratio_of_minima"] = st["seconds_min"] / floor["fresh"]["seconds_min"]
        rec["floor_ratio_cold"] = st["seconds"] / floor["cold"]["seconds"]
        if "seconds_hot" in (extra or {}) and "hot" in floor:
            rec["floor_ratio_hot"] = extra["seconds_hot"] / floor["hot"]["seconds"]
    else:
        rec["floor_ratio"] = None
    rec.update(extra or {})
    return rec


def time_methods(cfg: BenchConfig, methods_, dtype: str, backend: str, floor, log) -> list:
    from . import shading

    sets = _inputs(cfg, cfg.scanlines, cfg.input_sets)
    S, k = cfg.scanlines, cfg.k
    bench = Interleaved()
    ends = {}
    for m in methods_:
        pipes = [shading.pipeline(m, *s, k, dtype=dtype, backend=backend) for s in sets]
        run = pipes[0][0]
        bench.add(m, _rotating(run, [p[1] for p in pipes], block=backend == "jax"))
        ends[m] = (lambda m=m: [shading.shade(m, *s, k, dtype=dtype, backend=backend) for s in sets[:1]])
    rounds = cfg.repeats if backend == "jax" else cfg.numpy_repeats
    got = bench.run(rounds)
    hot = {m: back_to_back(bench.cands[m][0], rounds) for m in methods_} if backend == "jax" else {}
    recs = []
    for m in methods_:
        e2e = Interleaved()
        e2e.cands["shade"] = (ends[m], [])
        ends[m]()
        st_e2e = e2e.run(max(1, min(3, rounds)))["shade"]
        floor_b = floor if backend == "jax" else _numpy_floor(floor)
        extra = {"seconds_shade": st_e2e["seconds"], "timed": "shading.pipeline"}
        if m in hot:
            extra.update(seconds_hot=hot[m]["seconds"], seconds_hot_min=hot[m]["seconds_min"])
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
    """Least-squares slope of log(seconds) on log(size): the power-law exponent."""
    x, y = np.log(np.asarray(sizes, float)), np.log(np.asarray(seconds, float))
    slope, icpt = np.polyfit(x, y, 1)
    hi = slice(len(x) // 2, None)
    slope_hi = np.polyfit(x[hi], y[hi], 1)[0] if len(x[hi]) >= 2 else slope
    return {"exponent": float(slope), "exponent_upper_half": float(slope_hi)}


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
            got = bench.run(cfg.repeats)
            secs = [got[v]["seconds"] for v in values]
            fit = fit_exponent(values, secs)
            out[f"{m}/{axis}"] = {"method": m, "axis": axis, "values": list(values), "seconds": secs,
                                  "fixed": {"scanlines": cfg.scanlines} if axis == "k" else {"k": cfg.k},
                                  **fit}
            log(f"  scaling {m} vs {axis}: exponent {fit['exponent']:.3f} "
                f"(upper half {fit['exponent_upper_half']:.3f})")
    return out


# -- ground truth -------------------------------------------------------------------------

def time_truth(cfg: BenchConfig, log) -> list:
    import mpmath

    from . import truth

    prec = mpmath.libmp.dps_to_prec(cfg.truth_digits)
    recs = []
    for m in cfg.truth_methods:
        for fast, S in ((True, cfg.truth_scanlines), (False, cfg.truth_plain_scanlines)):
            (na, nb, light), = _inputs(cfg, S, 1)
            t0, c0 = time.perf_counter(), time.process_time()
            truth.shade(m, na, nb, light, cfg.truth_k, prec=prec, fast=fast)
            dt, cpu = time.perf_counter() - t0, time.process_time() - c0
            px = _pixels(S, cfg.truth_k)
            # one thread of Python: px per CPU second is the rate of a core of its own,
            # whatever else shares the machine (wall-clock px/s is beside it)
            rec = {"method": m, "fast": fast, "digits": cfg.truth_digits, "prec_bits": prec,
                   "scanlines": S, "k": cfg.truth_k, "seconds": dt, "cpu_seconds": cpu,
                   "pixels_per_second": px / dt, "pixels_per_cpu_second": px / cpu, "processes": 1}
            recs.append(rec)
            log(f"  truth {m:<10} {'fast ' if fast else 'plain'} {cfg.truth_digits} digits: "
                f"{rec['pixels_per_second']:>12,.0f} px/s wall, {rec['pixels_per_cpu_second']:>12,.0f} "
                "px per CPU second (one core)")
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

    fl = result["floors"].get("float32", {}).get("fresh")

    def mm(r):
        return f", min/min {r['seconds_min'] / fl['seconds_min']:.2f}" if fl else ""

    def ratios(r):
        hot = r.get("floor_ratio_hot")
        return (f"{r['floor_ratio']:.2f} x (cold {r['floor_ratio_cold']:.2f}{mm(r)})",
                "-" if hot is None else f"{hot:.2f} x")

    def kernel_rows(m, target, limit):
        r = by.get((m, "jax", "float32"))
        if not r:
            return
        inter, hot = ratios(r)
        add(f"{m}, jax, float32, interleaved", target, inter, r["floor_ratio"] <= limit if limit else "-")
        if r.get("floor_ratio_hot") is not None:
            add(f"{m}, jax, float32, back to back", target, hot, r["floor_ratio_hot"] <= limit if limit else "-")

    kernel_rows("demoivre", "<= 1.5 x floor", 1.5)
    for m, meth in METHODS.items():
        if meth.recurrence and m != "demoivre":
            kernel_rows(m, "<= 2 x floor", 2)
    for m in ("phong", "slerp"):
        kernel_rows(m, "reported", None)
    for t in result.get("truth", []):
        if t["fast"]:
            rate = t.get("pixels_per_cpu_second", t["pixels_per_second"])
            add(f"truth {t['method']}, {t['digits']} digits", ">= 1,000,000 px/s a core",
                f"{rate:,.0f} px per CPU second ({t['pixels_per_second']:,.0f} px/s wall)", rate >= 1e6)
    for s in result.get("scaling", {}).values():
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
    return ([f"## The targets ({c['scanlines']} x {c['k'] + 1}, this machine, this run)", "",
             "| what | target | measured | |", "|---|---|---|---|"] + rows + [""])


def _native_words(env) -> str:
    n = env.get("native") or {}
    if n.get("native"):
        return (f"native kernels (`accuracy.native`, {n.get('compiler')}, `{n.get('flags')}`; "
                "bitwise the XLA loop's values)")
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
         f"- commit {env.get('git_commit')}, {env['date']}; XLA_FLAGS='{env.get('xla_flags', '')}'",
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
    L += ["", "`floor_ratio` is seconds over the fresh-buffer floor, both in interleaved rounds (the "
          "kernels write fresh outputs too); `hot` is a method's runs back to back over the hot floor. "
          "Numpy-backend ratios are over numpy's fill. Between interleaved runs the other programs' "
          "outputs push this one's out of the caches, the floor's included, so an interleaved ratio "
          "below 1 means the kernel wrote its output in a more cache-friendly order than XLA's fill "
          "(float64's output also passes 32 MB, glibc's largest mmap threshold, so its fresh buffers "
          "may be new pages each call): compare methods within a dtype and a regime.", ""]
    L += ["## Methods", "",
          "Medians; `min/min` is the fastest run over the fastest floor run, less moved by a shared machine. "
          "Recurrences on the jax backend ran as " + _native_words(env) + ".", "",
          "| method | backend | dtype | ms | e2e ms | Mpx/s | floor_ratio | cold | min/min | hot ms | hot ratio |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    floors_ = result["floors"]
    for r in result["records"]:
        fr = lambda key: "-" if r.get(key) is None else f"{r[key]:.2f}"  # noqa: E731
        f = floors_.get(r["dtype"], {}).get("fresh" if r["backend"] == "jax" else "numpy")
        mm = "-" if not f else f"{r['seconds_min'] / f['seconds_min']:.2f}"
        hot = "-" if r.get("seconds_hot") is None else f"{r['seconds_hot'] * 1e3:.2f}"
        L.append(f"| {r['method']} | {r['backend']} | {r['dtype']} | {r['seconds'] * 1e3:.2f} | "
                 f"{r.get('seconds_shade', float('nan')) * 1e3:.1f} | {r['pixels_per_second'] / 1e6:.1f} | "
                 f"{fr('floor_ratio')} | {fr('floor_ratio_cold')} | {mm} | {hot} | {fr('floor_ratio_hot')} |")
    L += ["", "## The paper's inner-loop argument, measured", "",
          "| backend | dtype | De Moivre ms | Phong ms | De Moivre / Phong | faster |", "|---|---|---|---|---|---|"]
    for r in result["inner_loop"]:
        L.append(f"| {r['backend']} | {r['dtype']} | {r['demoivre_seconds'] * 1e3:.2f} | "
                 f"{r['phong_seconds'] * 1e3:.2f} | {r['demoivre_over_phong']:.2f} | {r['faster']} |")
    L += ["", "## Scaling (jax, float32)", "", "| method | axis | values | exponent | upper half |",
          "|---|---|---|---|---|"]
    for s in result["scaling"].values():
        L.append(f"| {s['method']} | {s['axis']} | {', '.join(map(str, s['values']))} | "
                 f"{s['exponent']:.3f} | {s['exponent_upper_half']:.3f} |")
    L += ["", "## Ground truth, one core", "",
          "| method | path | digits | scanlines x k | px/s (wall) | px per CPU second |", "|---|---|---|---|---|---|"]
    for r in result["truth"]:
        cpu = r.get("pixels_per_cpu_second")
        L.append(f"| {r['method']} | {'fast (truth_fast)' if r['fast'] else 'plain mpmath'} | {r['digits']} | "
                 f"{r['scanlines']} x {r['k']} | {r['pixels_per_second']:,.0f} | "
                 f"{'-' if cpu is None else f'{cpu:,.0f}'} |")
    if result.get("memory"):
        L += ["", "## Memory of a streamed sweep (each size in a fresh process)", "",
              "| method | scanlines | chunk | k | peak RSS | whole output if held |", "|---|---|---|---|---|---|"]
        for r in result["memory"]:
            L.append(f"| {r['method']} | {r['scanlines']} | {r['chunk']} | {r['k']} | "
                     f"{r['peak_rss_bytes'] / 2 ** 20:.0f} MiB | {r['output_bytes_if_held'] / 2 ** 20:.0f} MiB |")
    L.append("")
    return "\n".join(L)


# -- the run ------------------------------------------------------------------------------

def run_bench(cfg: BenchConfig, log=print, truth=True, do_scaling=True, do_memory=True) -> dict:
    from .methods import METHODS

    methods_ = cfg.methods or tuple(METHODS)
    env = environment()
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
    result = run_bench(cfg, truth=not args.no_truth, do_scaling=not args.no_scaling,
                       do_memory=not args.no_memory)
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
