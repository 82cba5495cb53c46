"""The timing harness: interleaved rounds, back-to-back runs, page faults, fault-free
medians, rotating input sets, and the floors (the time to write an output once).

Every ratio the benchmark reports is over a floor timed in the same rounds as what it
divides, so that a shared machine's load falls on both alike.
"""

from __future__ import annotations

import time

import numpy as np

FAULTED = 64      # page faults above which a run counts as faulted (16.8 MB is 4100 pages)


def block(x):
    import jax

    return jax.block_until_ready(x)


def inputs(seed: int, scanlines: int, n_sets: int):
    """``n_sets`` seeded input sets (na, nb, light) of ``scanlines`` scanlines each."""
    from .. import samples

    sets = []
    for j in range(n_sets):
        na, nb, light, _ = samples.scanlines(scanlines, seed=seed + 1000 * j + scanlines)
        sets.append((na, nb, light))
    return sets


def minor_faults() -> int:
    """Page faults of this process so far (a fresh output in new pages faults once a page)."""
    try:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    except (ImportError, OSError):
        return 0


def stats(times, faults=None) -> dict:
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


class Interleaved:
    """Candidates timed in rounds, one run of each a round, so that load falls on all alike."""

    def __init__(self):
        self.cands = {}     # name -> (callable that runs once and blocks, list of seconds)
        self.first = {}     # name -> seconds of its first call (a compiled program's compilation)

    def add(self, name, once):
        t0 = time.perf_counter()
        once()                                # compile and warm up
        self.first[name] = time.perf_counter() - t0
        once()
        self.cands[name] = (once, [])

    def run(self, rounds: int):
        faults = {name: [] for name in self.cands}
        for _ in range(rounds):
            for name, (once, times) in self.cands.items():
                f0 = minor_faults()
                t0 = time.perf_counter()
                once()
                times.append(time.perf_counter() - t0)
                faults[name].append(minor_faults() - f0)
        return {name: dict(stats(times, faults[name]), seconds_first_call=self.first.get(name))
                for name, (_, times) in self.cands.items()}


def back_to_back(once, runs: int) -> dict:
    """``once`` run ``runs`` times in a row (after one untimed run): the hot regime."""
    once()
    times, faults = [], []
    for _ in range(runs):
        f0 = minor_faults()
        t0 = time.perf_counter()
        once()
        times.append(time.perf_counter() - t0)
        faults.append(minor_faults() - f0)
    return stats(times, faults)


def rotating(run, argsets, block_on=True):
    """A callable that runs ``run`` on the next of ``argsets`` each call (and blocks)."""
    state = {"i": 0}

    def once():
        a = argsets[state["i"] % len(argsets)]
        state["i"] += 1
        out = run(*a)
        if block_on:
            block(out)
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

    from .. import backends
    from ..dtypes import resolve

    fmt = resolve(dtype)
    with backends.precision_scope(fmt):
        fresh = jax.jit(lambda x: jnp.full(shape, x, fmt.np_dtype))
        vals = [jnp.asarray(v, fmt.np_dtype) for v in (1.0, 2.0, 3.0)]
    state = {"i": 0}

    def once():
        state["i"] += 1
        with backends.precision_scope(fmt):
            block(fresh(vals[state["i"] % 3]))
    return once


def floors(shape, dtype: str, cfg) -> dict:
    """Seconds to write an array of ``shape`` and ``dtype``, in five regimes: jitted into a
    fresh buffer interleaved with numpy's fill ("fresh") and back to back ("hot"), into a
    donated buffer ("warm"), the same after ``cfg.cold_bytes`` of other traffic ("cold"),
    and numpy's ``fill`` into a preallocated array ("numpy")."""
    import jax
    import jax.numpy as jnp

    from .. import backends
    from ..dtypes import resolve

    fmt = resolve(dtype)
    once_fresh = fresh_floor(shape, dtype)
    with backends.precision_scope(fmt):
        donated = jax.jit(lambda buf, x: jnp.full_like(buf, x), donate_argnums=0)
        vals = [jnp.asarray(v, fmt.np_dtype) for v in (1.0, 2.0, 3.0)]
        state = {"buf": jnp.zeros(shape, fmt.np_dtype), "i": 0}

        def once_warm():
            state["i"] += 1
            state["buf"] = donated(state["buf"], vals[state["i"] % 3])
            block(state["buf"])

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
        got["cold"] = stats(cold)
    return dict(got)


def numpy_floor(floor):
    """The numpy backend writes with numpy: its floor is numpy's fill, in every column."""
    if not floor:
        return floor
    f = dict(floor)
    f["fresh"] = f["numpy"]
    return f


def section_result(env: dict, cfg, sizes, repeats: int, dtype: str, backend: str, methods_, recs) -> dict:
    """A same-rounds section's result (``door``, ``analysis``): its environment with the load
    at its end, its configuration and its records."""
    from . import machine

    env["machine"]["load_average_end"] = machine.load_average()
    return {"environment": env,
            "config": {"sizes": [list(x) for x in sizes], "repeats": repeats, "input_sets": cfg.input_sets,
                       "seed": cfg.seed, "dtype": dtype, "backend": backend, "methods": list(methods_)},
            "records": recs}


def against_pipeline(method, sets, k, dtype: str, backend: str, name: str, other, rounds: int,
                     parts=None) -> tuple:
    """``other(method, na, nb, light, k)`` against the compiled pipeline of the same call
    (``shading.pipeline``), in the same interleaved rounds on the rotating input ``sets``;
    the usability warning ignored on the warm-up calls. ``parts`` ({name: once}, callables
    that run once and block) join the same rounds. Returns (pipeline, other, {part: stats})."""
    import warnings

    from .. import shading
    from ..usability import UnusableWarning

    bench = Interleaved()
    pipes = [shading.pipeline(method, *s, k, dtype=dtype, backend=backend) for s in sets]
    bench.add("pipeline", rotating(pipes[0][0], [p[1] for p in pipes]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnusableWarning)     # once, on the warm-up call
        bench.add(name, rotating(lambda *a: other(method, *a, k), sets, block_on=False))
    for part, once in (parts or {}).items():
        bench.add(part, once)
    got = bench.run(rounds)
    return got["pipeline"], got[name], {part: got[part] for part in parts or {}}
