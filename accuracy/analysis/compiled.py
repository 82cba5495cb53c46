"""The analysis compiled: the same balls traced into one XLA program, a recurrence one scan.

``accuracy.analysis.bound`` runs the pipeline's code on balls in numpy: three float64
arrays a value and a dozen array passes a rounding, a Python loop a recurrence step.
Here the same code (``shading.compute`` on ``BallOps``, every function of
``accuracy.analysis.ball``) is traced with jax arrays in the balls' places: each ball
operation becomes a few elementwise XLA operations that fuse, and ``recur``'s step loop
becomes one ``lax.scan`` (``accuracy.analysis.recur``). The program is compiled once per
method, format, backend, setup, fallback, shape, largest k and ``recur.NORM`` (a
per-scanline k and eps are its arguments) and cached.

Same analysis, same model (``accuracy.analysis.ball``), with these differences, each on
the side of the bound:

- the tests a numpy ball makes of a whole array before adding a term (``low.any()``:
  could a value underflow?) are elementwise here, so the terms are the same;
- the centres' operations are XLA's: its float64 library functions (jax's float64
  records in ``accuracy/data/libm_errors.json``, normal arguments: acos 1.384 ulps, cos
  0.561, sin 0.513, atan2 0.510, sqrt 0.5; subnormal arguments read as zero, which for
  sqrt's lower end point only widens the ball), its fused multiply-adds (one
  rounding fewer), and its rewrites of float64 expressions: a division by a constant as a
  product with the reciprocal (two roundings where the model has one), (a / b) / c as
  a / (b c) (as many), a / sqrt(b) as a * rsqrt(b) (XLA's float64 rsqrt within
  LIBM_ULPS of 1 / sqrt, then the product). A centre's division is taken with
  1 + 2 LIBM_ULPS times float64's unit roundoff,
  and the margin for a library function's centre and end points is 16 float64 units
  (``ball_libm._libm_round``: at least 8 ulps for two evaluations, against 4 for
  glibc's in numpy). The radii's expressions are rounded up by ``radii.UP``, far above
  any of this;
- XLA on CPU compiles under the LLVM attribute ``denormal-fp-math = preserve-sign``, so
  a float64 subnormal may read as zero, and a radius of zero means "exact" (no
  underflow term follows). Every positive radius is held at 2^-1022 or more
  (``radii._up_traced``), and the centres' underflow unit is the smallest normal, not the
  subnormal spacing (``Model.sub_c``, ``radii._sub``). What a flush can still
  drop is a term below 2^-1022 inside one expression. Where that makes a radius r (the
  computed value's) zero, the unrounded result it bounds lies within a few 2^-1022 of a
  zero centre, and no nonzero sum, product or quotient of numbers of these formats is
  that small (the least is 2^-298, a product of two float32 subnormals), so the value is
  exactly zero, as the zero radius says. (The exact value's radius e has no such grid;
  its dropped terms are among the next.) Elsewhere the dropped terms are below 2^-1000,
  amplified by the analysis's growth factors and by divisions, 1 / (|y| - r) for a
  divisor ball y; every bound is raised by 2^-50 of itself plus ``FLUSH`` (2^-800),
  which covers them wherever those factors stay below 2^200 - every divisor ball bounded
  away from zero by 2^-200, as the normalized inputs, k and the angles' sines here are.
  Both are checked at run time: XLA's float64 functions against mpmath on fixed arguments
  once a process (``xla_libm_errors``, within ``LIBM_ULPS``), and every divisor's gap
  returned by the program (``radii.DIVISORS``); where either fails, a warning, and the
  numpy engine gives the bound;
- the checks ``recur`` makes of a step (linear in its carry, no constant term) cannot
  stop a traced program: they are returned beside the bound (``recur.CHECKS``), and where
  one fails (the forward differences of the fast-Phong methods add a constant) the
  program built with ``recur.COMPONENTWISE`` runs instead, every recurrence of the
  method componentwise, as numpy takes its componentwise loop then;
- after an exact zero (t = 0 / k at n = 0) the numpy engine marks the radius with a
  float64 subnormal and so adds the format's smallest normal at the next operations; the
  compiled engine does not (the value is exactly zero, as above). There, at n = 0 only,
  it is tighter by a few of the format's smallest normals.

Only formats narrower than float64 are compiled: their centres are float64, as in numpy.
For float64 the numpy analysis carries its centres in long double, which XLA has not, so
``bound`` runs it there. Attribution (``by_operation``) and point lights stay on the
numpy analysis. The program runs on the CPU (``jax.default_device``), whatever other
devices jax has: the declared library errors are the CPU's. Fast-math XLA flags are
refused (``check_assumptions``) for either backend, since the analysis is an XLA program.

Tracing and execution run under ``jax.enable_x64`` (a context, never global state).
"""

