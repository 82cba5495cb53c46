"""Exact operations and array operations on balls (``accuracy.analysis.ball``).

max and min are exact and 1-Lipschitz (the winner's radii where one ball lies wholly past
the other); ``where`` on an undecided ``Cond`` takes the hull of both branches;
``clamp_magnitude`` intersects with a range the mathematics guarantees; ``unit_quotient``
and ``UnitBall`` carry a unit vector's norm-wise bound (Dunkl & Williams). The array
operations (stack, concatenate, moveaxis, broadcast_to) move centres and radii together.
The library functions are ``accuracy.analysis.ball_libm``. Source: as
``accuracy.analysis.ball`` (Rump, Acta Numerica 19, 2010; Higham, sec. 3.3).
"""

from __future__ import annotations

import math

import numpy as np

from . import affine
from .ball import Ball, Cond, _root_map, _with
from .radii import UP, _report_divisor, _sub, _up
from .conditions import _cond
from .rounding import xp_of

SQRT3 = math.sqrt(3.0)


def _sided(xp, a_wins, b_wins, ra, rb):
    """A radius of max or min: the winner's where one ball lies wholly on its side (the
    result is then that value itself: max(0, x) of an x wholly below 0 is exactly 0), else
    the larger (max and min are 1-Lipschitz)."""
    return xp.where(a_wins, ra, xp.where(b_wins, rb, xp.maximum(ra, rb)))


def maximum(a, b):
    """max is exact and 1-Lipschitz: the larger centre, the larger radii - or the winner's
    radii where one ball (computed, or exact) lies wholly above the other."""
    a, b = _as_ball_pair(a, b)
    xp = xp_of(a.m, b.m, a.r, b.r, a.e, b.e)
    m = xp.maximum(a.m, b.m)
    r = _sided(xp, a.m - a.r >= b.m + b.r, b.m - b.r >= a.m + a.r, a.r, b.r)
    e = _sided(xp, a.m - a.e >= b.m + b.e, b.m - b.e >= a.m + a.e, a.e, b.e)
    out = Ball(m, r, e, a.model)
    if affine.any_part(a, b):
        # the computed max is a's wherever every computed a^ >= every b^, b's the other way
        out.a = affine.where_parts(a.m - a.r >= b.m + b.r, b.m - b.r >= a.m + a.r, a, b, out.r)
    return out


def minimum(a, b):
    """min: as ``maximum``, the sides swapped."""
    a, b = _as_ball_pair(a, b)
    xp = xp_of(a.m, b.m, a.r, b.r, a.e, b.e)
    m = xp.minimum(a.m, b.m)
    r = _sided(xp, a.m + a.r <= b.m - b.r, b.m + b.r <= a.m - a.r, a.r, b.r)
    e = _sided(xp, a.m + a.e <= b.m - b.e, b.m + b.e <= a.m - a.e, a.e, b.e)
    out = Ball(m, r, e, a.model)
    if affine.any_part(a, b):
        out.a = affine.where_parts(a.m + a.r <= b.m - b.r, b.m + b.r <= a.m - a.r, a, b, out.r)
    return out


def _as_ball_pair(a, b):
    if isinstance(a, Ball):
        return a, a._lift(b)
    return b._lift(a), b


def where(cond, a, b):
    """Elementwise branch; where ``cond`` is undecided, the hull of both branches."""
    c = _cond(cond)
    if not isinstance(a, Ball) and not isinstance(b, Ball):
        raise TypeError("where: neither branch is a Ball")
    a, b = _as_ball_pair(a, b)
    xp = xp_of(a.m, b.m, a.r, b.r, a.e, b.e)
    shape = xp.broadcast_shapes(c.shape, a.shape, b.shape)
    t, f = xp.broadcast_to(c.maybe_true, shape), xp.broadcast_to(c.maybe_false, shape)
    am, ar, ae = (xp.broadcast_to(v, shape) for v in (a.m, a.r, a.e))
    bm, br, be = (xp.broadcast_to(v, shape) for v in (b.m, b.r, b.e))
    both = t & f
    m = xp.where(t, am, bm)
    gap = xp.abs(am - bm)
    r = xp.where(both, xp.maximum(ar, gap + br), xp.where(t, ar, br))
    e = xp.where(both, xp.maximum(ae, gap + be), xp.where(t, ae, be))
    out = Ball(m, _up(r), _up(e), a.model)
    if affine.any_part(a, b):
        out.a = affine.where_parts(t & ~f, f & ~t, a, b, out.r)
    return out


