"""The radii of the balls: rounding them up, the binade of a magnitude, the divisor checks.

Every radius the analysis forms (``accuracy.analysis.ball``) is a float64 expression of
non-negative terms, rounded up here by a factor ``UP`` (1 + 2^-48: more than the few
float64 roundings of any one expression); an undefined radius (inf * 0, inf - inf: NaN)
becomes inf, no bound at all. ``binade`` gives the sharp form of a rounding's error
(Higham, *Accuracy and Stability*, thm. 2.2), and the compiled analysis reports each
divisor ball's gap from zero here (``DIVISORS``: ``accuracy.analysis.compiled`` explains
why). Plain functions on numpy or jax arrays; no state but the context variable.
"""

from __future__ import annotations

import contextvars

import numpy as np

from .rounding import xp_of

U64 = 2.0 ** -53
TINY64 = 2.0 ** -1022          # float64's smallest normal
UP = 1.0 + 2.0 ** -48          # rounds a float64 radius expression up, with room to spare
# what the compiled analysis assumes of XLA's float64 library functions, rsqrt among them
# (``accuracy.analysis.compiled``: checked at run time), in float64 ulps of the exact value
XLA_LIBM_ULPS = 4.0


def _up(x):
    """A radius rounded up; an undefined one (inf * 0, inf - inf) is no bound at all: inf."""
    xp = xp_of(x)
    if xp is not np:
        return _up_traced(xp, xp.asarray(x, np.float64) * UP)
    return _up_own(np.asarray(x, np.float64) * UP, scaled=True)


def _up_traced(xp, x):
    """``_up`` in the compiled analysis (x already scaled): NaN to inf, and a positive
    radius at least float64's smallest normal. XLA on CPU may flush a float64 subnormal
    to zero, and a radius of 0 means "exact" (no underflow term is added to it); held at
    2^-1022 or more, a radius that is not 0 stays so."""
    x = xp.where(xp.isnan(x), np.inf, x)
    return xp.where(x > 0, xp.maximum(x, TINY64), x)


def _up_own(x, scaled=False):
    """``_up`` of a radius array this module owns (rounded up in place). Radii are >= 0,
    so their sum is NaN exactly where one of them is: one pass finds whether any is."""
    xp = xp_of(x)
    if xp is not np:
        return _up_traced(xp, x if scaled else x * UP)
    if np.ndim(x) == 0 or not isinstance(x, np.ndarray):
        x = np.asarray(x, np.float64) * (1.0 if scaled else UP)
        return np.where(np.isnan(x), np.inf, x)
    if not scaled:
        x *= UP
    if np.isnan(x.sum()):
        x[np.isnan(x)] = np.inf
    return x


# the compiled analysis's divisor checks (``accuracy.analysis.compiled``: it sets a list while
# tracing, and its program returns whether every divisor ball's gap from zero, |m| - r, is
# either not positive (then r = inf) or at least TINY_DIVISOR; a scan's body collects its
# own and returns them, ``recur.scanned``)
DIVISORS = contextvars.ContextVar("accuracy_analysis_divisors", default=None)
TINY_DIVISOR = 2.0 ** -200


def _report_divisor(xp, gap):
    """A traced division's divisor gap |m| - r, checked for the compiled analysis."""
    checks = DIVISORS.get() if xp is not np else None
    if checks is not None:
        checks.append(xp.all((gap <= 0) | (gap >= TINY_DIVISOR)))


def _sub(model):
    """The float64 centres' subnormal spacing, the unit of their underflow: 2^-1074, or in
    the compiled analysis (XLA may flush subnormals to zero) the smallest normal 2^-1022."""
    return 2.0 ** -1022 if model.compiled else 2.0 ** -1074


def below_tiny(am, r, tiny):
    """Whether a value within r of a centre of magnitude am may lie below the smallest normal
    ``tiny`` (taken wider, never narrower: the UP margin): where a rounding may underflow
    (``ball.Ball._round``) and a library function's subnormal class may apply
    (``ball_libm._libm_round``)."""
    return am <= (r + tiny) * UP


def binade(x):
    """2^floor(log2 |x|) (float64; 0 for 0 and for subnormals, inf for inf and NaN):
    the rounding to nearest of any y with |y| <= x moves it by at most u binade(x), half an
    ulp of the binade |y| lies in (at a power of two, where the binade steps up, y is exact),
    and ulp(y) <= 2 u binade(x) - the sharp form of |fl(y) - y| <= u |y| (Higham, Accuracy and
    Stability, thm. 2.2 and its proof), which wastes up to a factor 2 below each power of
    two (cos(phi) just below 1: ulp = u, not 2u). Masks the significand's bits off."""
    xp = xp_of(x)
    if xp is not np:
        from jax import lax

        bits = lax.bitcast_convert_type(xp.asarray(x, np.float64), np.uint64) & np.uint64(0x7FF0000000000000)
        return lax.bitcast_convert_type(bits, np.float64)
    b = np.asarray(x, np.float64)
    return (b.view(np.uint64) & np.uint64(0x7FF0000000000000)).view(np.float64)


def _radius(x):
    """A radius as float64: one computed in a wider type (from long double centres) is
    rounded up (UP exceeds float64's rounding to nearest), a float64 one kept."""
    xp = xp_of(x)
    if xp is not np:
        return xp.asarray(x, np.float64)
    x = np.asarray(x)
    if x.dtype.kind == "f" and x.dtype.itemsize > 8:
        return (x * UP).astype(np.float64)
    return np.asarray(x, np.float64)


def _acc(a, b):
    """a + b, in place into a where the shapes allow (b of a's shape or a scalar: at once)."""
    if not isinstance(a, np.ndarray) or xp_of(b) is not np:
        return a + b
    sb = np.shape(b)
    if sb == a.shape or sb == () or a.shape == np.broadcast_shapes(a.shape, sb):
        a += b
        return a
    return a + b
