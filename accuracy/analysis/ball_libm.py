"""The library functions on balls: sqrt, acos, cos, sin, atan2 and pow (``accuracy.analysis.ball``).

Each propagates its argument's radii through the exact function and adds the function's
measured, declared error for the backend (``accuracy.libm``):

    |f^(x^) - f(x^)| <= D ulp(f(x^)) + floor,   ulp(y) = 2 u max(binade(|y|), tiny),

with the centre's own evaluation (in ``Model.centre``) on top; the floor only where a value
may be subnormal (``_libm_round``). sqrt, acos and pow (in its base, for a fixed exponent
s > 0) are monotone, so the interval's end points bound them; sin and cos use
|f(x + t) - f(x)| <= |f'(x)| |t| + t^2 / 2; atan2 moves by at most |(dy, dx)| over the box's
distance from 0. Source: as ``accuracy.analysis.ball`` (Rump, Acta Numerica 19, 2010;
Higham, sec. 3.3).
"""

from __future__ import annotations

import math

import numpy as np

from . import affine
from .ball import Ball, _with
from .radii import UP, _up, below_tiny, binade
from .rounding import xp_of

def _may_be_subnormal(xp, m, r, tiny):
    """Whether a value within r of m may be subnormal in the format: not exactly zero, and
    [|m| - r, |m| + r] reaches below the smallest normal ``tiny`` (``radii.below_tiny``, the
    test a rounding's underflow term takes)."""
    am = xp.abs(m).astype(np.float64)
    r = xp.asarray(r, np.float64)
    return below_tiny(am, r, tiny) & ((am > 0) | (r > 0))


def _libm_round(b: Ball, m, r, e, function: str, aff=None, args=None, arg_floor=None) -> Ball:
    """Add a library function's declared error and the centre's own evaluation to a ball
    whose r, e already hold the propagated input error (``aff``: the result's affine part
    before them, ``accuracy.analysis.affine``: r is cut to it, and they join its remainder).

    The declared absolute floor (``libm.declared_abs_floor``: what a backend does with a
    subnormal, XLA's flushes; 8 for jax's float64 atan2, which returns -pi for a subnormal
    y > 0 and x < 0) holds in the subnormal class only - an argument or the exact result
    subnormal - so it is added where one of the computed arguments ``args`` (default b) may
    be subnormal in the format; where only the result's ball may be, the floor measured for
    that part of the class (``libm.declared_abs_floor_result``: a flushed result, at most
    the smallest normal, where pow's flushed argument errs by 2^-8); nowhere else."""
    xp = xp_of(m, r, e)
    ulps, floor = b.model.libm(function)
    if arg_floor is not None:
        floor = min(floor, arg_floor)
    am = xp.abs(m).astype(xp.float64)
    r = affine.tightened(xp.asarray(r, xp.float64), aff)
    if b.model.only is not None and not b.model.only.counts(function):
        return _with(Ball(m, _up(r), _up(e), b.model), aff)   # its own error left out (attribution)
    # the centres' own evaluation of the centre and of the end points: within 4 ulps of
    # their type (glibc's double and long double acos, sin, cos, sqrt are within 1 or 2;
    # the margin covers the end-point evaluations too)
    # (the compiled analysis's centres are XLA's functions - its float64 acos within 1.3-1.5
    # ulps, sqrt, sin, cos, atan2 within 0.51 measured here - and twice the margin)
    c64 = (16 if b.model.compiled else 8) * b.model.uc * (am + r) + 1e-300
    # ulp(y) = 2u 2^max(floor(log2 |y|), emin) (the declared errors' unit): the binade of
    # |f(x^)| <= |m| + r + c64, and the smallest normal's below it
    ulp_hi = 2 * b.model.u * xp.maximum(binade((am + r + c64) * UP), b.model.tiny)
    if floor:
        tiny = b.model.tiny
        arg_sub = False
        for a in ((b,) if args is None else args):
            arg_sub = arg_sub | _may_be_subnormal(xp, a.m, a.r, tiny)
        res_sub = _may_be_subnormal(xp, m, r + c64, tiny)
        floor = xp.where(arg_sub, floor, xp.where(res_sub, b.model.libm_result_floor(function), 0.0))
    own = ulps * ulp_hi + floor + c64
    out = Ball(m, _up(r + own), _up(e + c64), b.model)
    if aff is not None:
        out.a = affine.Aff(aff.g, _up(aff.rr + own))
    return out


