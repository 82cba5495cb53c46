"""The per-scanline setup: from the edge normals to the quantities a method consumes.

Geometry (paper/math.md sec. 1, the paper's eqs. 2, 5-9), in the studied arithmetic::

    c  = Na . Nb                   cos(theta), clamped to [-1, 1]
    Nu = Nb - c Na                 Gram-Schmidt tangent, unnormalized
    s  = |Nu|                      sin(theta)
    Nt = Nu / s                    unit tangent (0 where s = 0)

Then an *angle setup* gives ``theta``, ``phi = theta / k`` and the trigonometric values
the recurrences need: ``cos(phi)``, ``sin(phi)`` and ``sin(phi/2)`` (Reinsch's and
Singleton's increment forms avoid forming ``1 - cos(phi)``). Angle setups are an
explicit registry, ``SETUPS``; a name with a parameter is written ``name:N``
(paper/math.md sec. 3).

- ``acos``: the paper's eq. (10), theta = acos(c).
- ``atan2``: theta = atan2(|Na x Nb|, Na . Nb), well conditioned over the whole range.
- ``maclaurin:N``: no trigonometric call: N terms of the Maclaurin series of
  acos about 0 (acos c = pi/2 - sum (2j)!/(4^j j!^2 (2j+1)) c^(2j+1)), and of cos and sin
  of phi (the paper's sec. 4 proposal).

Trig-free setups for the paper's first open problem (``accuracy.studies.trig_free``):

- ``maclaurin-half:N``: the half-angle form about c = 1, theta = 2 asin(sqrt((1-c)/2)),
  N series terms; cos, sin of phi by N terms after halving phi to [0, pi/4].
- ``halving:N``: N half-angle square roots from (c, s), then theta = 2^N asin(s_N).
- ``table:N``: tables of asin (and of sin, cos) with cubic Hermite interpolation.

Every setup is written once, against ``accuracy.ops``, and so also gives its own exact
value when run in mpmath (``accuracy.truth``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from fractions import Fraction
from math import factorial
from typing import Callable, NamedTuple

from .ops import dot3


class Geometry(NamedTuple):
    c: object    # cos(theta)
    s: object    # |Nu| = sin(theta)
    nt: object   # unit tangent (..., 3), zero where s = 0
    sx: object   # |Na x Nb|, for atan2


class Angles(NamedTuple):
    theta: object
    phi: object
    cos_phi: object
    sin_phi: object
    sin_half_phi: object


def cross3(a, b, xp):
    return xp.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def geometry(na, nb, ops) -> Geometry:
    """Eqs. (2), (5)-(9) for array arithmetics (numpy, jax): vectors of shape (..., 3)."""
    xp = ops.xp
    c = ops.shared(ops.minimum(ops.maximum(dot3(na, nb), -1.0), 1.0))
    nu = nb - c[..., None] * na
    s = ops.sqrt(dot3(nu, nu))
    positive = s > 0
    safe = ops.where(positive, s, 1.0)
    nt = ops.unit_components(ops.where(positive[..., None], nu / safe[..., None], 0.0), of=(nu, s))
    x = cross3(na, nb, xp)
    sx = ops.sqrt(dot3(x, x))
    return Geometry(c, s, nt, sx)


def geometry_exact(na, nb, ops) -> Geometry:
    """The same for one scanline in mpmath: na, nb are 3-lists of mpf."""
    c = sum((a * b for a, b in zip(na, nb)), ops.const(0))
    c = ops.minimum(ops.maximum(c, ops.const(-1)), ops.const(1))
    nu = [b - c * a for a, b in zip(na, nb)]
    s = ops.sqrt(sum((u * u for u in nu), ops.const(0)))
    nt = [u / s for u in nu] if s > 0 else [ops.const(0)] * 3
    x = [na[1] * nb[2] - na[2] * nb[1], na[2] * nb[0] - na[0] * nb[2], na[0] * nb[1] - na[1] * nb[0]]
    sx = ops.sqrt(sum((v * v for v in x), ops.const(0)))
    return Geometry(c, s, nt, sx)


# -- series -------------------------------------------------------------------------

def horner(coeffs, x, ops):
    """sum coeffs[j] x^j, by Horner's rule; coeffs are exact Fractions."""
    acc = ops.const(coeffs[-1])
    for a in reversed(coeffs[:-1]):
        acc = acc * x + ops.const(a)
    return acc