def clamp_magnitude(b: Ball, bound: float) -> Ball:
    """b intersected with [-bound, bound]: a fact of the mathematics the arithmetic cannot
    see (a component of a unit vector), which every computed and exact value obeys."""
    xp = xp_of(b.m, b.r, b.e)
    m = xp.clip(xp.where(xp.isfinite(b.m), b.m, 0.0), -bound, bound)
    shift = xp.abs(b.m - m)
    cap = bound + xp.abs(m)
    out = Ball(m, xp.minimum(b.r + shift, cap), xp.minimum(b.e + shift, cap), b.model)
    if b.a is not None:
        # the part holds about the old centre: kept where the centre did not move (a NaN
        # centre moved)
        moved = ~(shift == 0)
        out.a = affine.Aff({j: xp.where(moved, 0.0, v) for j, v in b.a.g.items()},
                           xp.where(moved, out.r, b.a.rr))
    return out


def unit_quotient(q: Ball, v: Ball, norm: Ball, gamma3: float) -> Ball:
    """q = where(norm > 0, v / norm, 0) for a 3-vector v (last axis) and norm = sqrt(dot3(v, v))
    as the code computes them (``setup.geometry``'s tangent), tightened by the norm-wise bound the componentwise radii cannot see: dividing a
    vector by its own length discards the error along it.

    Dunkl & Williams (Amer. Math. Monthly 71, 1964): |x/|x| - y/|y|| <= 2 |x - y| / (|x| + |y|).
    With m the centre of v, rho = |m|, R = |(r_1, r_2, r_3)| (every computed v^ lies within R
    of m) and rho_lo = max(rho - R, 0) <= |v^|:

        |v^/|v^| - m/rho| <= d = 2 R / (rho + rho_lo)

    and the code's roundings: d^ = fl(dot3(v^, v^)) = |v^|^2 (1 + e) + h, |e| <= gamma_3,
    |h| <= 6 tiny (five operations, each within the smallest normal of an underflow:
    Higham eq. 3.5, a fused multiply-add only drops roundings); s^ = sqrt(d^)(1 + e_s) + F,
    |e_s| <= 2u D_sqrt; q^_i = (v^_i / s^)(1 + e_d) + h_d, |e_d| <= u_d, |h_d| <= tiny, with u_d = u
    under numpy and u + rho (1 + u) under jax, whose XLA takes the quotient as v * (1 / s)
    (``rounding.Model.quotient_slack``). So
    s^ / |v^| lies in [q_lo, q_hi], q_lo = sqrt(1 - gamma_3 - 6 tiny / rho_lo^2)(1 - 2u D_sqrt)
    - F / rho_lo, q_hi likewise, and

        |q^_i - m_i / rho| <= d + (|m_i| / rho + d) t + tiny,
        t = max((1 + u_d) / q_lo - 1, 1 - (1 - u_d) / q_hi).

    The exact value v*/|v*| (no roundings) is within 2 E / (rho + max(rho - E, 0)) of m / rho,
    E = |(e_1, e_2, e_3)|, wherever rho > E (then v* != 0). Each componentwise radius of q is
    cut to these (plus |q_i's centre - m_i / rho|, the float64 centres' own rounding), for r
    where rho_lo > 0 and q_lo > 0 (then every computed s^ >= q_lo rho_lo > 0: the code took
    the quotient, even where the ball of ``norm``, a sum of squares whose ball cannot see
    that it is >= 0, left the branch undecided), for e where rho > E (v* != 0, so its norm
    is positive); elsewhere q is left as the arithmetic made it.
    """
    model = v.model
    u, tiny = model.u, model.tiny
    xp = xp_of(q.m, q.r, q.e, v.m, v.r, v.e)
    ulps, floor = model.libm("sqrt")
    vm, vr, ve = v._full()
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        rho_c = xp.sqrt((vm * vm).sum(-1))
        rho = rho_c * (1 - 2.0 ** -48)                         # a lower bound of |m|
        big_r = xp.sqrt((vr * vr).sum(-1)) * UP
        big_e = xp.sqrt((ve * ve).sum(-1)) * UP
        # m / |m|, within 4 u_c of it (6 compiled: XLA divides by a reciprocal's product)
        mh = vm / xp.where(rho_c > 0, rho_c, 1.0)[..., None]
        off = (xp.abs(q.m - mh) + (6 if model.compiled else 4) * model.uc * xp.abs(mh)).astype(xp.float64) * UP \
            + _sub(model)

        def dw(big):
            lo = xp.maximum(rho - big, 0.0)
            return xp.where(rho > 0, 2 * big / (rho + lo), xp.inf), lo

        d_r, lo_r = dw(big_r)
        _report_divisor(xp, lo_r)                              # divided by below, squared
        sq = 2 * u * ulps
        t_rel = xp.where(lo_r > 0, 6 * tiny / lo_r ** 2, xp.inf)
        f_rel = xp.where(lo_r > 0, floor / lo_r, xp.inf)
        q_lo = xp.sqrt(xp.maximum(1 - gamma3 - t_rel, 0.0)) * (1 - sq) - f_rel
        q_hi = xp.sqrt(1 + gamma3 + t_rel) * (1 + sq) + f_rel
        u_d = model.quotient_error()
        t = xp.where(q_lo > 0, xp.maximum((1 + u_d) / q_lo - 1, 1 - (1 - u_d) / q_hi), xp.inf)
        r_dw = _up(d_r[..., None] + (xp.abs(mh) + d_r[..., None]) * t[..., None] + tiny + off)
        d_e, _ = dw(big_e)
        e_dw = _up(d_e[..., None] + off)
    # every computed |v^| >= rho_lo and s^ >= q_lo |v^|: where both are positive the code
    # divided (s^ > 0), whatever the ball of ``norm`` (a sum of squares' ball cannot see
    # that it is >= 0) decided
    ok_r = ((lo_r > 0) & (q_lo > 0))[..., None] & xp.isfinite(r_dw)
    ok_e = (rho > big_e)[..., None] & xp.isfinite(e_dw)
    r = xp.where(ok_r, xp.minimum(q.r, r_dw), q.r)
    e = xp.where(ok_e, xp.minimum(q.e, e_dw), q.e)
    part = q.a
    # the same bounds in the 2-norm, for a dot product with q (``UnitBall.tighten_dot``): the
    # rounding part x_i ((1 + e_d) / (s^/|v^|) - 1) + h_d has norm <= t |x| + sqrt(3) tiny, |x| = 1
    with np.errstate(invalid="ignore", over="ignore"):
        off_n = xp.sqrt((off * off).sum(-1)) * UP
        n_r = xp.where(ok_r[..., 0], _up(d_r + t + SQRT3 * tiny + off_n), xp.inf)
        n_e = xp.where(ok_e[..., 0], _up(d_e + off_n), xp.inf)
    return _with(UnitBall(q.m, r, e, model, n_r, n_e), part)