def _taylor(x: Ball, slope, curvature):
    """The affine part of f(x) from x's (``affine``): f'(m) times it, plus the remainder
    sup |f''| R^2 / 2 over the ball of radius R = x.r (``curvature``: that sup, rounded up;
    inf where the ball leaves f's domain) and the slope's own error (computed in the
    centres' type, within 2^-40 of f'(m) relative); None where x has no affine part."""
    if x.a is None:
        return None
    xp = xp_of(x.m, x.r, slope, curvature)
    with np.errstate(invalid="ignore", over="ignore"):
        ok = xp.isfinite(curvature) & xp.isfinite(slope)
        s = xp.where(ok, slope, 0.0)
        extra = xp.where(ok, (0.5 * curvature * x.r * x.r + 2.0 ** -40 * xp.abs(s) * x.a.radius()) * UP, np.inf)
    return affine.combine([(s, x.a)], extra=extra)


def sqrt(x: Ball) -> Ball:
    xp = xp_of(x.m, x.r, x.e)
    m = xp.sqrt(xp.maximum(x.m, 0.0))
    lo_r, hi_r = xp.maximum(x.m - x.r, 0.0), x.m + x.r
    lo_e, hi_e = xp.maximum(x.m - x.e, 0.0), x.m + x.e
    r = xp.maximum(m - xp.sqrt(lo_r), xp.sqrt(hi_r) - m)
    e = xp.maximum(m - xp.sqrt(lo_e), xp.sqrt(hi_e) - m)
    aff = None
    if x.a is not None:
        # sqrt' = 1 / (2 sqrt(m)); |sqrt''| = 1 / (4 x^(3/2)), largest at x's lower end
        # (rounded down: one subtraction, within a relative 2^-52 of it)
        lo = ((x.m - x.r).astype(np.float64) if xp is np else x.m - x.r) * (1 - 2.0 ** -50)
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = xp.where(x.m > 0, 0.5 / xp.where(x.m > 0, m, 1.0), np.inf).astype(np.float64)
            curv = xp.where(lo > 0, 0.25 / (xp.where(lo > 0, lo, 1.0) ** 1.5), np.inf)
        aff = _taylor(x, slope, curv * (1 + 2.0 ** -40))
    out = _libm_round(x, m, r, e, "sqrt", aff)
    lo = (x.m - x.r).astype(np.float64) if xp is np else x.m - x.r
    out.root_lo = lo * (1 - 2.0 ** -50)          # rounded down (one subtraction)
    return out


POW_EXPONENTS = (2.0 ** -4, 2.0 ** 12)     # the exponents libm's pow was measured for (accuracy.libm)
POW_BASE_MAX = 2.0                          # and its largest base


def power(x: Ball, s) -> Ball:
    """x ** s for a scalar s > 0 and x >= 0 (the Blinn term max(0, H.N) ** shininess).

    x^s is increasing on [0, inf), so the ball's end points bound it (rounded outward: it
    is steep at 0 for s < 1). s is the exponent as the format holds it, which both
    backends and the truth take (``inputs.exponent_in_format``; ``shade`` rounds it once).
    Library error: ``libm`` pow, measured for 2^-4 <= s <= 2^12 and x <= 2 (numpy's ``**``
    takes exponents 0.5, 1 and 2 to sqrt, a copy and a square, correctly rounded, inside
    that error); a base ball reaching above 2 has no bound (inf), an exponent outside the
    range is refused by name."""
    s = float(s)
    if not (math.isfinite(s) and s > 0):
        raise ValueError(f"shininess: the specular power needs a finite exponent > 0, got {s}")
    model = x.model
    if not POW_EXPONENTS[0] <= s <= POW_EXPONENTS[1]:
        raise ValueError(f"shininess: {s:g} (in {model.dtype}) is outside [2^-4, 2^12], the exponents "
                         "the library's pow was measured for (accuracy.libm): no bound")
    xp = xp_of(x.m, x.r, x.e)
    m0 = xp.maximum(x.m, 0.0)
    m = m0 ** s

    def spread(w):
        lo = xp.maximum(xp.nextafter(m0 - w, -np.inf), 0.0)
        hi = xp.nextafter(m0 + w, np.inf)
        return xp.maximum(m - lo ** s, hi ** s - m)

    # with s >= 1 a flushed subnormal base costs at most the smallest normal (measured:
    # ``libm.declared_abs_floor_exponent_ge_1``), where below 1 it may cost x^s itself
    from .. import libm

    s1 = libm.declared_abs_floor_exponent_ge_1(model.dtype, model.backend) if s >= 1 else None
    out = _libm_round(x, m, spread(x.r), spread(x.e), "pow", args=(x,), arg_floor=s1)
    beyond = (m0 + xp.maximum(x.r, x.e)) > POW_BASE_MAX
    # a base that is exactly 0 (max(0, x) of an x wholly below 0) gives exactly 0 (IEEE 754
    # pow(+-0, s > 0) is +-0): nothing to add, in either the computed or the exact value
    r = xp.where((m0 == 0) & (x.r == 0), 0.0, out.r)
    e = xp.where((m0 == 0) & (x.e == 0), 0.0, out.e)
    return Ball(out.m, xp.where(beyond, np.inf, r), xp.where(beyond, np.inf, e), model)