def cos_series(n_terms: int):
    """Coefficients in x^2 of cos x = sum (-1)^j x^(2j) / (2j)!."""
    return [Fraction((-1) ** j, factorial(2 * j)) for j in range(n_terms)]


def sin_series(n_terms: int):
    """Coefficients in x^2 of sin x / x = sum (-1)^j x^(2j) / (2j+1)!."""
    return [Fraction((-1) ** j, factorial(2 * j + 1)) for j in range(n_terms)]


def asin_series(n_terms: int):
    """Coefficients in x^2 of asin x / x = sum (2j)! / (4^j j!^2 (2j+1)) x^(2j)."""
    return [Fraction(factorial(2 * j), 4 ** j * factorial(j) ** 2 * (2 * j + 1)) for j in range(n_terms)]


# -- angle setups ---------------------------------------------------------------------

def _from_theta(theta, k, ops, ratio, cos, sin):
    theta = ops.shared(theta)
    phi = ratio(theta, k)
    half = phi * ops.const(Fraction(1, 2))
    return Angles(theta, phi, cos(phi), sin(phi), sin(half))


def acos_setup(geo: Geometry, k, ops, ratio, n=None) -> Angles:
    """theta = acos(Na . Nb), the paper's eq. (10); cos and sin of phi = theta/k."""
    return _from_theta(ops.acos(geo.c), k, ops, ratio, ops.cos, ops.sin)


def atan2_setup(geo: Geometry, k, ops, ratio, n=None) -> Angles:
    """theta = atan2(|Na x Nb|, Na . Nb): accurate near 0 and near pi alike."""
    return _from_theta(ops.atan2(geo.sx, geo.c), k, ops, ratio, ops.cos, ops.sin)


def maclaurin_setup(geo: Geometry, k, ops, ratio, n=8) -> Angles:
    """N-term Maclaurin series for acos (about 0) and for cos, sin of phi: no trig call."""
    c = geo.c
    theta = ops.const(Fraction(1, 2)) * ops.pi() - c * horner(asin_series(n), c * c, ops)
    cos_c, sin_c = cos_series(n), sin_series(n)

    def cos(x):
        return horner(cos_c, x * x, ops)

    def sin(x):
        return x * horner(sin_c, x * x, ops)

    return _from_theta(theta, k, ops, ratio, cos, sin)


# -- trig-free setups (the paper's first open problem) ---------------------------------

HALF = Fraction(1, 2)


def _cos_sin_small(x, ops, n_terms):
    """cos x and sin x by n_terms of their Maclaurin series (for |x| <= pi/4)."""
    return horner(cos_series(n_terms), x * x, ops), x * horner(sin_series(n_terms), x * x, ops)


def _double(c, s, ops):
    """cos 2x = (c - s)(c + s), sin 2x = 2 s c: no cancellation for x in [0, pi/4]."""
    return (c - s) * (c + s), ops.const(2) * (s * c)


def cos_sin_reduced(phi, ops, n_terms=8):
    """cos, sin of phi in [0, pi] without a trig call: halve to [0, pi/4] (at most twice,
    exact power-of-two scalings), n_terms of the series, double back where halved."""
    quarter = ops.const(Fraction(1, 4)) * ops.pi()
    h1 = phi > quarter
    h2 = phi > ops.const(2) * quarter
    x = ops.where(h2, phi * ops.const(Fraction(1, 4)), ops.where(h1, phi * ops.const(HALF), phi))
    c0, s0 = _cos_sin_small(x, ops, n_terms)
    c1, s1 = _double(c0, s0, ops)
    c2, s2 = _double(c1, s1, ops)
    return ops.where(h2, c2, ops.where(h1, c1, c0)), ops.where(h2, s2, ops.where(h1, s1, s0))


def _angles_trigfree(theta, k, ops, ratio, cos_sin):
    theta = ops.shared(theta)
    phi = ratio(theta, k)
    c, s = cos_sin(phi)
    _, s_half = cos_sin(phi * ops.const(HALF))
    return Angles(theta, phi, c, s, s_half)


def maclaurin_half_setup(geo: Geometry, k, ops, ratio, n=8) -> Angles:
    """The half-angle form about c = 1: theta = 2 asin(x), x = sqrt((1 - c)/2), by N terms
    of the asin series; cos, sin of phi by N-term series (range-reduced): no trig call."""
    x = ops.sqrt((ops.const(1) - geo.c) * ops.const(HALF))
    theta = ops.const(2) * x * horner(asin_series(n), x * x, ops)
    return _angles_trigfree(theta, k, ops, ratio, lambda p: cos_sin_reduced(p, ops, n))


