"""Cost against span length, and every angle setup timed alone (the short-span study).

- ``span_sweep``: each (method, setup) shaded at every span length k of
  ``cfg.span_k`` at about the same number of pixels a run (``cfg.span_pixels``:
  scanlines = pixels / (k + 1)), the compiled pipeline (``shading.pipeline``) on the jax
  backend, De Moivre's kernel alone beside it and the parts of its pipeline (its values
  without the flags, everything before the kernel: ``PARTS``), and the floor (a jitted
  ``full`` of the same output) for each k: all of one format's candidates in the same interleaved
  rounds, so that a ratio at one k and a ratio at another saw the same load;
- ``setup_times``: each angle setup alone (``accuracy.setup``: theta, phi, cos and sin
  of phi and of phi/2 from c, s and |Na x Nb|), and the geometry before it, on
  ``cfg.setup_scanlines`` scanlines, jax-jit and numpy, in the same rounds.
"""

from __future__ import annotations

import numpy as np

from .harness import Interleaved, fresh_floor, inputs, rotating
from .pipelines import kernel_program

ARITHMETIC = {"jax": "jax-jit", "numpy": "numpy"}


def scanlines_for(pixels: int, k: int) -> int:
    """Scanlines of k + 1 samples that make about ``pixels`` samples (at least one)."""
    return max(1, int(round(pixels / (k + 1))))


def _seconds(st) -> float:
    """The fault-free median where there is one (see harness.stats), else the median."""
    return st.get("seconds_fault_free") or st["seconds"]


# the parts of the kernel method's pipeline timed beside it (``_parts_program``), as ``setup``
PARTS = ("values", "fields")
TIMED = {"kernel": "kernel alone", "values": "values alone", "fields": "before the kernel"}


def span_sweep(cfg, cases, dtype: str, log, kernel_method="demoivre", parts_setup="acos") -> list:
    """Records of ns per pixel against k for ``cases`` ((method, setup) pairs), jax, ``dtype``;
    with ``kernel_method``, its kernel alone and the parts of its pipeline (``PARTS``, with
    the angle setup ``parts_setup``) in the same rounds."""
    from .. import shading

    bench = Interleaved()
    geometry = {}
    for k in cfg.span_k:
        S = scanlines_for(cfg.span_pixels, k)
        geometry[k] = S
        sets = inputs(cfg.seed, S, 2)
        bench.add(("floor", None, k), fresh_floor((1, S, k + 1), dtype))
        for m, st in cases:
            pipes = [shading.pipeline(m, *s, k, dtype=dtype, setup=st) for s in sets]
            bench.add((m, st, k), rotating(pipes[0][0], [p[1] for p in pipes]))
        if kernel_method:
            bench.add((kernel_method, "kernel", k), rotating(*kernel_program(kernel_method, k, dtype, cfg, S)))
            for part in PARTS:
                bench.add((kernel_method, part, k),
                          rotating(*_parts_program(kernel_method, k, dtype, sets, parts_setup, part)))
    got = bench.run(cfg.span_repeats)
    recs = []
    for (m, st, k), res in got.items():
        S = geometry[k]
        px = S * (k + 1)
        sec, floor = _seconds(res), _seconds(got[("floor", None, k)])
        timed = {"floor": "jitted full"}.get(m) or TIMED.get(st, "shading.pipeline")
        recs.append({"method": m, "setup": st, "timed": timed,
                     "parts_setup": parts_setup if st in PARTS else None,
                     "dtype": dtype, "arithmetic": "jax-jit", "k": k, "samples": k + 1, "scanlines": S, "pixels": px,
                     "seconds": sec, "seconds_median_all": res["seconds"], "seconds_min": res["seconds_min"],
                     "runs": res["runs"], "runs_faulted": res.get("runs_faulted"),
                     "ns_per_pixel": 1e9 * sec / px, "ns_per_scanline": 1e9 * sec / S,
                     "floor_seconds": floor, "floor_ratio": sec / floor})
    for k in cfg.span_k:
        row = [r for r in recs if r["k"] == k and r["timed"] == "shading.pipeline"]
        log(f"  spans {dtype} k={k:>5}: " + ", ".join(
            f"{r['method']}/{r['setup']} {r['ns_per_pixel']:.2f}" for r in row[:6]) + " ns/px ...")
    return recs


