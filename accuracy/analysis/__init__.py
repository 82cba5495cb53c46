"""A rounding-error analysis of the code itself: per pixel, a bound on |computed - exact|.

``bound(method, na, nb, light, k, ...)`` takes the arguments of ``accuracy.shade`` and
returns, for every sample, a number B(n) with

    |shade(...)[n] - truth.shade(...)[n]| <= B(n)

for the computation in the format and arithmetic named (``backend``: numpy's
per-operation rounding, or jax's XLA program with its fused multiply-adds; the native
kernels compute the same operations). It is obtained by running the pipeline's own code
(``accuracy.shading.compute``: normalization, geometry, the angle setup, the method's
kernel, every step of a recurrence) on balls (``accuracy.analysis.ball``): each value
carries a centre and radii that bound, rigorously, where every admissible rounding and
the exact value can lie. What the bound assumes is said once, in ``ASSUMPTIONS``, and
checked where it can be (``check_assumptions``).

The small-angle fallback follows the branch the method took on the backend it ran on
(``accuracy.shading.fallback_taken``), as ``accuracy.truth`` does.

Through a recurrence (``bk.recur``) the deviation from the centres is carried, per
scanline, as one number in a norm the step preserves (``accuracy.analysis.recur``: the
step matrix's eigen or Schur basis, its conditioning traded against the horizon k),
beside the componentwise radii while those are tighter; componentwise radii alone grow
like (1 + sqrt 2)^n for Chebyshev's step and like e^theta for a rotation.

``attribute(...)`` (or ``bound(..., by_operation=True)``) splits the bound by the
operations that create it - the acos of the setup, the rounding of Z, the per-step
products and sums, the dot products, a kernel's final sum - as shares that sum to 1
(``accuracy.analysis.attribution``).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from .. import shading
from . import ball as _ball
from .arith import BallOps, backend as ball_backend

ASSUMPTIONS = (
    "round to nearest (IEEE 754 default) in every format, and in float32/float64 for the "
    "operations XLA and numpy carry out wider before rounding back",
    "no reassociation: XLA without fast-math (XLA_FLAGS must not enable "
    "--xla_cpu_enable_fast_math, nor --xla_cpu_enable_fast_min_max, which may drop a NaN; "
    "checked, as absl parses the flags), numpy evaluates as written; contraction into fused "
    "multiply-adds is covered (an unrounded product is a case of the model); a value the "
    "code computes once (a norm, c, theta, Phong's t; Phong's N(t) under numpy only) is one value "
    "in every use, recomputed or not (accuracy.analysis.affine; under jax, N(t) broke this: "
    "BallOps.shared)",
    "a division x / y is one rounding under numpy. Under jax, XLA's algebraic simplifier rewrites "
    "x / broadcast(y) as x * broadcast(1 / y) and x / sqrt(z), x / broadcast(sqrt(z)) as x * rsqrt(z) "
    "(the normalizations, the tangent's Nu / s, n / k, Phong's L.N / |N|), and the CPU's rsqrt is an "
    "estimate refined by Newton's iteration, not 1 / sqrt (float32: 1.742 ulps, over every float32; "
    "accuracy.libm's rsqrt records). Modelled (ball.Model.quotient_slack): every division under jax "
    "may carry a reciprocal's rounding, one by a square root rsqrt's declared error, beside its own "
    "rounding; tests/test_analysis_xla.py checks that every division and square root of the compiled "
    "pipelines (every method in float32, six in the other formats, every point-light method) takes "
    "one of these forms and no other. A square root reaches its division through indexing, "
    "reshapes, broadcasts and a shared symbol only (ball.Ball.root_lo); XLA's own simplifications "
    "could expose one elsewhere (x / (sqrt(z) + 0)), which no divisor of the code has",
    "subnormals kept or flushed to zero: either moves a value by less than the smallest normal, "
    "which every operation whose result may be that small adds to its radius",
    "library functions (sqrt, acos, atan2, cos, sin; pow for the specular term) within the errors measured for the "
    "backend and recorded in accuracy/data/libm_errors.json (accuracy.libm), on the CPU (jax's "
    "default backend must be the CPU: checked): the "
    "measured worst case where the implementation is the one measured (numpy's version, the "
    "loop its CPU dispatch picks, the C library; jaxlib's version: compared at run time by "
    "libm.declared_ulps), every documented worst case plus one ulp where it is not",
    "the analysis's own centres (float64, or long double for the float64 format where the "
    "platform's is wider: ball.Model.centre) are evaluated in round to nearest, their library "
    "functions within 4 of their ulps (glibc's double and long double sqrt, acos, atan2, sin, cos "
    "are within 1 or 2)",
    "engine='jit' only (accuracy.analysis.compiled): the centres' float64 operations are XLA's on "
    "the CPU, its library functions each within 4 float64 ulps on normal arguments (jax's float64 "
    "records in accuracy/data/libm_errors.json: acos 1.384, the others 0.561 or less) and a division "
    "rewritten at most as a product with a reciprocal; float64 subnormals "
    "kept or flushed; every divisor's ball bounded away from zero by 2^-200. Both are checked at "
    "run time (compiled.xla_libm_errors against mpmath once a process; the divisor gaps returned "
    "by the program): where either fails, a RuntimeWarning, and the numpy engine gives the bound",
)


# XLA flags under which the bound does not hold: fast math (reassociation, reciprocals,
# no NaN or infinity semantics) and min/max that may drop a NaN (a radius's NaN is its
# "no bound", ``radii._up``). Both are off by default.
_REFUSED_XLA_FLAGS = ("xla_cpu_enable_fast_math", "xla_cpu_enable_fast_min_max")
_TRUE, _FALSE = ("true", "t", "yes", "y", "1"), ("false", "f", "no", "n", "0")


def xla_flag(name: str, flags: str | None = None):
    """The value of the boolean XLA flag ``name`` in ``XLA_FLAGS`` (or ``flags``), as XLA's
    flag parser (absl) reads it: ``--name`` or ``--name=true|t|yes|y|1`` (any case) is True,
    ``--name=false|f|no|n|0`` False, the last occurrence winning; None where it is not set.
    A value absl would refuse is True here (refusing a bound errs on the side of it)."""
    value = None
    for token in (os.environ.get("XLA_FLAGS", "") if flags is None else flags).split():
        key, eq, v = token.lstrip("-").partition("=")
        if key.replace("-", "_") != name:
            continue
        value = True if not eq else v.strip().lower() not in _FALSE
    return value


def check_assumptions(backend: str, *, device: bool = True) -> None:
    """Refuse to give a bound where a checkable assumption fails: fast-math XLA flags (for
    the jax backend, and for every compiled analysis), and, with ``device``, jax computing
    the values off the CPU (the library functions' errors are the CPU's; the compiled
    analysis runs its own program on the CPU whatever jax's default device)."""
    if backend != "jax":
        return
    on = [f for f in _REFUSED_XLA_FLAGS if xla_flag(f)]
    if on:
        raise ValueError(f"backend: XLA_FLAGS set --{', --'.join(on)} (fast math: reassociation, "
                         "NaN-dropping min/max): the bound does not hold")
    import jax

    if device and jax.default_backend() != "cpu":
        raise ValueError(f"backend: jax computes on {jax.default_backend()!r}; the bound holds for the CPU's "
                         "arithmetic and library functions only (set JAX_PLATFORMS=cpu)")


ENGINES = ("numpy", "jit")


def bound(method, na, nb, light, k, *, dtype="float32", backend="jax", setup="acos", eps=0.0,
          fallback="constant", view=None, shininess=None, normalize=True, by_operation=False,
          light_method=None, engine="numpy", affine=True, _only=None):
    """Per-sample bound on |computed - exact| for ``accuracy.shade`` with these arguments.

    Shape (..., k+1) as ``shade``'s result (zero past a scanline's own k when k is an
    array), float64: the diffuse term's bound, or with ``view`` and ``shininess`` the Blinn
    specular term's, max(0, H.N)^shininess as ``shade`` computes it (H = (L + V) / |L + V|
    in the format, the power by the library's pow at its measured error,
    ``ball_libm.power``; the exponent rounded once to the format, as ``shade`` passes it to
    both backends and the truth takes it, ``inputs.exponent_in_format``; 2^-4 <= shininess <=
    2^12, the exponents pow was measured for).
    ``by_operation=True`` returns ``attribute(...)`` instead: the bound and its shares by
    the operation they come from (``accuracy.analysis.attribution``).

    With ``light`` an ``accuracy.PointLight`` (and ``light_method``, default per-pixel): the
    bound on |computed - model| of ``accuracy.point_light.shade`` against
    ``point_light.truth.model``, by the same analysis of the point-light pipeline's code
    (``accuracy.analysis.point_light``; its ``model_error`` bounds |model - exact|).

    ``engine``: "numpy" runs the balls in numpy (the reference: a Python loop a recurrence
    step); "jit" traces the same code into one compiled XLA program
    (``accuracy.analysis.compiled``: compiled once per method, format, backend, setup, shape
    and largest k - a first call pays seconds, where numpy's engine is the faster - then
    2 to 34 times faster than the numpy engine with its symbols: ``accuracy bench --only analysis``), for float16, bfloat16 and float32 with a directional light. Where
    it does not apply (float64, a point light, ``by_operation``, the specular term) "jit"
    gives the numpy engine's bound.

    ``affine``: numpy's engine carries the norms of the normalized inputs, c, theta and
    Phong's t and N(t) as signed symbols
    beside the balls' radii (``accuracy.analysis.affine``: where an error reaches the result
    along paths that cancel, it is not counted twice), which tightens the bound of the
    direct methods (median over random float32 scanlines: slerp 1.86x, phong 1.84x) and
    costs them 1.6-2.2x the time (512 x 257 float32); ``False`` gives the plain balls' bound (``by_operation``
    splits whichever was asked). A directional light's only: the point-light analysis
    carries no symbols. The compiled engine never carries them (its programs would
    compile three to four times longer): where ``engine="jit"`` applies it gives the
    ``affine=False`` bound, and where it does not, numpy's engine gives the bound with
    ``affine`` as asked.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine: unknown engine {engine!r}; valid: {', '.join(ENGINES)}")
    from ..point_light.geometry import PointLight
    if isinstance(light, PointLight) or light_method is not None:
        if view is not None or shininess is not None:
            raise ValueError("view, shininess: the point-light analysis covers the diffuse term only")
        from . import point_light as _pl       # a point light: L varies per pixel
        if by_operation:
            raise ValueError("by_operation: the attribution is not implemented for a point light")
        from ..point_light.pipeline import _check_options
        _check_options(None, None, eps, fallback)
        if not isinstance(light, PointLight):
            raise ValueError(f"light: expected an accuracy.PointLight, got {type(light).__name__}")
        return _pl.bound(method, na, nb, light, k, light_method=light_method or "per-pixel", dtype=dtype,
                         backend=backend, setup=setup, normalize=normalize)
    if engine == "jit" and not by_operation and _only is None and view is None:
        from . import compiled

        out = compiled.bound(method, na, nb, light, k, dtype=dtype, backend=backend, setup=setup,
                             eps=eps, fallback=fallback, normalize=normalize)
        if out is not None:
            return out
    if by_operation:
        from .attribution import attribute

        return attribute(method, na, nb, light, k, dtype=dtype, backend=backend, setup=setup, eps=eps,
                         fallback=fallback, view=view, shininess=shininess, normalize=normalize, affine=affine)
    cfg, batch, eps, shininess, fmt = shading._configure(
        method, na, nb, light, k, dtype=dtype, backend=backend, setup=setup, eps=eps,
        fallback=fallback, view=view, shininess=shininess, normalize=normalize)
    check_assumptions(backend)
    model = _ball.model(fmt, backend)
    if _only is not None:
        model = dataclasses.replace(model, only=_only)
    if not affine:
        model = dataclasses.replace(model, affine=False)
    ops, bk = BallOps(model), ball_backend(model)
    a_na, a_nb, a_light, a_view, kk = shading._arguments(cfg, batch, fmt)
    args = [_ball.Ball.exact(np.asarray(a, np.float64), model) for a in (a_na, a_nb, a_light)]
    b_view = None if a_view is None else _ball.Ball.exact(np.asarray(a_view, np.float64), model)
    channel = 0 if view is None else 1             # shade's: the specular term where a view is given

    def run(use_fallback, eps_):
        cfg_ = dataclasses.replace(cfg, use_fallback=use_fallback)
        with np.errstate(all="ignore"):
            out, _ = shading.compute(cfg_, *args, b_view, kk, eps_, shininess, bk=bk, ops=ops)
        return out.bound()[channel]                # (S, steps+1)

    return _assembled(run, cfg, batch, method, na, nb, light, k, dtype=dtype, backend=backend,
                      setup=setup, eps=eps, fallback=fallback, normalize=normalize)


def _assembled(run, cfg, batch, method, na, nb, light, k, **options):
    """The bound from ``run(use_fallback, eps)`` (S, steps+1): the fallback's bound (eps = inf:
    every scanline falls back) where the method took it, on its own backend, zero past each
    scanline's own k, in the batch's shape. Both engines end here."""
    out = run(False, 0.0)
    if cfg.use_fallback:
        taken = shading.fallback_taken(method, na, nb, light, k, **options)
        taken = np.asarray(taken).reshape(batch.size)
        if taken.any():
            out = np.where(taken[:, None], run(True, np.inf), out)
    if np.ndim(batch.k):
        out = np.where(np.arange(batch.steps + 1) <= batch.k[:, None], out, 0.0)
    return out.reshape(batch.shape + (batch.steps + 1,))


def attribute(*args, **kwargs):
    """The bound with its shares by operation: ``accuracy.analysis.attribution.attribute``."""
    from .attribution import attribute as _attribute

    return _attribute(*args, **kwargs)


__all__ = ["bound", "attribute", "ASSUMPTIONS", "check_assumptions", "xla_flag", "ENGINES"]