class UnitBall(Ball):
    """A ball of a 3-vector (last axis) that also knows 2-norm radii: every computed value
    within ``norm_r`` of the centre, the exact one within ``norm_e`` (inf: unknown). Made by
    ``unit_quotient``; an operation on it gives a plain ``Ball``, except ``ops.dot3``, which
    asks ``tighten_dot`` for the norm-wise bound of a dot product with it."""

    def __init__(self, m, r, e, model, norm_r, norm_e):
        xp = xp_of(norm_r, norm_e)
        super().__init__(m, r, e, model)
        self.norm_r, self.norm_e = xp.asarray(norm_r, xp.float64), xp.asarray(norm_e, xp.float64)

    def tighten_dot(self, a, out):
        """``out`` = the ball of dot3(a, self) as the arithmetic made it, cut to the norm-wise
        bound (Cauchy-Schwarz; the dot product's roundings, Higham eq. 3.5):

            |a^ . b^ - m_a . m_b| <= |a^| R_b + sum_i |m_b,i| r_a,i,   |a^| <= |m_a| + |r_a|
            |fl(a^ . b^) - a^ . b^| <= gamma_3 |a^| |b^| + 6 tiny,      |b^| <= |m_b| + R_b

        (the exact value likewise with e and E_b, no roundings), plus the float64 centre's own
        rounding (4 u64 sum |m_a,i m_b,i|)."""
        if not isinstance(a, Ball):
            a = Ball.exact(xp_of(a).asarray(a, np.float64), self.model)
        xp = xp_of(self.m, self.r, self.e, self.norm_r, self.norm_e, out.m, out.r, out.e, a.m, a.r, a.e)
        u, tiny = self.model.u, self.model.tiny
        g3 = 3 * u / (1 - 3 * u)
        am, ar, ae = a._full()
        bm = self.m
        with np.errstate(invalid="ignore", over="ignore"):
            na = xp.sqrt((am * am).sum(-1)) * UP
            nb = xp.sqrt((bm * bm).sum(-1)) * UP
            a_hi = na + xp.sqrt((ar * ar).sum(-1)) * UP
            a_ex = na + xp.sqrt((ae * ae).sum(-1)) * UP
            c64 = ((4 * self.model.uc * xp.abs(am * bm).sum(-1) + xp.abs(out.m - (am * bm).sum(-1)))
                   .astype(xp.float64) * UP + 3 * _sub(self.model))
            r = a_hi * self.norm_r + (xp.abs(bm) * ar).sum(-1) + g3 * a_hi * (nb + self.norm_r) + 6 * tiny + c64
            e = a_ex * self.norm_e + (xp.abs(bm) * ae).sum(-1) + c64
            r, e = _up(r), _up(e)
        r = xp.where(xp.isfinite(r), xp.minimum(out.r, r), out.r)
        e = xp.where(xp.isfinite(e), xp.minimum(out.e, e), out.e)
        return _with(Ball(out.m, r, e, self.model), out.a)


