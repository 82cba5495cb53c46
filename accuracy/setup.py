"""The per-scanline setup: from the edge normals to the quantities a method consumes.

Geometry (MATH.md sec. 1, the paper's eqs. 2, 5-9), in the studied arithmetic::

    c  = Na . Nb                   cos(theta), clamped to [-1, 1]
    Nu = Nb - c Na                 Gram-Schmidt tangent, unnormalized
    s  = |Nu|                      sin(theta)
    Nt = Nu / s                    unit tangent (0 where s = 0)

Then an *angle setup* gives ``theta``, ``phi = theta / k`` and the trigonometric values
the recurrences need: ``cos(phi)``, ``sin(phi)`` and ``sin(phi/2)`` (Reinsch's and
Singleton's increment forms avoid forming ``1 - cos(phi)``). Angle setups are an
explicit registry, ``SETUPS``; a name with a parameter is written ``name:N``.

- ``acos``: the paper's eq. (10), theta = acos(c).
- ``atan2``: theta = atan2(|Na x Nb|, Na . Nb), well conditioned over the whole range.
- ``maclaurin:N``: no trigonometric call: N terms of the Maclaurin series of
  acos about 0 (acos c = pi/2 - sum (2j)!/(4^j j!^2 (2j+1)) c^(2j+1)), and of cos and sin
  of phi (the paper's sec. 4 proposal).

Every setup is written once, against ``accuracy.ops``, and so also gives its own exact
value when run in mpmath (``accuracy.truth``).
"""

from __future__ import annotations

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
    c = ops.minimum(ops.maximum(dot3(na, nb), -1.0), 1.0)
    nu = nb - c[..., None] * na
    s = ops.sqrt(dot3(nu, nu))
    positive = s > 0
    safe = ops.where(positive, s, 1.0)
    nt = ops.where(positive[..., None], nu / safe[..., None], 0.0)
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


@dataclass(frozen=True)
class Setup:
    """An angle setup: its function, its source, and whether it takes a term count."""
    name: str
    fn: Callable
    source: str
    trig_free: bool
    takes_n: bool = False
    default_n: int | None = None


SETUPS: dict[str, Setup] = {
    "acos": Setup("acos", acos_setup, "Hast, Barrera & Bengtsson 2003, eq. (10)", False),
    "atan2": Setup("atan2", atan2_setup, "Kahan; theta from both |Na x Nb| and Na.Nb", False),
    "maclaurin": Setup("maclaurin", maclaurin_setup,
                       "Hast et al. 2003, sec. 4 (proposed); series about 0", True, True, 8),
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
    if n < 1:
        raise ValueError(f"setup: term count in {spec!r} must be >= 1")
    return SetupChoice(st, n)
