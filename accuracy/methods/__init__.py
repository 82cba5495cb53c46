"""The method registry: every shading method, with what it declares.

Each entry names its source, its formula, the closed form its exact value takes (for
``accuracy.truth``), the growth of its rounding error with k and a bound on it per
dtype (``ErrorBound``; the tests hold every method to both), and where a paper claims
a per-pixel cost, that claim (``accuracy.opcount`` measures the real one from the jaxpr).

The bounds were set from the rounding-error analysis named in each ``reason`` and
checked against seeded measurements (tests/test_bounds.py) with headroom of about 2-4x
over the worst error seen, so that a change which loses accuracy fails while noise
does not.
"""

from __future__ import annotations

from fractions import Fraction

from ._method import ErrorBound, Method
from .chebyshev import chebyshev
from .demoivre import demoivre
from .gouraud import gouraud
from .phong import phong
from .prefix import demoivre_prefix
from .reinsch import reinsch
from .singleton import singleton
from .slerp import slerp


def _z_rotation(a, ops):
    return a.cos_phi, a.sin_phi


def _z_increment(a, ops):
    return ops.const(1) - ops.const(2) * a.sin_half_phi * a.sin_half_phi, a.sin_phi


def constant(wa, steps, *, bk, fmt):
    """The paper's small-angle fallback, Z = (1, 0): I(n) = Ia for every n."""
    return bk.xp.broadcast_to(wa[..., None], wa.shape + (steps + 1,)) * 1.0


_FLAT = {d: (8.0, 0.0) for d in ("float16", "bfloat16", "float32", "float64")}