from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np

from .. import shading
from . import ball as _ball
from . import radii as _radii
from . import recur as _recur
from .arith import BallOps, backend as ball_backend

FLUSH = 2.0 ** -800
LIBM_ULPS = _radii.XLA_LIBM_ULPS     # what the centres' margin assumes of XLA's float64 functions (module docstring)



class _NotAssumed(Exception):
    """A divisor ball within ``radii.TINY_DIVISOR`` of zero: the compiled engine's bound is not one."""


def _sample_arguments():
    """The arguments XLA's float64 functions are checked on: fixed (seeded), 1024 or so each -
    uniform over the domain, dense near the end points and near 0, large for sin and cos."""
    rng = np.random.default_rng(20261224)
    near1 = 1.0 - 2.0 ** -rng.uniform(1, 52, 256)
    unit = np.concatenate([rng.uniform(-1, 1, 512), near1, -near1, [-1.0, 1.0, 0.5, -0.5]])
    trig = np.concatenate([rng.uniform(-4, 4, 512), rng.uniform(-2.0 ** 20, 2.0 ** 20, 256),
                           2.0 ** -rng.uniform(1, 60, 256)])
    pos = np.concatenate([rng.uniform(0, 4, 512), 2.0 ** rng.uniform(-1000, 1000, 512)])
    y, x = rng.normal(size=(2, 1024)) * 2.0 ** rng.uniform(-30, 30, (2, 1024))
    return {"acos": (unit,), "cos": (trig,), "sin": (trig,), "sqrt": (pos,), "atan2": (y, x),
            "rsqrt": (pos[pos > 0],)}


@functools.lru_cache(maxsize=1)
def xla_libm_errors() -> dict:
    """XLA's float64 acos, atan2, cos, sin, sqrt and rsqrt on this CPU: the largest error in float64
    ulps of the exact value over ``_sample_arguments``, by ``accuracy.libm``'s own evaluation
    (jax.jit, as the pipeline calls it) and exact values (mpmath, a private context).
    Measured once a process, the first time the compiled analysis runs: the centres'
    margin assumes LIBM_ULPS, and the records in ``accuracy/data/libm_errors.json`` come
    from another machine's jaxlib."""
    import jax

    from ..libm.errors import errors
    from ..libm.evaluate import evaluate, exact

    out = {}
    with jax.default_device(jax.devices("cpu")[0]):
        for name, args in _sample_arguments().items():
            got = evaluate(name, "float64", "jax", args)
            ulps, _ = errors(got, *exact(name, "float64", args), "float64")
            out[name] = float(np.max(ulps))
    return out


def available(fmt) -> bool:
    """Whether the compiled analysis covers this format (centres float64: below float64)."""
    return fmt.precision < 53


@functools.lru_cache(maxsize=1)
def _register():
    """Balls, unit balls and conditions as jax pytrees (a scan's carry may hold them); once."""
    from jax import tree_util

    B = _ball
    tree_util.register_pytree_node(
        B.Ball, lambda b: ((b.m, b.r, b.e), b.model), lambda model, c: B.Ball._of(*c, model))
    tree_util.register_pytree_node(
        B.UnitBall, lambda b: ((b.m, b.r, b.e, b.norm_r, b.norm_e), b.model),
        lambda model, c: _unit(model, *c))
    tree_util.register_pytree_node(
        B.Cond, lambda c: ((c.maybe_true, c.maybe_false), None), lambda _, c: _cond(*c))


def _unit(model, m, r, e, nr, ne):
    u = object.__new__(_ball.UnitBall)
    u.m, u.r, u.e, u.model, u.norm_r, u.norm_e = m, r, e, model, nr, ne
    return u


def _cond(t, f):
    c = object.__new__(_ball.Cond)
    c.maybe_true, c.maybe_false = t, f
    return c


def _program(cfg, model, use_fallback, componentwise=False):
    """``shading.compute`` on traced balls: (na, nb, light, k, eps) -> (bound, checks passed);
    ``componentwise``: every recurrence as its componentwise loop (no checks)."""
    return _built(cfg, model, use_fallback, componentwise, _recur.NORM)


