"""The analysis compiled: the same balls traced into one XLA program, a recurrence one scan.

``accuracy.analysis.bound`` runs the pipeline's code on balls in numpy: three float64
arrays a value and a dozen array passes a rounding, a Python loop a recurrence step.
Here the same code (``shading.compute`` on ``BallOps``, every function of
``accuracy.analysis.ball``) is traced with jax arrays in the balls' places: each ball
operation becomes a few elementwise XLA operations that fuse, and ``recur``'s step loop
becomes one ``lax.scan`` (``accuracy.analysis.recur``). The program is compiled once per
method, format, backend, shape and k and cached.

Same analysis, same model (``accuracy.analysis.ball``), with three differences, each
on the side of the bound:

- the tests a numpy ball makes of a whole array before adding a term (``low.any()``:
  could a value underflow?) are elementwise here, so the terms are the same;
- XLA may contract the centres' and radii's float64 expressions into fused multiply-adds
  (a contraction drops a rounding: the centres' model admits it, and the radii are
  rounded up by a factor, ``ball.UP``, far above a few float64 roundings), and on CPU it
  compiles under the LLVM attribute ``denormal-fp-math = preserve-sign``, so a float64
  subnormal may read as zero. A radius of zero means "exact" (no underflow term follows),
  so every positive radius is held at 2^-1022 or more (``ball._up_traced``) and the
  centre's underflow term is the smallest normal, not the subnormal spacing. What a flush
  can still drop is a term below 2^-1022 inside one expression; where that makes a
  radius zero, the unrounded result it bounds lies within N 2^-1022 of a zero centre, and
  no nonzero sum, product or quotient of numbers of these formats is that small (the
  least is 2^-298, a product of two float32 subnormals), so the value is exactly zero, as
  the zero radius says. Elsewhere the dropped terms are below 2^-1000 and every bound
  is raised by ``FLUSH`` (2^-800), far above what they can add up to through the
  analysis's growth factors and far below any error a format can make. (After an exact
  zero the numpy engine marks its radius with a float64 subnormal and so adds the
  format's smallest normal; the compiled engine may not: the one place it is tighter.)
- the checks ``recur`` makes of a step (linear in its carry, no constant term) cannot
  stop a traced program: they are returned beside the bound (``recur.CHECKS``), and where
  one fails (the forward differences of the fast-Phong methods add a constant) the
  program built with ``recur.COMPONENTWISE`` runs instead, as numpy takes its
  componentwise loop then.

Only formats narrower than float64 are compiled: their centres are float64 (u_c = 2^-53),
as in numpy. For float64 the numpy analysis carries its centres in long double, which
XLA has not, so ``bound`` runs it there. Attribution (``by_operation``) and point lights
stay on the numpy analysis.

Tracing and execution run under ``jax.enable_x64`` (a context, never global state).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from .. import shading
from . import ball as _ball
from . import recur as _recur
from .arith import BallOps, backend as ball_backend

FLUSH = 2.0 ** -800


def available(fmt) -> bool:
    """Whether the compiled analysis covers this format (centres float64: below float64)."""
    return fmt.precision < 53


def _register():
    """Balls, unit balls and conditions as jax pytrees (a scan's carry may hold them)."""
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


@functools.lru_cache(maxsize=1)
def _registered():
    _register()
    return True


@functools.lru_cache(maxsize=64)
def _program(cfg, model, use_fallback, componentwise=False):
    """``shading.compute`` on traced balls: (na, nb, light, k, eps) -> (bound, checks passed);
    ``componentwise``: every recurrence as its componentwise loop (no checks)."""
    import jax
    import jax.numpy as jnp

    _registered()
    ops, bk = BallOps(model), ball_backend(model)
    cfg_ = dataclasses.replace(cfg, use_fallback=use_fallback)

    def run(na, nb, light, k, eps):
        args = [_ball.Ball.exact(a, model) for a in (na, nb, light)]
        checks = []
        token, token_c = _recur.CHECKS.set(checks), _recur.COMPONENTWISE.set(componentwise)
        try:
            out, _ = shading.compute(cfg_, *args, None, k, eps, None, bk=bk, ops=ops)
        finally:
            _recur.CHECKS.reset(token)
            _recur.COMPONENTWISE.reset(token_c)
        b = out.bound()[0] + FLUSH                      # (S, steps+1): diffuse
        ok = jnp.all(jnp.stack([jnp.asarray(c, bool) for c in checks])) if checks else jnp.asarray(True)
        return b, ok

    return jax.jit(run)


def bound(method, na, nb, light, k, *, dtype="float32", backend="jax", setup="acos", eps=0.0,
          fallback="constant", normalize=True):
    """``accuracy.analysis.bound`` (diffuse, a directional light) by the compiled analysis:
    the same per-sample bound, or None where it does not apply (float64: then the numpy
    analysis is the one to run)."""
    import jax

    from . import check_assumptions

    cfg, batch, eps, _, fmt = shading._configure(
        method, na, nb, light, k, dtype=dtype, backend=backend, setup=setup, eps=eps,
        fallback=fallback, view=None, shininess=None, normalize=normalize)
    check_assumptions(backend)
    if not available(fmt):
        return None
    model = dataclasses.replace(_ball.model(fmt, backend), compiled=True)
    a_na, a_nb, a_light, _, kk = shading._arguments(cfg, batch, fmt)
    arrays = [np.asarray(a, np.float64) for a in (a_na, a_nb, a_light)]
    def run(use_fallback, eps_):
        out, ok = _program(cfg, model, use_fallback)(*arrays, kk, eps_)
        if not bool(ok):        # a step failed recur's checks: numpy's componentwise loop
            out, _ = _program(cfg, model, use_fallback, True)(*arrays, kk, eps_)
        return np.asarray(out)

    with jax.enable_x64(True):
        out = run(False, 0.0)
        if cfg.use_fallback:
            taken = shading.fallback_taken(method, na, nb, light, k, dtype=dtype, backend=backend,
                                           setup=setup, eps=eps, fallback=fallback, normalize=normalize)
            taken = np.asarray(taken).reshape(batch.size)
            if taken.any():
                out = np.where(taken[:, None], run(True, np.inf), out)
    if np.ndim(batch.k):
        out = np.where(np.arange(batch.steps + 1) <= batch.k[:, None], out, 0.0)
    return out.reshape(batch.shape + (batch.steps + 1,))


__all__ = ["bound", "available", "FLUSH"]
