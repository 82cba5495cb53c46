"""Fast ground truth for the rotation curves: exact integer recurrences between setups.

The exact value of every slerp-family method is a sequence x(n), n = 0..k, that obeys a
three-term recurrence with per-scanline constants (``accuracy.truth``'s closed forms):

- ``slerp``     x(n) = Ia cos(n phi) + It sin(n phi), phi = theta / k:
                x(n+1) = 2 cos(phi) x(n) - x(n-1)
- ``power``     x(n) = Ia Re(Z^n) + It Im(Z^n), Z = p + iq  (so x(n) = Re((Ia - i It) Z^n)):
                x(n+1) = 2p x(n) - (p^2 + q^2) x(n-1)
- ``two_term``  x(n+1) = c2 x(n) - x(n-1) from the given x(0), x(1) (its definition)

Phong's exact curve is no recurrence; ``phong`` below evaluates it in integers too:
L.N(t)/|N(t)| with N(t) = ((k-n) Na + n Nb)/k held exactly, one integer square root a
sample, and one correctly rounded integer division for the float64.

So per scanline a few high-precision numbers are computed in mpmath (x(0), x(1), the
coefficients; one ``cos_sin`` for slerp), and the samples follow by fixed-point
arithmetic on Python integers: every value is an integer X with x = X 2^(e-F), where
2^e bounds the curve's amplitude. Each step is one or two integer products and a
floor shift, vectorized across scanlines with numpy object arrays.

Error (why F = prec + 3 bitlen(k) + 24 is enough). Scale so the amplitude
A = max(|x(0)|, |x(1)|, |Ia|, |It|) is below 1. The recurrence's Green's function is
g(m) = r^(m-1) sin(m a) / sin(a), r = |Z| (g(m) = m r^(m-1) when sin a = 0), so
|g(m)| <= m r^(m-1) whatever the angle, even near theta = 0 or pi, and every sample is
|x(n)| <= (2n+1) r^n. The computed X(n) obey the recurrence with the coefficients
rounded to 2^-F and a floor error of one unit a step: the error is driven by local
errors |d(j)| <= (3 |x|max + 1) 2^-F <= 8 k r^j 2^-F, and e(n) = sum_j d(j) g(n-j).
With r^-k <= 2^16 (checked; otherwise the plain path is used) that is
|e(n)| <= 8 k^3 2^16 2^-F r^n <= 2^-(prec+5) r^n in units of the scale 2^e
(A <= 2^e < 4A), that is 2^(e-prec-5) r^n absolutely: below the plain path's own
rounding at ``prec`` bits, which is what makes the float64 results the same.
tests/test_truth_fast.py holds this bound against mpmath at prec + 256 bits on the
same inputs, and compares the float64 results with plain mpmath.
No anchors are needed: the guard bits grow with log k, at almost no cost.

Source of the idea: the Chebyshev recurrence for cos(n phi) (Goertzel's algorithm;
Gentleman, Computer Journal 12(2), 1969, for its error), here in exact arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mpmath
import numpy as np
from mpmath import libmp

from .methods._forms import Power, Slerp, TwoTerm

FORMS = ("slerp", "power", "two_term")
SHRINK_BITS = 16          # largest allowed loss of amplitude, r^-k <= 2^16
SMALL_GROUP = 6           # fewer curves than this: a plain Python loop is faster


def frac_bits(prec: int, k: int) -> int:
    """F: the fixed-point scale 2^-F that keeps a k-step curve within 2^-(prec+5) r^n of its
    amplitude scale 2^e (the module docstring's bound; tests/test_truth_fast.py holds it)."""
    return int(prec) + 3 * int(k).bit_length() + SHRINK_BITS + 8


def _context(prec: int):
    """``truth.context``: a private mpmath context at ``prec`` bits, one per precision and thread
    (imported here at the call: ``accuracy.truth`` imports this module)."""
    from .truth import context

    return context(prec)


@dataclass(frozen=True)
class Curve:
    """x(n+1) = (P x(n) - Q x(n-1)) 2^-F, in integers; x = X 2^(scale - F)."""
    k: int
    frac: int          # F
    scale: int         # e
    x0: int
    x1: int
    p: int
    q: int | None      # None: Q is exactly 1 (one product a step)
    bits: int = 0      # a bound on the bit length of every X(n)

    @property
    def key(self):
        return (self.k, self.frac, self.q is None)


def _to_int(hp, v, shift: int) -> int:
    """round(v 2^shift) to the nearest integer, straight from the mpf's (sign, man, exp)."""
    return libmp.to_int(libmp.mpf_shift(v._mpf_, shift), libmp.round_nearest)


def _lift(hp, v):
    """An mpf of another context in ``hp`` (exact: hp is the wider), without conversion checks."""
    return hp.make_mpf(v._mpf_)


def plan(form, k: int, prec: int):
    """The integer recurrence for a closed form's curve (``accuracy.methods._forms``), or None.

    ``form`` is a ``Slerp``, ``Power`` or ``TwoTerm`` of mpf numbers (``accuracy.truth``
    builds them from a method's exact fields, or from given rounded coefficients). None
    where the fast path does not apply (another form, two_term with |c2| > 2, power with
    a shrinking |Z|). A ``TwoTerm``'s ``first`` sample is not part of the curve: the
    caller puts it at n = 0.
    """
    if not isinstance(form, (Slerp, Power, TwoTerm)):
        return None
    F = frac_bits(prec, k)
    growth = 0.0
    hp = _context(F + 32)
    if isinstance(form, Slerp):
        wa, wt = _lift(hp, form.wa), _lift(hp, form.wt)
        c, s = hp.cos_sin(_lift(hp, form.theta) / k)
        x0, x1, pp, qq = wa, wa * c + wt * s, 2 * c, None
        amp = max(abs(wa), abs(wt), abs(x1))
    elif isinstance(form, Power):
        wa, wt, p, q = (_lift(hp, v) for v in form)
        x0, x1, pp, qq = wa, wa * p + wt * q, 2 * p, p * p + q * q
        if qq != 1:
            growth = 0.5 * k * math.log2(float(qq)) if float(qq) > 0 else -math.inf
            if growth < -SHRINK_BITS or growth > 900:
                return None
        amp = max(abs(wa), abs(wt), abs(x1))
    else:
        x0, x1, pp = (_lift(hp, v) for v in (form.x0, form.x1, form.c2))
        if abs(pp) > 2:
            return None
        qq = None
        amp = max(abs(x0), abs(x1))
    pq = _to_int(hp, pp, F), None if qq is None else _to_int(hp, qq, F)
    bits = F + (2 * k + 1).bit_length() + 2 + max(0, math.ceil(growth))
    if amp == 0:
        return Curve(k, F, 0, 0, 0, *pq, bits)
    e = int(hp.mag(amp))                       # 2^(e-2) <= amp <= 2^e
    return Curve(k, F, e, _to_int(hp, x0, F - e), _to_int(hp, x1, F - e), *pq, bits)


def _run_one(c: Curve) -> list:
    x0, x1, p, q, F = c.x0, c.x1, c.p, c.q, c.frac
    out = [x0, x1]
    add = out.append
    if q is None:
        for _ in range(c.k - 1):
            x0, x1 = x1, ((p * x1) >> F) - x0
            add(x1)
    else:
        for _ in range(c.k - 1):
            x0, x1 = x1, (p * x1 - q * x0) >> F
            add(x1)
    return out[: c.k + 1]


def _run_group(curves) -> np.ndarray:
    """(k+1, m) object array of X(n) for curves sharing k, F and the form of Q."""
    k, F = curves[0].k, curves[0].frac
    out = np.empty((k + 1, len(curves)), dtype=object)
    if len(curves) < SMALL_GROUP:
        for j, c in enumerate(curves):
            out[:, j] = _run_one(c)
        return out
    x0 = np.array([c.x0 for c in curves], dtype=object)
    x1 = np.array([c.x1 for c in curves], dtype=object)
    p = np.array([c.p for c in curves], dtype=object)
    out[0] = x0
    if k >= 1:
        out[1] = x1
    if curves[0].q is None:
        for n in range(2, k + 1):
            x0, x1 = x1, ((p * x1) >> F) - x0
            out[n] = x1
    else:
        q = np.array([c.q for c in curves], dtype=object)
        for n in range(2, k + 1):
            x0, x1 = x1, (p * x1 - q * x0) >> F
            out[n] = x1
    return out


FLOAT_BITS = 1000     # float(int) overflows past 2^1024


def _to_float(block, shifts, widest):
    """float64(X 2^shift), correctly rounded, for a (k+1, m) object array of integers."""
    extra = widest - FLOAT_BITS
    if extra > 0:
        # cut to FLOAT_BITS bits rounding to odd, so that the float rounding after it is
        # still a correct rounding of X (the sticky bit keeps ties from being broken)
        mask = (1 << extra) - 1
        block = np.frompyfunc(lambda x: (x >> extra) | int((x & mask) != 0), 1, 1)(block)
        shifts = shifts + extra
    return np.ldexp(block.astype(np.float64), shifts[None, :])


def evaluate(curves, *, ctx=None, as_mpf=False):
    """The samples of each curve: a list of float64 arrays (k+1,), or of mpf lists.

    Curves with the same (k, F, form) are run together. float64 values are correctly
    rounded from the integers (Python's int -> float is, and the power-of-two scale is
    exact); with ``as_mpf`` they are mpf in ``ctx``, rounded to its precision.
    """
    results = [None] * len(curves)
    groups: dict = {}
    for i, c in enumerate(curves):
        groups.setdefault(c.key, []).append(i)
    for idx in groups.values():
        block = _run_group([curves[i] for i in idx])
        if as_mpf:
            for j, i in enumerate(idx):
                sh = curves[i].scale - curves[i].frac
                results[i] = [ctx.ldexp(ctx.mpf(int(x)), sh) for x in block[:, j]]
        else:
            vals = _to_float(block, np.array([curves[i].scale - curves[i].frac for i in idx]),
                             max(curves[i].bits for i in idx))
            for j, i in enumerate(idx):
                results[i] = vals[:, j]
    return results


PHONG_MIN_NORM_BITS = 40   # fall back to mpmath where |N(t)| < 2^-40 (theta within 2^-39 of pi)


def phong(f, k: int, prec: int):
    """Exact Phong samples L.N(t)/|N(t)| as float64 (k+1,), or None near theta = pi.

    The unit inputs are rounded to fixed point 2^-G, G = prec + 2 PHONG_MIN_NORM_BITS + 16:
    moving a vector by 2^-G moves the intensity by at most 2^-G / |N(t)| <=
    2^-(prec + 56), below the plain path's own rounding. Then k N(t) = (k-n) Na + n Nb,
    w.(k N) and |k N|^2 are exact integers; with S guard bits,
    I = (w.kN 2^S) / (2^G isqrt(|kN|^2 2^(2S))), the last a correctly rounded int division.
    Like the plain path, it is accurate to 2^-prec absolute; where some |I| is below
    2^-(G - PHONG_MIN_NORM_BITS - 66), too few fixed-point bits are significant for a
    correctly rounded float64, and the plain path (floating point) is taken instead.
    (Gouraud stays in mpmath: a fixed-point line would not return Ib = 0 exactly at n = k.)
    """
    na, nb, w = f["na"], f["nb"], f["w"]
    cos_half_sq = (1 + sum(a * b for a, b in zip(na, nb))) / 2      # |N(1/2)|^2 = cos^2(theta/2)
    if cos_half_sq < mpmath.mpf(2) ** (-2 * PHONG_MIN_NORM_BITS):
        return None
    G = int(prec) + 2 * PHONG_MIN_NORM_BITS + 16
    S = G
    A = [_to_int(None, v, G) for v in na]
    B = [_to_int(None, v, G) for v in nb]
    W = [_to_int(None, v, G) for v in w]
    n = np.arange(k + 1, dtype=object)
    N = [(k - n) * a + n * b for a, b in zip(A, B)]
    num = sum(wj * nj for wj, nj in zip(W, N))
    nn = sum(nj * nj for nj in N)
    # The fixed point's absolute error is about 2^-G / |N(t)| <= 2^-(G - PHONG_MIN_NORM_BITS - 2);
    # below |I| = 2^-(G - PHONG_MIN_NORM_BITS - 66) fewer than 64 of its bits are significant
    # and the float64 could be off in the last place, while mpmath's floating point keeps
    # such a small intensity to full relative precision (where no cancellation happened):
    # take the plain path for the scanline. |I| >= |num| / (k 2^2G), as |kN| <= k.
    if any(abs(a) < k << (G + PHONG_MIN_NORM_BITS + 66) for a in num):
        return None
    den = np.frompyfunc(lambda x: math.isqrt(x << (2 * S)) << G, 1, 1)(nn)
    return np.frompyfunc(lambda a, b: (a << S) / b, 2, 1)(num, den).astype(np.float64)


__all__ = ["FORMS", "Curve", "plan", "evaluate", "frac_bits", "phong"]
