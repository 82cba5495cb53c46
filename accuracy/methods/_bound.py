"""A-priori error bounds in closed form: what each method declares, derived, not fitted.

``ClosedBound`` is a method's declaration: a function of the format, the arithmetic,
the scanline's angle theta and k that bounds

    max_n |I(n) - I*(n)|

where I is what ``accuracy.shade`` computes (acos or atan2 setup, no fallback, unit
light and normals normalized in the format: the defaults) and I* the method's exact
value on the same rounded inputs (``accuracy.truth``). It is the sum of named terms,
each derived from the operations the code performs (paper/bounds.md, sec. "Closed
forms"), under the rounding model of ``accuracy.analysis`` (one operation: relative
error u, plus the smallest normal tau where the result may underflow; library
functions within their declared ulps, ``accuracy.libm``). The per-pixel analysis
(``accuracy.analysis.bound``) runs the code itself on balls and is tighter where the
balls see what a derivation from theta and k cannot; tests/test_bounds_vs_analysis.py
holds this closed form at or above it on the corner designs (it names the families where
the balls are still the looser of the two, and why, and holds the ratio there above a
stated floor).

Notation (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., ch. 3):
gamma_j = j u / (1 - j u); D_f the declared ulps of library function f, whose error is
at most D_f ulp(y) <= 2 u D_f |y|. A unit vector normalized in the format has
componentwise relative error nu (normalization: a 3-term dot product, a square root,
a division); a dot product of two such vectors errs by

    delta_dot = gamma_3 (1 + nu)^2 + nu (2 + nu) + 12 tau          (Higham eq. 3.5)

and that is the error of L.Na, L.Nb and of c = Na.Nb.

Shared by the slerp family (``setup_terms``):

- theta by acos: |theta^ - theta| <= Dtheta = sup over |c' - cos theta| <= delta_dot of
  |acos c' - theta|, plus acos's own 2 u D_acos theta. Near theta = 0 this is
  ~sqrt(2 delta_dot), elsewhere ~delta_dot / sin(theta): the regime
  min(dc / sin theta, sqrt(2 dc)) of the issue, evaluated exactly, not approximated.
  By atan2: |(dsx, dc)| / (1 - |(dsx, dc)|) (the distance of (sin, cos) from 0 is 1).
- the tangent Nt = (Nb - c Na) / |Nb - c Na|: the unnormalized vector errs by eps_u (its
  inputs, c's error, two roundings), and normalizing maps an error eps at a vector of
  length sin(theta) to at most 2 eps / (|x| + |y|) (Dunkl & Williams, Amer. Math.
  Monthly 71, 1964: the inner-product-space constant), capped at 2: so Lt.Nt errs by
  dwt ~ 2 eps_u / sin(theta), and it always multiplies sin(n phi) <= min(1, t theta^).
- the complex factor Z = cos phi^ + i sin phi^ errs from exp(i theta / k) by
  eps_z (the two library calls) plus zeta = |phi^ - theta / k| <= (Dtheta + u theta^) / k.

The recurrences:

- Power forms (De Moivre, its prefix and blocked orders, Singleton): any product of n
  factors Z^ computed in any order by n - 1 rounded complex multiplications, each within
  g |x||y| (g = sqrt(2) gamma_2 for the textbook product, Higham sec. 3.6; a fused
  multiply-add only lowers it), is within ((1 + g)^(n-1) - 1) |Z^|^n of Z^^n; and
  |Z^^n - Z*^n| <= n max(|Z^|, 1)^(n-1) |Z^ - Z*| is the linear drift n |eta| with
  |Z^| = 1 + eta. Singleton's Z' = (1 - a) + i b has |Z'| - 1 of order u phi^2, and its
  increment form rounds u + sqrt(2) gamma_2 (a + b) a step instead of g.
- Two-term forms (Chebyshev, Reinsch): with the exact c* = cos(theta/k), the computed
  sequence obeys the exact recurrence plus a local error per step (its roundings and
  the constant's error times the iterate); a perturbation injected at step j reaches
  step n multiplied by U_(n-j-1)(c*) (Chebyshev polynomial of the second kind,
  |U_m| <= min(m + 1, 1 / sin phi)) or, for Reinsch's I-update, by
  U_m - U_(m-1) = cos((m + 1/2) phi) / cos(phi / 2) (bounded). Gentleman (Computer J.
  12(2), 1969) for the Chebyshev frequency shift u cot(phi); Oliver (J. Inst. Maths
  Applics 20, 1977) for Reinsch's. The iterates' magnitude M <= 1 + B makes the bound
  the least solution of B >= A0 + C B: A0 / (1 - C), infinite where C >= 1.

Every term is evaluated in float64 and the sum widened by 2^-40 (more than the float64
rounding of these few expressions). A term that is not finite means no bound there.
"""

