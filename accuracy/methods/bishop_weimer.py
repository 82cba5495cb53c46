"""Bishop & Weimer (1986), "fast Phong shading": the second-order Taylor expansion of
Duff's intensity, evaluated by forward differences (two additions a pixel).

Along the scanline Duff's intensity is (``duff``)

    f(t) = g(t) / sqrt(h(t)),  g = Ia + B t,  B = Ib - Ia,  h = aa + a1 t + a2 t^2
    a1 = 2 (ab - aa),  a2 = aa - 2 ab + bb        (aa = Na.Na, ab = Na.Nb, bb = Nb.Nb)

and Bishop & Weimer replace it by its Taylor polynomial of degree 2 about a point t0:

    f'  = (B - g h' / (2 h)) / sqrt h
    f'' = (-B h' / h - g a2 / h + 3 g h'^2 / (4 h^2)) / sqrt h      (h'' = 2 a2)
    P(t) = f(t0) + f'(t0) (t - t0) + f''(t0) (t - t0)^2 / 2
    I(0) = P(0),  D1 = (P'(0) + P'' h / 2) h,  D2 = P'' h^2   (h = 1/k);  I <- I + D, D <- D + D2
    I(n) cut to [-1, 1] (``clamp``: the polynomial overshoots far from t0)

Source: G. Bishop and D. M. Weimer, "Fast Phong shading", Computer Graphics (SIGGRAPH
'86) 20(4), 1986, 103-106. They expand the triangle's intensity (ax + by + c) /
sqrt(dx^2 + exy + fy^2 + gx + hy + i) in two dimensions about the origin of their
coordinates, a vertex (their coefficients T0..T5; restricted to a scanline from that
vertex they are f(0), f'(0), f''(0)/2 above). (The paper's pages were not available to the
project: the coefficients here are derived from that expression, and agree with its
one-dimensional restriction as quoted in secondary sources.) On a lone scanline the
expansion point is a choice: ``bishop-weimer`` expands at the midpoint t0 = 1/2, where
h' = bb - aa = 0 for unit normals and the error is smallest; ``bishop-weimer-start`` at
t0 = 0, the paper's vertex, where the error at the far end is largest (reported, not
recommended). The exact value is the Taylor polynomial of the exact f (``curve``, from
mpmath's own Taylor coefficients, independent of the formulas above); its model error is
its distance from exact Phong.
"""

from __future__ import annotations

import numpy as np

from ..ops import dot3
from ..truth_forms import phong_sample
from . import _magnitude as M
from ._bound import input_terms
from .quadratic import forward


def coefficients(wa, wb, na, nb, h, xp, t0):
    """(I0, D1, D2) as the kernel forms them, for the expansion point t0 (0 or 1/2)."""
    aa, ab, bb = dot3(na, na), dot3(na, nb), dot3(nb, nb)
    a2 = (aa - ab) + (bb - ab)
    b = wb - wa
    if t0 == 0:
        g, hv, hp = wa, aa, 2.0 * (ab - aa)
    else:
        s = na + nb
        g, hv, hp = 0.5 * (wa + wb), 0.25 * dot3(s, s), bb - aa
    rs = xp.sqrt(hv)
    q = hp / hv
    f0 = g / rs
    f1 = (b - 0.5 * (g * q)) / rs
    f2 = ((0.75 * (g * (q * q)) - b * q) - g * (a2 / hv)) / rs
    if t0 == 0:
        i0, p1 = f0, f1
    else:
        i0 = (f0 - 0.5 * f1) + 0.125 * f2
        p1 = f1 - 0.5 * f2
    return i0, (p1 + 0.5 * (f2 * h)) * h, f2 * (h * h)


def clamp(v, xp):
    """The polynomial cut to [-1, 1], where every intensity of a unit light lies: away from its
    expansion point it leaves that range (up to 1.7 at theta = 3), and a specular power would
    amplify the overshoot. Part of the method's model (its exact value is cut too)."""
    return xp.minimum(xp.maximum(v, -1.0), 1.0)


def _kernel(t0):
    def bishop_weimer(wa, wb, na, nb, k, steps, *, bk, fmt):
        h = bk.rounded_ratio(1, k, fmt)
        i0, d1, d2 = coefficients(wa, wb, na, nb, h, bk.xp, t0)
        return clamp(forward(i0, d1, d2, steps, bk), bk.xp)
    return bishop_weimer


midpoint = _kernel(0.5)
start = _kernel(0)