def _parts_program(method, k, dtype, sets, setup, part):
    """A part of the pipeline alone, on the pipeline's arguments: ``values``, its channels
    compiled without the flags beside them (the pipeline less its flags); ``fields``,
    everything before the kernel (normalization, geometry, the setup, the dot products),
    the kernel replaced by writing its parameters (the pipeline less its kernel)."""
    import dataclasses

    import jax
    import jax.numpy as jnp

    from .. import backends, shading

    runs = []
    for s in sets:
        cfg, batch, eps, shininess, fmt = shading._configure(
            method, *s, k, dtype=dtype, backend="jax", setup=setup, eps=0.0, fallback="constant", view=None,
            shininess=None, normalize=True)
        bk = backends.resolve("jax", native=cfg.native)
        if part == "fields":
            bk = dataclasses.replace(bk, native=lambda name, ps, steps: jnp.stack(jnp.broadcast_arrays(*ps), -1))
        with backends.precision_scope(fmt):
            args = tuple(None if a is None else jnp.asarray(a) for a in shading._arguments(cfg, batch, fmt))
        runs.append((cfg, fmt, args + (eps, shininess)))
    cfg, fmt = runs[0][0], runs[0][1]
    fn = jax.jit(lambda *a: shading.compute(cfg, *a, bk=bk)[0])

    def run(*a):
        with backends.precision_scope(fmt):
            return fn(*a)
    return run, [r[2] for r in runs]


def _setup_program(spec: str, dtype: str, backend: str, scanlines: int, seed: int):
    """(run, args) of one angle setup (or 'geometry') on seeded normalized scanlines."""
    from .. import backends, setup as setup_mod
    from ..dtypes import resolve
    from ..ops import ArrayOps

    fmt = resolve(dtype)
    bk = backends.resolve(backend)
    na, nb, _ = inputs(seed, scanlines, 1)[0]
    unit = lambda v: (v / np.linalg.norm(v, axis=-1, keepdims=True)).astype(fmt.np_dtype)  # noqa: E731
    na, nb = unit(na), unit(nb)
    k = np.full(scanlines, 7, np.int64)
    ratio = lambda a, b: bk.rounded_ratio(a, b, fmt)  # noqa: E731
    if backend == "numpy":
        ops = ArrayOps(np)
        with np.errstate(all="ignore"):
            geo = setup_mod.geometry(na, nb, ops)
        if spec == "geometry":
            def run(na, nb):
                with np.errstate(all="ignore"):
                    return setup_mod.geometry(na, nb, ops)
            return run, (na, nb)
        choice = setup_mod.parse(spec)

        def run(c, s, sx, k):
            with np.errstate(all="ignore"):
                return choice.angles(setup_mod.Geometry(c, s, None, sx), k, ops, ratio)
        return run, (geo.c, geo.s, geo.sx, k)
    import jax
    import jax.numpy as jnp

    ops = ArrayOps(jnp)
    with backends.precision_scope(fmt):
        jna, jnb = jnp.asarray(na), jnp.asarray(nb)
        if spec == "geometry":
            fn = jax.jit(lambda a, b: tuple(setup_mod.geometry(a, b, ops)))
            args = (jna, jnb)
        else:
            choice = setup_mod.parse(spec)
            geo = jax.jit(lambda a, b: tuple(setup_mod.geometry(a, b, ops)))(jna, jnb)
            fn = jax.jit(lambda c, s, sx, k: tuple(choice.angles(setup_mod.Geometry(c, s, None, sx), k, ops, ratio)))
            args = (geo[0], geo[1], geo[3], jnp.asarray(k))

    def run(*a):
        with backends.precision_scope(fmt):
            return fn(*a)
    run.traceable = fn                 # the compiled function, for tracing (``float_ops``)
    return run, args