from __future__ import annotations

import functools
import inspect

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

SQRT2 = math.sqrt(2.0)
SQRT3 = math.sqrt(3.0)
WIDEN = 1.0 + 2.0 ** -40
SETUPS = ("acos", "atan2")
LIMIT = 0.05          # about 13 grey levels of an 8-bit display: past it a method is unusable


@dataclass(frozen=True)
class Consts:
    """The rounding model's constants of one format and arithmetic (``analysis.ball.model``).

    ``fail``: None for the worst case; else the probability, per scanline, that the
    probabilistic bound may fail (Higham & Mary, SIAM J. Sci. Comput. 41(5), 2019, Thm 2.4):
    the per-step rounding errors are taken as mean-independent, mean-zero and bounded,
    and a sum of n of them, sum c_j d_j, is bounded by lam u sqrt(sum c_j^2) instead of
    u sum |c_j| (Azuma-Hoeffding), with lam = sqrt(2 ln(2 (k+1) / fail)) / (1 - u) so that
    all k+1 samples of a scanline hold together with probability >= 1 - fail. Only the
    per-step roundings are treated so: the setup's constants, the |Z| drift and the
    frequency shift repeat the same error every step (coherent, worst case), and an
    underflow flushes towards zero (biased, worst case).
    """
    u: float
    tau: float
    D: dict
    F: dict
    dtype: str
    backend: str
    fail: float | None = None
    # a division's relative error (``analysis.rounding.Model.quotient_error``): u under numpy;
    # under jax XLA computes x / y as x * (1 / y) and x / sqrt(z) as x * rsqrt(z) (``root``)
    div: float = 0.0
    div_root: float = 0.0

    def quotient(self, root=False):
        """A division's relative error: its rounding and, under jax, the slack of XLA's
        rewrite (``Model.quotient_error``)."""
        return self.div_root if root else self.div

    def gamma(self, j):
        return j * self.u / (1 - j * self.u)

    def lam(self, k):
        """Higham-Mary's lambda for a scanline of k+1 samples (None: worst case)."""
        if self.fail is None:
            return None
        return np.sqrt(2 * np.log(2 * (np.asarray(k, np.float64) + 1) / self.fail)) / (1 - self.u)


def consts(dtype: str, backend: str, probability: float | None = None) -> Consts:
    """The constants; with ``probability`` (e.g. 0.999999) the per-step roundings are bounded
    probabilistically, holding for a whole scanline with at least that probability."""
    from ..analysis import ball
    from ..dtypes import resolve

    if probability is not None and not 0 < probability < 1:
        raise ValueError(f"probability: must be in (0, 1), got {probability}")
    m = ball.model(resolve(dtype), backend)
    fns = ("sqrt", "acos", "atan2", "cos", "sin")
    lib = {f: m.libm(f) for f in fns}
    return Consts(m.u, m.tiny, {f: lib[f][0] for f in fns}, {f: lib[f][1] for f in fns}, dtype, backend,
                  None if probability is None else 1 - probability, m.quotient_error(), m.quotient_error(root=True))


# -- the inputs and the setup -------------------------------------------------------

def input_terms(c: Consts) -> dict:
    """nu (a normalized component, relative), delta_dot (a dot product of two), M_w (|w^|)."""
    u, tau = c.u, c.tau
    g3 = c.gamma(3) + 12 * tau
    # v / |v|: a division by a square root (under jax, v * rsqrt(v.v))
    nu = (1 + c.quotient(root=True)) / (math.sqrt(1 - g3) * (1 - 2 * u * c.D["sqrt"])) - 1
    delta_dot = c.gamma(3) * (1 + nu) ** 2 + nu * (2 + nu) + 12 * tau
    m_w = (1 + c.gamma(3)) * (1 + nu) ** 2 + 10 * tau
    return dict(nu=nu, nu_vec=nu + SQRT3 * tau, delta_dot=delta_dot, m_w=m_w)


def _acos_spread(cos_t, theta, d):
    lo = np.arccos(np.clip(cos_t - d, -1.0, 1.0))
    hi = np.arccos(np.clip(cos_t + d, -1.0, 1.0))
    return np.maximum(lo - theta, theta - hi)