METHODS: dict[str, Method] = {
    "gouraud": Method(
        "gouraud", gouraud, ("wa", "wb", "k"),
        source="Gouraud, IEEE Trans. Computers C-20(6), 1971",
        formula="I(n) = (1-t) L.Na + t L.Nb",
        bound=ErrorBound(0.0, "rounding error ~ u, independent of k", dict(_FLAT),
                         reason="t rounded once, two products and a sum: a few u"),
        exact="gouraud", uses_setup=False, interpolates="intensity"),
    "phong": Method(
        "phong", phong, ("na", "nb", "w", "k"),
        source="Phong, CACM 18(6), 1975",
        formula="I(n) = L.N(t) / |N(t)|, N(t) = (1-t) Na + t Nb",
        bound=ErrorBound(0.0, "rounding error ~ u, independent of k", {d: (12.0, 0.0) for d in _FLAT},
                         reason="lerp, two dot products, sqrt, division: about 10 roundings"),
        exact="phong", uses_setup=False),
    "slerp": Method(
        "slerp", slerp, ("wa", "wt", "theta", "k"),
        source="Shoemake, SIGGRAPH 1985; Hast et al., WSCG 2003, eq. (14)",
        formula="I(n) = Ia cos(t theta) + It sin(t theta)",
        bound=ErrorBound(0.0, "rounding error ~ u, independent of k", {d: (16.0, 0.0) for d in _FLAT},
                         reason="setup (normalize, Gram-Schmidt, acos) plus cos, sin per pixel"),
        exact="slerp"),
    "demoivre": Method(
        "demoivre", demoivre, ("wa", "wt", "cos_phi", "sin_phi"),
        source="Hast, Barrera & Bengtsson, WSCG 2003, eqs. (17)-(23)",
        formula="Z_n = Z_{n-1} (cos phi + i sin phi); I(n) = Ia Re Z_n + It Im Z_n",
        bound=ErrorBound(1.0, "rounding error ~ k u (rounded |Z| != 1 drifts as (1+eta)^n)",
                         {d: (16.0, 2.0) for d in _FLAT},
                         reason="|rounded Z| = 1 + eta, |eta| <= u, compounds linearly; per-step "
                                "rounding adds sqrt(k) u on average, k u at worst"),
        exact="power", exact_params=_z_rotation, recurrence=True,
        claimed_cost={"mul": 6, "div": 0, "sqrt": 0, "trig": 0},
        claim_source="Hast et al. 2003, sec. 3: six multiplications, no division, square root "
                     "or trigonometric function per pixel"),
    "demoivre-prefix": Method(
        "demoivre-prefix", demoivre_prefix, ("wa", "wt", "cos_phi", "sin_phi"),
        source="Ladner & Fischer, JACM 27(4), 1980; Blelloch, CMU-CS-90-190",
        formula="Z_n = prod_{j<=n} Z by an associative scan; I(n) = Ia Re Z_n + It Im Z_n",
        bound=ErrorBound(1.0, "rounding error ~ k u (each level doubles the error)",
                         {d: (16.0, 2.0) for d in _FLAT},
                         reason="e(2m) = 2 e(m) + u along the scan tree, plus the |Z| drift"),
        exact="power", exact_params=_z_rotation, recurrence=True),
    "chebyshev": Method(
        "chebyshev", chebyshev, ("wa", "wt", "cos_phi", "sin_phi"),
        source="Barrera, Hast & Bengtsson, IEEE TVCG 10(2), 2004",
        formula="I(n+1) = 2 cos(phi) I(n) - I(n-1)",
        bound=ErrorBound(2.0, "rounding error ~ k^2 u / theta (frequency shift u cot phi)",
                         {d: (16.0, 1.0) for d in _FLAT},
                         reason="Gentleman 1969: a rounding of 2cos(phi) moves the frequency by "
                                "u cot(phi) ~ u k / theta; over k steps the phase error is k^2 u / theta"),
        exact="two_term", exact_params=_z_rotation, recurrence=True,
        claimed_cost={"mul": 1, "div": 0, "sqrt": 0, "trig": 0},
        claim_source="Barrera et al. 2004: one multiplication per pixel"),
    "reinsch": Method(
        "reinsch", reinsch, ("wa", "wt", "sin_phi", "sin_half_phi"),
        source="Stoer & Bulirsch, Introduction to Numerical Analysis, sec. 2.3",
        formula="d(n+1) = d(n) + lambda I(n), I(n+1) = I(n) + d(n+1), lambda = -4 sin^2(phi/2)",
        bound=ErrorBound(2.0, "rounding error ~ k^2 u (accumulated increments)",
                         {d: (16.0, 0.5) for d in _FLAT},
                         reason="the frequency is well conditioned (u tan(phi/2)), but each d(n) "
                                "rounding is summed into every later I: k errors of size k u"),
        exact="two_term", exact_params=_z_increment, recurrence=True,
        claimed_cost={"mul": 1, "div": 0, "sqrt": 0, "trig": 0},
        claim_source="Stoer & Bulirsch sec. 2.3: one multiplication per term"),
    "singleton": Method(
        "singleton", singleton, ("wa", "wt", "sin_phi", "sin_half_phi"),
        source="Singleton, CACM 10(10), 1967",
        formula="c <- c - (a c + b s), s <- s - (a s - b c); a = 2 sin^2(phi/2), b = sin(phi)",
        bound=ErrorBound(1.0, "rounding error ~ k u", {d: (16.0, 2.0) for d in _FLAT},
                         reason="a rotation by increments: |Z| drift as in De Moivre, smaller constant"),
        exact="power", exact_params=_z_increment, recurrence=True),
}

CONSTANT = Method(
    "constant", constant, ("wa",), source="Hast et al. 2003, sec. 4: Z = (1, 0) for theta < eps",
    formula="I(n) = Ia", bound=ErrorBound(0.0, "exact", dict(_FLAT)), exact="constant",
    uses_setup=False)

FALLBACKS = {"constant": CONSTANT, "gouraud": METHODS["gouraud"], "phong": METHODS["phong"]}


def resolve(name: str) -> Method:
    try:
        return METHODS[name]
    except (KeyError, TypeError):
        raise ValueError(f"method: unknown method {name!r}; valid: {', '.join(METHODS)}") from None


def resolve_fallback(name: str) -> Method:
    try:
        return FALLBACKS[name]
    except (KeyError, TypeError):
        raise ValueError(f"fallback: unknown fallback {name!r}; valid: {', '.join(FALLBACKS)}") from None


__all__ = ["METHODS", "FALLBACKS", "CONSTANT", "Method", "ErrorBound", "resolve", "resolve_fallback"]