def setup_times(cfg, dtype: str, backend: str, log) -> list:
    """ns per scanline of each setup of ``cfg.span_setups`` (and the geometry), in the same rounds."""
    from .. import setup as setup_mod

    S = cfg.setup_scanlines
    specs = ("geometry",) + tuple(cfg.span_setups)
    bench = Interleaved()
    for spec in specs:
        run, args = _setup_program(spec, dtype, backend, S, cfg.seed)
        bench.add(spec, rotating(run, [args], block_on=backend == "jax"))
    rounds = cfg.span_repeats if backend == "jax" else max(1, cfg.span_repeats // 2)
    got = bench.run(rounds)
    base = {name: _seconds(got[name]) for name in ("acos", "atan2") if name in got}
    recs = []
    for spec in specs:
        sec = _seconds(got[spec])
        trig_free = None if spec == "geometry" else setup_mod.parse(spec).setup.trig_free
        rec = {"setup": spec, "dtype": dtype, "arithmetic": ARITHMETIC[backend], "scanlines": S,
               "seconds": sec, "seconds_min": got[spec]["seconds_min"], "runs": got[spec]["runs"],
               "ns_per_scanline": 1e9 * sec / S, "trig_free": trig_free}
        for name, b in base.items():
            rec[f"ratio_{name}"] = sec / b
        recs.append(rec)
    log(f"  setups {dtype} {ARITHMETIC[backend]}: " + ", ".join(
        f"{r['setup']} {r['ns_per_scanline']:.1f}" for r in recs) + " ns/scanline")
    return recs


def float_ops(spec: str, dtype: str) -> int:
    """Floating-point operations of one scanline of a setup (or 'geometry'): the primitives
    of its jaxpr that produce a floating-point element (``opcount.count_jaxpr``), the same
    code the numpy arithmetic runs an operation at a time; a library function counts one."""
    import jax

    from .. import backends
    from ..dtypes import resolve
    from ..opcount import count_jaxpr

    run, args = _setup_program(spec, dtype, "jax", 1, 0)
    with backends.precision_scope(resolve(dtype)):
        closed = jax.make_jaxpr(run.traceable)(*args)
    return int(sum(count_jaxpr(closed).values()))


def numpy_op_costs(cfg, dtype: str, log) -> dict:
    """What the numpy arithmetic charges a setup for, in ``dtype``: one elementwise multiply
    (ns an element on ``cfg.setup_scanlines`` elements, the median of ``cfg.span_repeats``
    rounds of 20 calls), and each setup's floating-point operations a scanline
    (``float_ops``), so that operations x that cost can be set beside the setup's time.
    Numpy's float16 loops convert each element to float32 and back one at a time; its
    float32 and float64 loops are vectorized."""
    import time

    from ..dtypes import resolve

    fmt = resolve(dtype)
    rng = np.random.default_rng(cfg.seed + 5)
    a, b = (rng.uniform(0.5, 1.0, cfg.setup_scanlines).astype(fmt.np_dtype) for _ in range(2))
    times = []
    for _ in range(cfg.span_repeats):
        t0 = time.perf_counter()
        for _ in range(20):
            a * b
        times.append((time.perf_counter() - t0) / 20)
    ops = {spec: float_ops(spec, dtype) for spec in ("geometry",) + tuple(cfg.span_setups)}
    rec = {"dtype": dtype, "arithmetic": "numpy", "elements": cfg.setup_scanlines,
           "multiply_ns_per_element": 1e9 * float(np.median(times)) / cfg.setup_scanlines, "float_ops": ops}
    log(f"  numpy {dtype}: one multiply {rec['multiply_ns_per_element']:.2f} ns an element; operations "
        + ", ".join(f"{s} {n}" for s, n in ops.items()))
    return rec