@functools.lru_cache(maxsize=64)
def _built(cfg, model, use_fallback, componentwise, norm):
    """``_program``, keyed also on ``recur.NORM`` (read while tracing)."""
    import jax
    import jax.numpy as jnp

    _register()
    ops, bk = BallOps(model), ball_backend(model)
    cfg_ = dataclasses.replace(cfg, use_fallback=use_fallback)

    def run(na, nb, light, k, eps):
        if jnp.asarray(1.0, np.float64).dtype != np.float64:
            raise RuntimeError("the compiled analysis traces under jax.enable_x64 only (float64 balls)")
        args = [_ball.Ball.exact(a, model) for a in (na, nb, light)]
        checks, gaps = [], []
        token, token_c = _recur.CHECKS.set(checks), _recur.COMPONENTWISE.set(componentwise)
        token_d = _radii.DIVISORS.set(gaps)
        try:
            out, _ = shading.compute(cfg_, *args, None, k, eps, None, bk=bk, ops=ops)
        finally:
            _recur.CHECKS.reset(token)
            _recur.COMPONENTWISE.reset(token_c)
            _radii.DIVISORS.reset(token_d)
        # (S, steps+1): diffuse; FLUSH absolute for the smallest bounds, 2^-50 relative above
        # (an absolute 2^-800 is lost in the rounding of any bound above 2^-747)
        b = out.bound()[0] * (1 + 2.0 ** -50) + FLUSH
        ok = jnp.all(jnp.stack([jnp.asarray(c, bool) for c in checks])) if checks else jnp.asarray(True)
        # every divisor ball's gap from zero (``radii.DIVISORS``)
        assumed = jnp.all(jnp.stack([jnp.asarray(g, bool) for g in gaps])) if gaps else jnp.asarray(True)
        return b, ok, assumed

    return jax.jit(run)


def bound(method, na, nb, light, k, *, dtype="float32", backend="jax", setup="acos", eps=0.0,
          fallback="constant", normalize=True):
    """``accuracy.analysis.bound`` (diffuse, a directional light) by the compiled analysis:
    the same per-sample bound, or None where it does not apply (float64: then the numpy
    analysis is the one to run)."""
    import jax

    from . import _assembled, check_assumptions

    cfg, batch, eps, _, fmt = shading._configure(
        method, na, nb, light, k, dtype=dtype, backend=backend, setup=setup, eps=eps,
        fallback=fallback, view=None, shininess=None, normalize=normalize)
    check_assumptions("jax", device=False)   # the analysis itself is an XLA program (on the CPU), whatever backend
    if not available(fmt):
        return None
    off = {f: v for f, v in xla_libm_errors().items() if not v <= LIBM_ULPS}
    if off:
        warnings.warn(f"engine='jit': XLA's float64 {', '.join(f'{f} errs by {v:.3g} ulps' for f, v in off.items())} "
                      f"on this CPU, more than the {LIBM_ULPS:g} the compiled analysis assumes: the numpy "
                      "engine gives the bound", RuntimeWarning, stacklevel=3)
        return None
    model = dataclasses.replace(_ball.model(fmt, backend), compiled=True, affine=False)
    a_na, a_nb, a_light, _, kk = shading._arguments(cfg, batch, fmt)
    arrays = [np.asarray(a, np.float64) for a in (a_na, a_nb, a_light)]

    def run(use_fallback, eps_):
        # on the CPU (the libm errors and XLA's arithmetic are the CPU's), float64 balls
        with jax.enable_x64(True), jax.default_device(jax.devices("cpu")[0]):
            out, ok, assumed = _program(cfg, model, use_fallback)(*arrays, kk, eps_)
            if bool(ok) and bool(assumed):
                return np.asarray(out)
            if bool(assumed):    # a step failed recur's checks: numpy's componentwise loop
                out, _, assumed = _program(cfg, model, use_fallback, True)(*arrays, kk, eps_)
                if bool(assumed):
                    return np.asarray(out)
            raise _NotAssumed

    # the branch the method took comes from its own program (outside the analysis's x64 scope)
    try:
        return _assembled(run, cfg, batch, method, na, nb, light, k, dtype=dtype, backend=backend,
                          setup=setup, eps=eps, fallback=fallback, normalize=normalize)
    except _NotAssumed:
        warnings.warn(f"engine='jit': a divisor of {method}'s analysis lies within 2^-200 of zero, where the "
                      "compiled engine's flush-to-zero argument does not hold: the numpy engine gives the bound",
                      RuntimeWarning, stacklevel=3)
        return None


__all__ = ["bound", "available", "FLUSH"]