def halving_setup(geo: Geometry, k, ops, ratio, n=4) -> Angles:
    """theta from (c, s) = (cos, sin theta) by N half-angle square roots and a short series.

    First halving, choosing the form without cancellation: for c >= 0,
    cos(theta/2) = sqrt((1 + c)/2), sin(theta/2) = s / (2 cos(theta/2)); for c < 0,
    sin(theta/2) = sqrt((1 - c)/2), cos(theta/2) = s / (2 sin(theta/2)). Then N - 1 times
    c' = sqrt((1 + c)/2), s' = s / (2 c'). Finally theta = 2^N asin(s_N), 8 series terms
    (s_N <= sin(pi/2^(N+1))); cos and sin of phi range-reduced as in ``cos_sin_reduced``.
    Costs N square roots and N divisions; no trigonometric call.
    """
    c, s = geo.c, geo.s
    one, half = ops.const(1), ops.const(HALF)
    hc = ops.sqrt((one + c) * half)
    hs = ops.sqrt(ops.maximum((one - c) * half, 0.0))
    pos = c >= 0
    safe_hc = ops.where(hc > 0, hc, one)
    safe_hs = ops.where(hs > 0, hs, one)
    cm = ops.where(pos, hc, s / (ops.const(2) * safe_hs))
    sm = ops.where(pos, s / (ops.const(2) * safe_hc), hs)
    for _ in range(n - 1):
        cm = ops.sqrt((one + cm) * half)
        sm = sm / (ops.const(2) * cm)
    theta = ops.const(2 ** n) * (sm * horner(asin_series(8), sm * sm, ops))
    return _angles_trigfree(theta, k, ops, ratio, lambda p: cos_sin_reduced(p, ops, 8))


def _exact_fraction(v) -> Fraction:
    """An mpf as the exact dyadic rational it is (``man_exp`` drops the sign)."""
    man, exp = v.man_exp
    q = Fraction(int(man)) * (Fraction(2) ** int(exp))
    return -q if v < 0 else q


@functools.lru_cache(maxsize=None)
def _tables(n: int):
    """Exact (256-bit) tables for ``table:N``: asin and its derivative at y = i/N for
    y <= 3/4, and sin, cos at x = 4i/N for x <= 3.25 (so covering [0, pi])."""
    import mpmath

    ctx = mpmath.mp.clone()
    ctx.prec = 256
    m_asin = int(n * Fraction(3, 4)) + 2
    ys = [ctx.mpf(i) / n for i in range(m_asin)]
    asin = tuple(_exact_fraction(ctx.asin(y)) for y in ys)
    dasin = tuple(_exact_fraction(1 / ctx.sqrt(1 - y * y)) for y in ys)
    m_trig = int(n * Fraction(13, 16)) + 2
    xs = [4 * ctx.mpf(i) / n for i in range(m_trig)]
    sin = tuple(_exact_fraction(ctx.sin(x)) for x in xs)
    cos = tuple(_exact_fraction(ctx.cos(x)) for x in xs)
    return asin, dasin, sin, cos


def _hermite(y, inv_h, h, f, df, last, ops):
    """Cubic Hermite interpolation of tabulated f, f' at nodes i h (inv_h = 1/h)."""
    r = y * ops.const(inv_h)
    i = ops.clip_int(ops.to_int(ops.floor(r)), 0, last)
    t = r - _as_float(i, r, ops)
    one = ops.const(1)
    u = one - t
    f0, f1 = ops.lookup(f, i, y), ops.lookup(f, i + 1, y)
    d0, d1 = ops.lookup(df, i, y), ops.lookup(df, i + 1, y)
    hh = ops.const(h)
    return (u * u * ((one + ops.const(2) * t) * f0 + t * hh * d0)
            + t * t * ((ops.const(3) - ops.const(2) * t) * f1 - u * hh * d1))


def _as_float(i, like, ops):
    if isinstance(i, int):
        return ops.const(i)
    return i.astype(like.dtype)


