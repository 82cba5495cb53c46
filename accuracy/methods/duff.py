"""Duff (1979): Phong's model computed incrementally along the scanline.

    N(t) = (1 - t) Na + t Nb,   L.N(t) = Ia + t (Ib - Ia)                    (linear in t)
    |N(t)|^2 = aa + 2 (ab - aa) t + (aa - 2 ab + bb) t^2,   aa = Na.Na, ab = Na.Nb, bb = Nb.Nb
    I(n) = L.N / |N|,   t = n / k

Both polynomials by forward differences - L.N by one addition a pixel, |N|^2 by two -
then one square root and one division a pixel (Duff's alternative is a reciprocal square
root and a multiplication). Source: T. Duff, "Smoothly shaded renderings of polyhedral
objects on raster displays", Computer Graphics (SIGGRAPH '79) 13(2), 1979, 270-275: the
observation that N.L is linear and N.N quadratic along a span, so that Phong shading
needs no vector normalization per pixel, only these scalars (the page and equation
numbers were not checked against the paper's text: it was not available to the project;
the formulas are the expansion of Phong's, derived here). Its exact value is Phong's
(``exact = "phong"``): the same model, different rounding, whose drift is the question.
"""

from __future__ import annotations

import numpy as np

from ..ops import dot3
from . import _magnitude as M
from ._bound import input_terms
from ._common import assemble


def coefficients(wa, wb, na, nb, h):
    """The kernel's per-scanline constants from the fields and h = 1/k (rounded once):
    (num0, dnum, sq0, dsq0, d2sq): L.N and |N|^2 at t = 0 and their forward differences."""
    aa, ab, bb = dot3(na, na), dot3(na, nb), dot3(nb, nb)
    a1 = 2.0 * (ab - aa)
    a2 = (aa - ab) + (bb - ab)
    return wa, (wb - wa) * h, aa, (a1 + a2 * h) * h, (2.0 * a2) * (h * h)


def quotient(num, sq, xp):
    """L.N / sqrt(|N|^2), with |N|^2 raised to (L.N)^2 first: |L.N| <= |N| for a unit L
    (Cauchy-Schwarz), so on exact values this changes nothing, while near theta = pi, where
    the forward differences may carry |N|^2 below zero, |I| stays <= 1 instead of NaN
    (0 where both vanish)."""
    d = xp.maximum(sq, num * num)
    return xp.where(d > 0, num / xp.sqrt(d), 0.0 * num)


def duff(wa, wb, na, nb, k, steps, *, bk, fmt):
    xp = bk.xp
    h = bk.rounded_ratio(1, k, fmt)
    num0, dn, sq0, ds0, d2 = coefficients(wa, wb, na, nb, h)

    def step(carry):
        num, sq, ds = carry
        num, sq, ds = num + dn, sq + ds, ds + d2
        return (num, sq, ds), quotient(num, sq, xp)

    rest = bk.recur(step, (num0, sq0, ds0), steps)
    return assemble(quotient(num0, sq0, xp), rest, xp)


def bound_terms(c, theta, k, n, setup):
    """Closed-form bound at sample n (nondecreasing in n). With dd = delta_dot (the error
    of a dot product of normalized vectors, ``_bound``), h^ = fl(1/k), and the exact
    |N*(t)|^2 = 1 - 4 sin^2(theta/2) t (1 - t) >= rho^2 = cos^2(theta/2):

        the constants (``_magnitude``): aa, bb within dd of 1, ab of cos theta, L.Na, L.Nb
            within dd; a1 = 2(ab - aa), a2 = (aa - ab) + (bb - ab) (|a2*| = 4 sin^2(theta/2)),
            dnum = (wb - wa) h, dsq0 = (a1 + a2 h) h, d2 = 2 a2 h^2 each carried through
        numerator  E_num: forward differences of L.N (``forward_differences``: |L.N*| <= 1,
                   |dnum*| <= 2 sin(theta/2) / k), divided by sqrt(rho^2 - E_sq)
        norm       E_sq: those of |N|^2 (|N*|^2 <= 1, |dsq_j*| <= |a2*| / k), plus
                   2 E_num + E_num^2 + u (1 + E_num)^2 for its raise to (L.N)^2; the quotient
                   moves by at most E_sq / (sqrt(lo) (sqrt(lo) + rho)), lo = rho^2 - E_sq,
                   since |L.N*| / |N*| <= 1
        final      the square root and the division: (1 + q) / (1 - 2 u D_sqrt) - 1 of a
                   (q = u; under jax the product with rsqrt, ``Consts.quotient``)
                   value within 1 + (the above), plus 2 tau
    Infinite where lo <= 0 (theta near pi, as Phong's). Growth: the per-step additions,
    n u each sum: k u at worst, a random walk sqrt(k) u typically.
    """
    it = input_terms(c)
    u, tau, dd = c.u, c.tau, it["delta_dot"]
    theta = np.asarray(theta, np.float64)
    kk = np.asarray(k, np.float64)
    half_s = np.sin(theta / 2)
    rho = np.cos(theta / 2)
    one = M.Mag(1.0 + 0 * theta, dd)
    h = M.Mag(1.0 / kk, u / kk + tau)
    wa = wb = aa = bb = one
    ab = M.Mag(np.abs(np.cos(theta)), dd)
    a1 = M.scale(c, 2.0, M.add(c, ab, aa))
    a2 = M.add(c, M.add(c, aa, ab), M.add(c, bb, ab))
    a2.v = np.minimum(a2.v, 4 * half_s ** 2)            # |a2*| = 2 - 2 cos theta exactly
    a1.v = np.minimum(a1.v, 4 * half_s ** 2)            # a1* = -a2* for unit normals
    dn = M.mul(c, M.add(c, wb, wa), h)
    dn.v = np.minimum(dn.v, 2 * half_s / kk)
    ds0 = M.mul(c, M.add(c, a1, M.mul(c, a2, h)), h)
    d2 = M.mul(c, M.scale(c, 2.0, a2), M.mul(c, h, h))
    num = M.forward_differences(c, n, M.Mag(1.0, dd), dn, M.Mag(0.0, 0.0), 2 * half_s / kk, 1.0)
    sq = M.forward_differences(c, n, M.Mag(1.0, dd), ds0, d2, 4 * half_s ** 2 / kk, 1.0)
    e_num, e_sq = sum(num.values()), sum(sq.values())
    # the raise of |N|^2 to (L.N)^2 (``quotient``): (L.N^)^2 <= |N*|^2 + 2 E_num + E_num^2, rounded
    e_sq = e_sq + 2 * e_num + e_num ** 2 + u * (1 + e_num) ** 2
    lo = rho ** 2 - e_sq
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = lo > 0
        s_lo = np.sqrt(np.where(ok, lo, 1.0))
        numerator = np.where(ok, e_num / s_lo, np.inf)
        norm = np.where(ok, e_sq / (s_lo * (s_lo + rho)), np.inf)
    r_rnd = (1 + c.quotient(root=True)) / (1 - 2 * u * c.D["sqrt"]) - 1      # under jax, L.N * rsqrt(|N|^2)
    final = r_rnd * (1 + numerator + norm) + 2 * tau
    return dict(numerator=numerator, norm=norm, final=final)