def acos(x: Ball) -> Ball:
    xp = xp_of(x.m, x.r, x.e)
    c = xp.clip(x.m, -1.0, 1.0)
    m = xp.arccos(c)

    def spread(w):
        # the end points rounded outward (acos is steep near +-1, where a rounding of m - w
        # to nearest would move acos(m - w) by more than the centres' margin)
        lo = xp.clip(xp.nextafter(x.m - w, -np.inf), -1.0, 1.0)
        hi = xp.clip(xp.nextafter(x.m + w, np.inf), -1.0, 1.0)
        return xp.maximum(xp.arccos(lo) - m, m - xp.arccos(hi))

    aff = None
    if x.a is not None:
        # acos' = -1 / sqrt((1 - |m|)(1 + |m|)) (1 - |m| exact for |m| >= 1/2);
        # |acos''(x)| = |x| / (1 - x^2)^(3/2), largest at the ball's largest |x|
        am = xp.abs(x.m)
        with np.errstate(divide="ignore", invalid="ignore"):
            inside = am < 1
            slope = xp.where(inside, -1.0 / xp.sqrt(xp.where(inside, (1 - am) * (1 + am), 1.0)), np.inf)
            # the ball's largest |x| is top = |m| + r; d <= 1 - top rounded down (1 - |m| is
            # exact from |m| >= 1/2, the subtraction of r within a relative 2^-52), and
            # top / (1 - top^2)^(3/2) <= (1 - d) / (d (2 - d))^(3/2)
            d = ((1 - am) - x.r) * (1 - 2.0 ** -50)
            ok = d > 0
            dd = xp.where(ok, d, 1.0)
            curv = xp.where(ok, (1 - dd) / (dd * (2 - dd)) ** 1.5, np.inf)
        if xp is np:
            slope, curv = slope.astype(np.float64), curv.astype(np.float64)
        aff = _taylor(x, slope, curv * (1 + 2.0 ** -40))
    return _libm_round(x, m, spread(x.r), spread(x.e), "acos", aff)


def _sincos(x: Ball, f, df, function):
    xp = xp_of(x.m, x.r, x.e)
    f, df = getattr(xp, f), getattr(xp, df)
    m = f(x.m)
    d = df(x.m)
    slope = xp.abs(d)
    r = slope * x.r + 0.5 * x.r * x.r
    e = slope * x.e + 0.5 * x.e * x.e
    aff = None
    if x.a is not None:
        # cos' = -sin, sin' = cos; |f''| <= 1
        signed = (-d if function == "cos" else d)
        if xp is np:
            signed = signed.astype(np.float64)
        aff = _taylor(x, signed, xp.ones_like(x.r) * (1 + 2.0 ** -40))
    return _libm_round(x, m, xp.minimum(r, 2.0), xp.minimum(e, 2.0), function, aff)


def cos(x: Ball) -> Ball:
    return _sincos(x, "cos", "sin", "cos")


def sin(x: Ball) -> Ball:
    return _sincos(x, "sin", "cos", "sin")


def atan2(y: Ball, x: Ball) -> Ball:
    """|atan2(y', x') - atan2(y, x)| <= |(dy, dx)| / (distance of the box from 0), off the
    branch cut: where y's ball holds 0 (an exact 0 too: a signed zero picks the side) and
    x's reaches below 0, the value may be near pi or near -pi, and the ball is the whole
    range, 2 pi about the centre."""
    xp = xp_of(y.m, x.m, y.r, x.r, y.e, x.e)
    m = xp.arctan2(y.m, x.m)
    rho = xp.hypot(y.m, x.m)

    def spread(wy, wx):
        w = xp.hypot(wy, wx)
        cut = (xp.abs(y.m) <= wy) & (x.m - wx < 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return xp.where((rho > w) & ~cut, w / xp.maximum(rho - w, 1e-300), 2 * math.pi)

    return _libm_round(y, m, spread(y.r, x.r), spread(y.e, x.e), "atan2", args=(y, x))


__all__ = ["sqrt", "power", "acos", "cos", "sin", "atan2", "POW_EXPONENTS", "POW_BASE_MAX"]