def stack(balls, axis=0):
    balls = list(balls)
    if all(isinstance(b, Cond) for b in balls):
        xp = xp_of(*(b.maybe_true for b in balls))
        return Cond(xp.stack([b.maybe_true for b in balls], axis=axis),
                    xp.stack([b.maybe_false for b in balls], axis=axis))
    model = next(b.model for b in balls if isinstance(b, Ball))
    balls = [b if isinstance(b, Ball) else Ball.exact(b, model) for b in balls]
    shape = np.broadcast_shapes(*(b.shape for b in balls))
    from .split import Split

    if all(isinstance(b, Split) for b in balls):     # a recurrence step's values, kept split
        keys = ("m", "rl", "el", "sr", "se")
        xp = xp_of(*(getattr(b, k) for b in balls for k in keys))
        parts = [[xp.broadcast_to(getattr(b, k), shape) for b in balls] for k in keys]
        return Split(*(xp.stack(p, axis=axis) for p in parts), model, balls[0].seen)
    xp = xp_of(*(a for b in balls for a in (b.m, b.r, b.e)))
    parts = [[xp.broadcast_to(getattr(b, k), shape) for b in balls] for k in ("m", "r", "e")]
    out = Ball(*(xp.stack(p, axis=axis) for p in parts), model)
    if affine.any_part(*balls):
        out.a = affine.stacked(balls, lambda vs: xp.stack(vs, axis=axis), [shape] * len(balls))
    return out


def concatenate(balls, axis=0):
    balls = list(balls)
    model = next(b.model for b in balls if isinstance(b, Ball))
    balls = [b if isinstance(b, Ball) else Ball.exact(b, model) for b in balls]
    full = [b._full() for b in balls]
    xp = xp_of(*(a for f in full for a in f))
    out = Ball(*(xp.concatenate([f[i] for f in full], axis=axis) for i in range(3)), model)
    if affine.any_part(*balls):
        out.a = affine.stacked(balls, lambda vs: xp.concatenate(vs, axis=axis), [b.shape for b in balls])
    return out


def moveaxis(b: Ball, src, dst):
    xp = xp_of(b.m, b.r, b.e)
    m, r, e = b._full()
    out = Ball(xp.moveaxis(m, src, dst), xp.moveaxis(r, src, dst), xp.moveaxis(e, src, dst), b.model)
    return _with(out, b._part_map(lambda v: xp.moveaxis(v, src, dst)))


def broadcast_to(b: Ball, shape):
    xp = xp_of(b.m, b.r, b.e)
    m, r, e = b._full()
    out = Ball(xp.broadcast_to(m, shape), xp.broadcast_to(r, shape), xp.broadcast_to(e, shape), b.model)
    return _root_map(_with(out, b._part_map(lambda v: xp.broadcast_to(v, shape))), b,
                     lambda v: xp.broadcast_to(v, shape))


def ones_like(b: Ball):
    return Ball.exact(np.ones(b.shape), b.model)


def zeros_like(b):
    if isinstance(b, Cond):
        return Cond(np.zeros(b.shape, bool), np.ones(b.shape, bool))
    return Ball.exact(np.zeros(b.shape), b.model)


__all__ = ["maximum", "minimum", "where", "clamp_magnitude", "unit_quotient", "UnitBall", "stack",
           "concatenate", "moveaxis", "broadcast_to", "ones_like", "zeros_like"]