def table_setup(geo: Geometry, k, ops, ratio, n=64) -> Angles:
    """Table lookup with cubic Hermite interpolation, no trig call.

    theta by octant reduction from (c, s): asin(s) (if s <= |c|, c > 0), pi - asin(s)
    (s <= |c|, c < 0), pi/2 - asin(c) (otherwise), with asin tabulated with its
    derivative at y = i/N on [0, 3/4]; sin tabulated with its derivative cos at 4i/N on
    [0, pi], and cos p = 1 - 2 sin^2(p/2). Entries: about 0.75 N + 2 (asin) and
    0.81 N + 2 (sin, cos) pairs.
    """
    asin, dasin, sin, cos = _tables(n)
    c, s = geo.c, geo.s
    small = s <= ops.abs(c)
    y = ops.where(small, s, ops.abs(c))
    a = _hermite(y, n, Fraction(1, n), asin, dasin, len(asin) - 2, ops)
    half_pi = ops.const(HALF) * ops.pi()
    a_c = ops.where(c < 0, -a, a)
    theta = ops.where(small, ops.where(c < 0, ops.pi() - a, a), half_pi - a_c)

    def sin_of(p):
        return _hermite(p, Fraction(n, 4), Fraction(4, n), sin, cos, len(sin) - 2, ops)

    def cos_sin(p):
        # cos p = 1 - 2 sin^2(p/2): the tabulated sine is accurate relative to itself
        # near 0, so |Z| stays within u of 1 for small p (a tabulated cosine would not)
        sh = sin_of(p * ops.const(HALF))
        return ops.const(1) - ops.const(2) * (sh * sh), sin_of(p)

    return _angles_trigfree(theta, k, ops, ratio, cos_sin)


@dataclass(frozen=True)
class Setup:
    """An angle setup: its function, its source, and whether it takes a term count
    (``min_n`` the smallest it is defined for)."""
    name: str
    fn: Callable
    source: str
    trig_free: bool
    takes_n: bool = False
    default_n: int | None = None
    min_n: int = 1


SETUPS: dict[str, Setup] = {
    "acos": Setup("acos", acos_setup, "Hast, Barrera & Bengtsson 2003, eq. (10)", False),
    "atan2": Setup("atan2", atan2_setup, "Kahan; theta from both |Na x Nb| and Na.Nb", False),
    "maclaurin": Setup("maclaurin", maclaurin_setup,
                       "Hast et al. 2003, sec. 4 (proposed); series about 0", True, True, 8),
    "maclaurin-half": Setup("maclaurin-half", maclaurin_half_setup,
                            "Hast et al. 2003, sec. 4; acos c = 2 asin(sqrt((1-c)/2)), series about c = 1",
                            True, True, 8),
    "halving": Setup("halving", halving_setup,
                     "half-angle formulas (Euler); theta = 2^N asin(sin(theta/2^N)), series", True, True, 4),
    "table": Setup("table", table_setup,
                   "table lookup with cubic Hermite interpolation (de Boor, A Practical Guide to Splines)",
                   True, True, 64, min_n=5),     # under 5 the asin table's last node is y = 1, where asin' = inf
}


@dataclass(frozen=True)
class SetupChoice:
    """A setup and its parameter, parsed from 'name' or 'name:N'."""
    setup: Setup
    n: int | None

    @property
    def label(self) -> str:
        return self.setup.name if self.n is None else f"{self.setup.name}:{self.n}"

    def angles(self, geo, k, ops, ratio) -> Angles:
        return self.setup.fn(geo, k, ops, ratio, n=self.n)


def parse(spec: str) -> SetupChoice:
    """'acos' -> acos; 'maclaurin:6' -> six-term Maclaurin. ValueError lists the valid."""
    if not isinstance(spec, str):
        raise ValueError(f"setup: must be a string such as 'acos', got {spec!r}")
    name, _, param = spec.partition(":")
    valid = ", ".join(s + (":N" if SETUPS[s].takes_n else "") for s in SETUPS)
    if name not in SETUPS:
        raise ValueError(f"setup: unknown setup {spec!r}; valid: {valid}")
    st = SETUPS[name]
    if not st.takes_n:
        if param:
            raise ValueError(f"setup: {name!r} takes no parameter, got {spec!r}")
        return SetupChoice(st, None)
    if not param:
        return SetupChoice(st, st.default_n)
    try:
        n = int(param)
    except ValueError:
        raise ValueError(f"setup: term count in {spec!r} must be an integer >= 1") from None
    if n < st.min_n:
        raise ValueError(f"setup: term count in {spec!r} must be >= {st.min_n}")
    return SetupChoice(st, n)
