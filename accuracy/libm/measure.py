"""A whole measurement: sample, evaluate, compare, summarize, per function, format and backend."""

from __future__ import annotations

import time

import numpy as np

from .. import truth
from ..dtypes import resolve as resolve_dtype
from ._declared import (BACKENDS, EXHAUSTIVE, EXHAUSTIVE_FLOAT32, FUNCTIONS, LAYOUTS, SAMPLED, SAMPLES,
                        SAMPLES_SAMPLED_16BIT, SCREEN_CHECKS, implementation)
from .sampling import format_values, sample
from .evaluate import evaluate, exact
from .errors import _merge_layouts, _summarize, libm_agreement
from .grid import _bits_measure, _grid_measure


def _evaluators(backends):
    return [(b, lay) for b in backends for lay in LAYOUTS[b]]


def measure_backends(function: str, dtype, backends=BACKENDS, *, samples: int | None = None,
                     seed: int = 0, grid_y_stride: int = 1, exhaustive_float32: bool = False) -> dict:
    """``measure`` for several backends at once (they share the exact values).
    ``exhaustive_float32``: every float32 argument for ``EXHAUSTIVE_FLOAT32`` (minutes each)
    instead of the sample."""
    if function not in FUNCTIONS:
        raise ValueError(f"function: unknown function {function!r}; valid: {', '.join(FUNCTIONS)}")
    fmt = resolve_dtype(dtype)
    for b in backends:
        if b not in BACKENDS:
            raise ValueError(f"backend: unknown backend {b!r}; valid: {', '.join(BACKENDS)}")
    f = FUNCTIONS[function]
    other = [b for b in backends if b not in f.backends]
    if other:
        raise ValueError(f"backend: {function} is called on {', '.join(f.backends)} only, not {', '.join(other)}")
    evs = _evaluators(backends)
    t0 = time.perf_counter()
    exhaustive = samples is None and fmt.name in EXHAUSTIVE and function not in SAMPLED
    if samples is None and function in SAMPLED and fmt.name in EXHAUSTIVE:
        samples = SAMPLES_SAMPLED_16BIT
    prec = truth.default_precision(fmt)
    extra = {}
    if exhaustive_float32 and fmt.name == "float32" and function in EXHAUSTIVE_FLOAT32:
        parts, meta = _bits_measure(function, fmt, evs, seed=seed)
        exhaustive, n_inputs = True, meta["n_inputs"]
        how = (f"every float32 in the domain ({n_inputs} values, by bit pattern); float64 numpy.{f.ufunc} "
               f"screened every one (assumed within 2^-40 relative, checked: worst "
               f"{meta['screen_worst_relative']:.3g}); {meta['n_refined']} arguments (every one that could "
               f"be a worst case, and {SCREEN_CHECKS} random ones) were evaluated exactly with mpmath at {prec} bits")
        extra["screen"] = meta
        agreement_args = None
    elif exhaustive and f.arity == 2:
        parts, meta = _grid_measure(fmt, evs, y_stride=grid_y_stride, seed=seed)
        exhaustive = grid_y_stride == 1
        n_inputs = meta["n_inputs"]
        how = (f"every pair in the domain: y over the {meta['n_y']} values of the format in [+0, 2]"
               + (f" (every {grid_y_stride}th)" if grid_y_stride > 1 else "")
               + f", x over its {meta['n_x']} values in [-1, 1], keeping y^2 + x^2 >= 1/4; float64 numpy.arctan2 screened every pair "
               f"(assumed within 2^-40 relative, checked: worst {meta['screen_worst_relative']:.3g}); "
               f"{meta['n_refined']} pairs (every pair that could be a worst case, and {SCREEN_CHECKS} random "
               f"ones) were evaluated exactly with mpmath at {prec} bits")
        extra["screen"] = meta
        agreement_args = None
    else:
        if exhaustive:
            args = tuple(format_values(fmt, a.lo, a.hi, negative_zero=a.negative_zero) for a in f.args)
            how = f"every finite value of the format in the domain; exact values by mpmath at {prec} bits"
        else:
            n = samples if samples is not None else SAMPLES[fmt.name]
            args, desc = sample(function, fmt, n, seed)
            how = desc + f"; exact values by mpmath at {prec} bits"
        n_inputs = int(args[0].size)
        ex_hi, ex_lo, ex = exact(function, fmt, args)
        parts, computed = {}, {}
        for ev in evs:
            computed[ev] = evaluate(function, fmt, ev[0], args, ev[1])
            parts[ev] = _summarize(f, fmt, args, computed[ev], ex_hi, ex_lo, ex)
        agreement_args = (args, computed)
    seconds = time.perf_counter() - t0
    out = {}
    for b in backends:
        mine = {lay: parts[(b, lay)] for lay in LAYOUTS[b]}
        s = _merge_layouts(mine) if len(mine) > 1 else dict(next(iter(mine.values())))
        rec = {"function": function, "dtype": fmt.name, "backend": b,
               "call": (f"numpy.{f.ufunc} on {fmt.name} arrays (contiguous and strided views)" if b == "numpy"
                        else f"jax.jit({f.jax_call}) on {fmt.name} arrays (CPU)"),
               "called_in": f.called_in,
               "domain": f.describe_domain(), "abs_domain": f"|argument| <= {f.abs_hi:g}",
               "exhaustive": bool(exhaustive), "n_inputs": int(n_inputs), "method": how,
               "seed": None if exhaustive else seed, "truth_prec": prec, "seconds": round(seconds, 2),
               "implementation": implementation(function, fmt, b)}
        rec.update(s)
        rec.update(extra)
        if b == "numpy":
            if agreement_args is not None:
                a, comp = agreement_args
                rec["numpy_equals_glibc"] = libm_agreement(function, fmt, a, comp[("numpy", "contiguous")])
            else:
                if fmt.bits == 16 and function not in SAMPLED:
                    rng = np.random.default_rng([seed, 31])
                    fa = FUNCTIONS[function].args
                    vals = [format_values(fmt, x.lo, x.hi, negative_zero=x.negative_zero) for x in fa]
                    a = tuple(v[rng.integers(0, v.size, 2000)] for v in vals)
                else:
                    a, _ = sample(function, fmt, 2000, seed + 31)
                rec["numpy_equals_glibc"] = libm_agreement(function, fmt, a, evaluate(function, fmt, "numpy", a))
        out[b] = rec
    return out


def measure(function: str, dtype, backend: str, *, samples: int | None = None, seed: int = 0) -> dict:
    """The worst error of ``function`` in ``dtype`` on ``backend``, measured.

    ``samples=None``: every input for float16 and bfloat16 (every pair for atan2), the
    default sample size otherwise (``SAMPLES``); an int: that many seeded arguments.
    Returns a record: ``max_ulps`` (over every argument, ulps of the exact value),
    ``max_ulps_normal`` (normal arguments and results), ``max_abs_error`` (on
    |argument| <= ``abs_hi``), the arguments where they are attained, ``n_inputs``,
    ``exhaustive``, the domain and the method.
    """
    return measure_backends(function, dtype, (backend,), samples=samples, seed=seed)[backend]