def setup_terms(c: Consts, theta, setup: str = "acos") -> dict:
    """Errors of the per-scanline setup at angle ``theta`` (array): Dtheta, dwt, M_t."""
    if setup not in SETUPS:
        raise ValueError(f"setup: the closed forms cover {', '.join(SETUPS)}; for {setup!r} use "
                         "accuracy.analysis.bound (the per-pixel analysis)")
    u, tau = c.u, c.tau
    it = input_terms(c)
    nu, nv, dc = it["nu"], it["nu_vec"], it["delta_dot"]
    theta = np.asarray(theta, np.float64)
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    if setup == "acos":
        spread = _acos_spread(cos_t, theta, dc * WIDEN + 1e-15)
        d_theta = spread + 2 * u * c.D["acos"] * (theta + spread) + c.F["acos"]
    else:
        # |Na x Nb| by three 2-term differences of products (inputs nu each), then a norm
        dsx = 2 * nv * (1 + nv) + c.gamma(2) * SQRT2 * (1 + nv) ** 2 \
            + (c.gamma(3) / 2 + 2 * u * c.D["sqrt"] + u) * (sin_t + 3 * nv) + 12 * tau
        h = np.hypot(dsx, dc)
        spread = np.where(h < 1, h / np.maximum(1 - h, 1e-300), math.pi)
        floor = np.where(sin_t - dsx < tau, c.F["atan2"], 0.0)
        d_theta = spread + 2 * u * c.D["atan2"] * (theta + spread) + floor
    d_theta = np.minimum(d_theta, 2 * math.pi)
    # the tangent: Nu = Nb - c Na errs by eps_u; Nt^ = Nu^ / s^ by nu_t more (relative)
    ca = np.abs(cos_t) + dc
    a = nv * (1 + np.abs(cos_t)) + dc * (1 + nv) + u * ca * (1 + nv) * (1 + u) + 2 * SQRT3 * tau
    eps_u = (a + u * sin_t) / (1 - u)
    rho_lo = np.maximum(sin_t - eps_u, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        base = 1 - c.gamma(3) - np.where(rho_lo > 0, 3 * tau / rho_lo ** 2, np.inf)
        # Nu / where(s > 0, s, 1): a division by a select, not a root (under jax, Nu * (1 / s))
        nu_t = np.where(base > 0, (1 + c.quotient()) / (np.sqrt(np.maximum(base, 1e-300)) * (1 - 2 * u * c.D["sqrt"])) - 1
                        + SQRT3 * tau, np.inf)
        dw = np.where(sin_t > 0, 2 * eps_u / (sin_t + rho_lo), np.inf)     # Dunkl-Williams
    # |Nt^| <= 1 + nu_t, and always <= sqrt(3) (1 + 4u): its components are clamped to 1 + 4u
    nt_max = np.minimum(1 + nu_t, SQRT3 * (1 + 4 * u))
    eps_t = np.minimum(dw + nu_t, 1 + nt_max)
    m_t = (1 + c.gamma(3)) * (1 + nv) * nt_max + 5 * tau
    dwt = nv * nt_max + eps_t + c.gamma(3) * (1 + nv) * nt_max + 6 * tau
    theta_hi = theta + d_theta
    return dict(d_theta=d_theta, theta_hi=theta_hi, dwt=dwt, m_t=m_t, **it)


def factor_terms(c: Consts, s: dict, k) -> dict:
    """Z^ = cos phi^ + i sin phi^ against exp(i theta / k): eps_z (library), zeta (angle)."""
    u, tau = c.u, c.tau
    k = np.asarray(k, np.float64)
    phi_hi = s["theta_hi"] * (1 + c.quotient()) / k + tau           # phi = theta / k, rounded
    zeta = (s["d_theta"] + c.quotient() * s["theta_hi"]) / k + tau
    eps_z = 2 * u * c.D["cos"] + c.F["cos"] + 2 * u * c.D["sin"] * np.minimum(phi_hi, 1.0) + c.F["sin"]
    return dict(phi_hi=phi_hi, zeta=zeta, eps_z=eps_z)


def power_intensity(c: Consts, s: dict, n, e_z, m_z, im_z):
    """I = Ia^ Re W + It^ Im W against Ia* Re Z*^n + It* Im Z*^n, with |W - Z*^n| <= e_z,
    |W| <= m_z, |Im W| <= im_z: the weights' errors, the vector's, two products and a sum."""
    g2 = c.gamma(2)
    return dict(weights=s["delta_dot"] * m_z + s["dwt"] * im_z,
                recurrence=e_z,
                final=g2 * (s["m_w"] * m_z + s["m_t"] * im_z) + 3 * c.tau)


def power_form(c: Consts, s: dict, f: dict, n, eps, g, tau_step, k=None):
    """Terms of x(n) = Re((Ia - i It) W_n) for W_n a product of n factors Z' with
    |Z' - exp(i phi^)| <= eps, each of the n - 1 (or n) products within g |x||y|
    (probabilistically, Higham-Mary's gamma~: exp(lam sqrt(n) g + n g^2) - 1)."""
    n = np.asarray(n, np.float64)
    a = 1 + eps
    drift = n * a ** np.maximum(n - 1, 0) * (eps + f["zeta"])
    lam = c.lam(n if k is None else k)
    worst = np.expm1(n * np.log1p(g))
    rounding = (worst if lam is None else np.minimum(worst, np.expm1(lam * np.sqrt(n) * g + n * g * g))) * a ** n
    under = tau_step * n * (a * (1 + g)) ** n
    e_z = drift + rounding + under
    m_z = a ** n + e_z
    im_z = np.minimum(m_z, a ** n * np.minimum(1.0, n * (f["phi_hi"] + 2 * eps)) + e_z)
    out = power_intensity(c, s, n, e_z, m_z, im_z)
    spread = n * a ** np.maximum(n - 1, 0)
    del out["recurrence"]
    out["angle"] = spread * f["zeta"]              # theta^'s error, n |phi^ - phi*|
    out["modulus"] = spread * eps                  # |Z^| = 1 + eta: the drift n |eta|
    out["per_step"] = rounding + under             # the n products' roundings
    return out


def direct_first(c: Consts, s: dict, f: dict):
    """The error of one sample Ia cos phi^ + It sin phi^ (Chebyshev's and Reinsch's I(1))."""
    t = power_form(c, s, f, 1.0, f["eps_z"], c.gamma(2) * SQRT2, 3 * SQRT2 * c.tau)
    return sum(np.asarray(v, np.float64) for v in t.values())


def solve_linear(a0, cfac):
    """The least B >= 0 with B >= A0 + C B: A0 / (1 - C), infinite where C >= 1."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(cfac < 1, a0 / np.maximum(1 - cfac, 1e-300), np.inf)


def u_sum(n, s_phi):
    """sum_{j=1}^{n-1} min(n - j, 1 / sin phi): the gains of n - 1 injected errors."""
    n = np.asarray(n, np.float64)
    with np.errstate(divide="ignore"):
        inv = np.where(s_phi > 0, 1.0 / s_phi, np.inf)
    return np.minimum(n * (n - 1) / 2, np.maximum(n - 1, 0) * inv)


def u_sum2(n, s_phi):
    """sqrt(sum_{m=1}^{n-1} min(m, 1 / sin phi)^2): the same gains' 2-norm (random walk)."""
    n = np.asarray(n, np.float64)
    with np.errstate(divide="ignore"):
        inv = np.where(s_phi > 0, 1.0 / s_phi, np.inf)
    m0 = np.minimum(np.maximum(n - 1, 0), np.floor(np.minimum(inv, 1e300)))
    head = m0 * (m0 + 1) * (2 * m0 + 1) / 6
    tail = np.maximum(n - 1 - m0, 0) * np.where(np.isfinite(inv), inv, 0.0) ** 2
    return np.sqrt(head + tail)


def rounding_sum(c: Consts, n, s_phi, k):
    """The gain sum for per-step roundings: ``u_sum`` (worst case) or lam ``u_sum2``."""
    worst = u_sum(n, s_phi)
    lam = c.lam(k)
    return worst if lam is None else np.minimum(worst, lam * u_sum2(n, s_phi))


def rounding_count(c: Consts, m, k):
    """m per-step roundings with gain 1: m (worst case) or lam sqrt(m)."""
    m = np.asarray(m, np.float64)
    lam = c.lam(k)
    return m if lam is None else np.minimum(m, lam * np.sqrt(m))


def u_gain(m, s_phi):
    """|U_(m-1)(cos phi)| <= min(m, 1 / sin phi)."""
    with np.errstate(divide="ignore"):
        inv = np.where(s_phi > 0, 1.0 / s_phi, np.inf)
    return np.minimum(np.asarray(m, np.float64), inv)


# -- the declaration ----------------------------------------------------------------

@dataclass(frozen=True)
class ClosedBound:
    """A method's a-priori bound: ``terms(c, theta, k, n, setup)`` -> named terms (arrays,
    absolute intensity units) whose sum bounds |I(n) - I*(n)| at sample n; every term is
    nondecreasing in n except where ``worst`` says it bounds all n at once.

    ``growth`` is the exponent of k the bound grows with at fixed theta, ``typical`` that
    of the error the drift study measures (the same, or 1/2 where the worst case adds
    what is typically a random walk: Reinsch, Singleton), ``law`` both in words;
    ``reason`` the derivation in one line. ``power_law`` False says the measured error is
    no power of k at all (angular's: a table entry flips), so no exponent is fitted to it.
    """
    terms: Callable
    growth: float
    law: str
    typical: float = 0.0
    reason: str = ""
    power_law: bool = True     # False: the error is not a power of k (a table's bins crossed)

    @property
    def derivation(self) -> str:
        """The terms' derivation: the docstring of ``terms`` (of the function a
        ``functools.partial`` wraps, as angular:N's table size is bound)."""
        f = self.terms
        while isinstance(f, functools.partial):
            f = f.func
        return inspect.cleandoc(f.__doc__ or "")

    def breakdown(self, dtype: str, k, theta, *, backend: str = "numpy", setup: str = "acos",
                  probability: float | None = None) -> dict:
        """Named terms of the bound on max_n |error| for scanlines of angle ``theta`` (array);
        with ``probability``, the probabilistic bound (``Consts``) holding with it per scanline."""
        c = consts(dtype, backend, probability)
        theta = np.asarray(theta, np.float64)
        k = np.asarray(k, np.float64)
        with np.errstate(over="ignore", invalid="ignore"):
            out = self.terms(c, theta, k, k, setup)
        return {name: np.broadcast_to(np.asarray(v, np.float64) * WIDEN, np.broadcast(theta, k).shape)
                for name, v in out.items()}

    def __call__(self, dtype: str, k, theta, *, backend: str | None = None, setup: str = "acos",
                 probability: float | None = None):
        """The bound on max_n |I(n) - I*(n)|, for each scanline of angle ``theta``; with
        ``backend`` None, the larger of the two arithmetics'; with ``probability``, the
        probabilistic bound, which holds for a scanline with at least that probability."""
        if backend is None:
            return np.maximum(self(dtype, k, theta, backend="numpy", setup=setup, probability=probability),
                              self(dtype, k, theta, backend="jax", setup=setup, probability=probability))
        parts = self.breakdown(dtype, k, theta, backend=backend, setup=setup, probability=probability)
        total = sum(parts.values())
        return np.where(np.isnan(total), np.inf, total)

    def k_max(self, dtype: str, theta: float = 1.0, limit: float = LIMIT) -> int:
        """The largest power of two k <= 2^16 whose bound at ``theta`` is within ``limit``
        (0.05, about 13 grey levels) in both arithmetics; 0 if none."""
        ks = 2 ** np.arange(17)
        ok = self(dtype, ks, np.full(ks.shape, float(theta))) <= limit
        return int(ks[ok].max()) if ok.any() else 0


@dataclass(frozen=True)
class NoClosedBound:
    """The declaration of a method registered without a closed-form bound: its bound is the
    per-pixel analysis of its code (``accuracy.analysis.bound``), which needs the scanline,
    not only theta and k. Called like a ``ClosedBound`` it gives NaN (no a-priori number:
    nothing is compared against it, no warning is raised from it); ``k_max`` is None."""
    law: str = "no closed form: accuracy.analysis.bound (the per-pixel analysis)"
    growth: float = float("nan")
    typical: float = float("nan")
    reason: str = "registered without a closed form"

    def breakdown(self, dtype, k, theta, **kw) -> dict:
        return {}

    def __call__(self, dtype, k, theta, **kw):
        return np.full(np.broadcast(np.asarray(theta, np.float64), np.asarray(k, np.float64)).shape, np.nan)

    def k_max(self, dtype, theta: float = 1.0, limit: float = LIMIT):
        return None


__all__ = ["ClosedBound", "NoClosedBound", "Consts", "consts", "input_terms", "setup_terms", "factor_terms",
           "power_form", "power_intensity", "direct_first", "solve_linear", "u_sum2", "rounding_sum", "rounding_count", "u_sum", "u_gain", "LIMIT"]