def _curve(t0):
    def curve(f, k, ctx, fmt=None):
        """The degree-2 Taylor polynomial of the exact f(t) = L.N(t) / |N(t)| about t0
        (Phong's exact sample, ``truth_forms.phong_sample``)."""
        na, nb, w = f["na"], f["nb"], f["w"]
        c0, c1, c2 = ctx.taylor(lambda t: phong_sample(ctx, na, nb, w, t), ctx.mpf(t0), 2)
        lo, hi = ctx.mpf(-1), ctx.mpf(1)
        out = []
        for n in range(k + 1):
            x = ctx.mpf(n) / k - t0         # made once a sample; the terms as written
            out.append(min(max(c0 + c1 * x + c2 * x ** 2, lo), hi))
        return out
    return curve


curve_midpoint = _curve(0.5)
curve_start = _curve(0)


def _bound_terms(t0):
    def bound_terms(c, theta, k, n, setup):
        """Closed-form bound at sample n (nondecreasing in n), from the operations of the code
        (``_magnitude``) with the exact magnitudes of unit normals at angle theta: |g(t0)|
        <= 1 (t0 = 0) or cos(theta/2) (t0 = 1/2, g = L.(Na + Nb)/2), h(t0) = 1 or
        cos^2(theta/2) (its lower bound divides), |h'(t0)| = 4 sin^2(theta/2) or 0 (only
        its rounding, bb - aa), |a2| = |B| / ... <= 4 sin^2(theta/2), |B| <= 2 sin(theta/2);
        then ``forward_differences`` with |D_j*| <= (|P'(0)| + |P''|) / k and
        |I*| <= |P(0)| + |P'(0)| + |P''| / 2:

            start      I0's error (the expansion's value at t = 0)
            constants  n e_D1 + n^2 e_D2
            per_step   the 2n additions' roundings: k u at worst, sqrt(k) u typically
        The cut to [-1, 1] is 1-Lipschitz: it adds nothing. Infinite near theta = pi
        (h(1/2) -> 0), for the midpoint form.
        """
        it = input_terms(c)
        u, tau, dd, nu = c.u, c.tau, it["delta_dot"], it["nu"]
        theta = np.asarray(theta, np.float64)
        kk = np.asarray(k, np.float64)
        half_s, rho = np.sin(theta / 2), np.cos(theta / 2)
        one = M.Mag(1.0 + 0 * theta, dd)
        ab = M.Mag(np.abs(np.cos(theta)), dd)
        a2 = M.add(c, M.add(c, one, ab), M.add(c, one, ab))
        a2.v = np.minimum(a2.v, 4 * half_s ** 2)
        b = M.add(c, one, one)
        b.v = np.minimum(b.v, 2 * half_s)
        if t0 == 0:
            g, hv, lo = one, one, 1.0
            hp = M.scale(c, 2.0, M.add(c, ab, one))
            hp.v = np.minimum(hp.v, 4 * half_s ** 2)
        else:
            g = M.scale(c, 0.5, M.add(c, one, one))
            g.v = np.minimum(g.v, rho)
            rho2 = 2 * rho
            es = 2 * nu + u * (rho2 + 2 * nu)
            hv = M.scale(c, 0.25, M.Mag(rho2 ** 2, es * (2 * rho2 + es) + c.gamma(3) * (rho2 + es) ** 2 + 12 * tau))
            lo = rho ** 2
            hp = M.add(c, one, one)
            hp.v = 0 * theta                            # bb* - aa* = 0
        rs = M.sqrt(c, hv, lo)
        rlo = np.sqrt(lo)
        q = M.div(c, hp, hv, lo)
        f0 = M.div(c, g, rs, rlo, root=True)
        f1 = M.div(c, M.add(c, b, M.scale(c, 0.5, M.mul(c, g, q))), rs, rlo, root=True)
        f2 = M.div(c, M.add(c, M.add(c, M.scale(c, 0.75, M.mul(c, g, M.mul(c, q, q))), M.mul(c, b, q)),
                              M.mul(c, g, M.div(c, a2, hv, lo))), rs, rlo, root=True)
        if t0 == 0:
            i0, p1 = f0, f1
        else:
            i0 = M.add(c, M.add(c, f0, M.scale(c, 0.5, f1)), M.scale(c, 0.125, f2))
            p1 = M.add(c, f1, M.scale(c, 0.5, f2))
        h = M.Mag(1.0 / kk, u / kk + tau)
        d1 = M.mul(c, M.add(c, p1, M.scale(c, 0.5, M.mul(c, f2, h))), h)
        d2 = M.mul(c, f2, M.mul(c, h, h))
        d_max = (p1.v + f2.v) / kk
        i_max = i0.v + p1.v + f2.v / 2
        return M.forward_differences(c, n, i0, d1, d2, d_max, i_max)
    return bound_terms


bound_midpoint = _bound_terms(0.5)
bound_start = _bound_terms(0)
