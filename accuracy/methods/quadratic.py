"""Quadratic shading (Seiler 1998): the parabola through exact Phong at both ends and the
middle of the scanline, evaluated by forward differences (two additions a pixel).

    P0 = L.Na / |Na|,  Pm = L.(Na + Nb) / |Na + Nb|,  P1 = L.Nb / |Nb|      (Phong at t = 0, 1/2, 1)
    P(t) = P0 + a1 t + a2 t^2,   a1 = 4 Pm - 3 P0 - P1,   a2 = 2 (P0 + P1) - 4 Pm
    I(0) = P0,  D1 = (a1 + a2 h) h,  D2 = 2 a2 h^2   (h = 1/k);   I <- I + D, D <- D + D2

Source: L. Seiler, "Quadratic interpolation for near-Phong quality shading", SIGGRAPH 98
Conference Abstracts and Applications (sketch), 1998, p. 268: the intensity (not the
normal) interpolated by a quadratic through Phong's values at the vertices and the edge
midpoints; on one scanline, the ends and its midpoint. (The sketch's own page was not
available to the project; the parabola is the one-dimensional form of its description.)
In the renderer it would be the triangle's quadratic through its six points. Its exact
value is the parabola through the exact Phong values, evaluated in Lagrange form
(``curve``, independent of the kernel's forward differences); its model error is its
distance from exact Phong (zero at t = 0, 1/2, 1).
"""

from __future__ import annotations

import numpy as np

from ..ops import dot3
from ..truth_forms import phong_sample
from . import _magnitude as M
from ._bound import input_terms
from ._common import assemble


def coefficients(wa, wb, na, nb, h, xp):
    """(I0, D1, D2) as the kernel forms them."""
    p0 = wa / xp.sqrt(dot3(na, na))
    p1 = wb / xp.sqrt(dot3(nb, nb))
    s = na + nb
    pm = (wa + wb) / xp.sqrt(dot3(s, s))
    a1 = (4.0 * pm - 3.0 * p0) - p1
    a2 = 2.0 * ((p0 + p1) - 2.0 * pm)
    return p0, (a1 + a2 * h) * h, (2.0 * a2) * (h * h)


def forward(i0, d1, d2, steps, bk):
    """I(n) for n = 0..steps from I(0), its first difference and the constant second one."""
    def step(carry):
        i, d = carry
        i, d = i + d, d + d2
        return (i, d), i

    rest = bk.recur(step, (i0, d1 + 0.0 * i0), steps)
    return assemble(i0, rest, bk.xp)


def quadratic(wa, wb, na, nb, k, steps, *, bk, fmt):
    h = bk.rounded_ratio(1, k, fmt)
    i0, d1, d2 = coefficients(wa, wb, na, nb, h, bk.xp)
    return forward(i0, d1, d2, steps, bk)


def curve(f, k, ctx, fmt=None):
    """The exact parabola through exact Phong at t = 0, 1/2, 1 (Lagrange form;
    ``truth_forms.phong_sample``): exact at the three nodes, where exact Phong may be 0.
    The loop's invariants (4 pm) and repeated factors (1 - t, 2 t) are made once, the
    operations and their order as written: the same values."""
    p0, pm, p1 = (phong_sample(ctx, f["na"], f["nb"], f["w"], ctx.mpf(t)) for t in (0, 0.5, 1))
    pm4 = pm * 4
    out = []
    for n in range(k + 1):
        t = ctx.mpf(n) / k
        omt, t2 = 1 - t, 2 * t
        out.append(p0 * omt * (1 - t2) + pm4 * t * omt + p1 * t * (t2 - 1))
    return out


def sample_terms(c, theta):
    """P0, P1 (Mag: within e_end of exact Phong at the ends) and Pm (at the middle)."""
    it = input_terms(c)
    u, tau, dd, nu = c.u, c.tau, it["delta_dot"], it["nu"]
    theta = np.asarray(theta, np.float64)
    rho2 = 2 * np.cos(theta / 2)                                   # |Na* + Nb*|
    one = M.Mag(1.0 + 0 * theta, dd)
    # (under jax XLA may take these quotients as products with rsqrt: ``root``)
    end = M.div(c, one, M.sqrt(c, one, 1.0), 1.0, root=True)
    # Na^ + Nb^: each component within nu of the exact one, rounded: |s^ - s*| <= es (2-norm)
    es = 2 * nu + u * (rho2 + 2 * nu)
    ss = M.Mag(rho2 ** 2, es * (2 * rho2 + es) + c.gamma(3) * (rho2 + es) ** 2 + 12 * tau)
    num = M.add(c, one, one)
    num.v = np.minimum(num.v, rho2)                                # |L.(Na + Nb)| <= |Na + Nb|
    mid = M.div(c, num, M.sqrt(c, ss, rho2 ** 2), rho2, root=True)
    mid.v = np.minimum(mid.v, 1.0)
    end.v = np.minimum(end.v, 1.0)
    return end, mid


def bound_terms(c, theta, k, n, setup):
    """Closed-form bound at sample n (nondecreasing in n), from the operations of the code
    (``_magnitude``): the three Phong samples (each a dot product over a square root of a
    dot product; the middle one over |Na + Nb| >= 2 cos(theta/2), so infinite near pi), the
    coefficients a1 (|a1*| <= 8) and a2 (|a2*| <= 8), D1 = (a1 + a2 h) h and D2 = 2 a2 h^2
    with h = fl(1/k), then ``forward_differences`` with |D_j*| <= 24 / k and
    |I*| <= 5/4 (the parabola through three values in [-1, 1]: Lebesgue constant 5/4):

        start      P0's error
        constants  n e_D1 + n^2 e_D2: the rounded constants, reaching every later sample
        per_step   the 2n additions' roundings: k u at worst, sqrt(k) u typically
    """
    u, tau = c.u, c.tau
    kk = np.asarray(k, np.float64)
    end, mid = sample_terms(c, theta)
    h = M.Mag(1.0 / kk, u / kk + tau)
    a1 = M.add(c, M.add(c, M.scale(c, 4.0, mid), M.scale(c, 3.0, end)), end)
    a2 = M.scale(c, 2.0, M.add(c, M.add(c, end, end), M.scale(c, 2.0, mid)))
    a1.v, a2.v = np.minimum(a1.v, 8.0), np.minimum(a2.v, 8.0)
    d1 = M.mul(c, M.add(c, a1, M.mul(c, a2, h)), h)
    d2 = M.mul(c, M.scale(c, 2.0, a2), M.mul(c, h, h))
    return M.forward_differences(c, n, end, d1, d2, 24.0 / kk, 1.25)
