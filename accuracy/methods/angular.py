"""Angular interpolation (Kuijk & Blake 1989): I = R cos(t theta - alpha), the angle
stepped by one addition a pixel and the cosine read from a table of N entries.

Along the great circle from Na to Nb the diffuse intensity is eq. (14) of the paper,
Ia cos(n phi) + It sin(n phi), which is one cosine of a linear angle:

    R = sqrt(Ia^2 + It^2),  alpha = atan2(It, Ia)            (once a channel)
    x(0) = -alpha,  x(n) = x(n-1) + phi                       (one addition a pixel)
    a = |x|, reflected about pi: a <- 2 pi_f - a where a > pi_f      (x lies in (-pi, 2 pi))
    i = floor(a s_f + 1/2)  (clipped to 0..N-1),  I(n) = R T[i],  T[i] = cos(i pi / (N - 1))

with pi_f and s_f = (N - 1) / pi the kernel's constants rounded to the format (so they
are exact in it) and T rounded to the format when read. Source: A. A. M. Kuijk and
E. H. Blake, "Faster Phong shading via angular interpolation", Computer Graphics Forum
8(4), 1989, 315-324: interpolate the angle, not the normal, and take the cosine from a
table (the paper's two evaluation methods trade cost against accuracy; this is the
table form with nearest-entry lookup; its pages and equations were not available to the
project, so the table's layout - N entries over [0, pi], nearest entry - is this
module's choice, documented here). ``angular:N`` sets N (N >= 2; ``angular`` is N = 256).

Its exact value (decided here): the method's own model in exact arithmetic, table
included - the exact angle x(n) = n phi* - alpha*, its exact index, and the exact entry
cos(i pi / (N - 1)) (``curve``). So its rounding error is what the format does to that
model (R, the angle's drift, and - where the computed angle lands in another table bin
than the exact one - one table step), and the table's quantization, at most about
R pi / (2 (N - 1)), is model error, measured against exact Phong with the slerp-Phong
gap beside it.
"""

from __future__ import annotations

import math

import numpy as np

from . import _magnitude as M
from ._bound import factor_terms, setup_terms
from ._table import cos_table, in_format, lookup

DEFAULT_N = 256


def constants(n: int, fmt):
    """(pi_f, s_f): pi and (N - 1) / pi rounded to the format (exact in it)."""
    return in_format(math.pi, fmt), in_format((n - 1) / math.pi, fmt)


def angular(wa, wt, phi, steps, *, bk, fmt, n=DEFAULT_N):
    xp = bk.xp
    r = xp.sqrt(wa * wa + wt * wt)
    x0 = -xp.arctan2(wt, wa)

    def step(carry):
        (x,) = carry
        x = x + phi
        return (x,), x

    rest = bk.recur(step, (x0,), steps)
    x = xp.concatenate([x0[None], rest], axis=0)          # (steps + 1, C, S)
    pi_f, s_f = constants(n, fmt)
    a = xp.abs(x)
    a = xp.where(a > pi_f, 2.0 * pi_f - a, a)
    idx = xp.floor(a * s_f + 0.5)
    return xp.moveaxis(r[None] * lookup(bk, cos_table(n), idx, fmt), 0, -1)


def exact_curve(f, k, ctx, fmt, n=DEFAULT_N):
    """The model exactly: x(n) = n phi* - alpha* (a product, not n additions), its exact bin."""
    pi_f, s_f = constants(n, fmt)
    table = cos_table(n)
    r = ctx.sqrt(f["wa"] ** 2 + f["wt"] ** 2)
    alpha = ctx.atan2(f["wt"], f["wa"])
    two_pi, half, phi = 2 * ctx.mpf(pi_f), ctx.mpf(0.5), f["phi"]
    entry = {}          # the table's entries met, r T(i), made once each
    out = []
    for j in range(k + 1):
        a = abs(j * phi - alpha)
        if a > pi_f:
            a = two_pi - a
        i = min(max(int(ctx.floor(a * s_f + half)), 0), n - 1)
        if i not in entry:
            entry[i] = r * ctx.mpf(table[i].numerator) / table[i].denominator
        out.append(entry[i])
    return out


def bound_terms(c, theta, k, n_sample, setup, n=DEFAULT_N):
    """Closed-form bound at sample n (nondecreasing in n). With D = delta_dot + dwt
    (|(Ia^, It^) - (Ia*, It*)|, ``_bound.setup_terms``), h = pi / (N - 1), s_f h <= 1 + 2u:

        radius     |R^ - R*| <= D + (gamma_2 / 2 + 2 u D_sqrt) (1 + D) + tau    (R Lipschitz 1)
        phase      R* |T^ - T*|, with T^ = T(i^) rounded (u) and |T(i) - T(j)| <= |i - j| h:
                   |i^ - i*| <= |y^ - y*| + 1 (a floor), y = a s_f + 1/2, and
                   |y^ - y*| <= s_f (e_alpha + e_x) + u (2N + 1)(1 + 2u); alpha by atan2 errs by
                   D / (R* - D) (+ its library error), so R* e_alpha <= 2 D where R* >= 2 D
                   (else R* |T^ - T*| <= 2 R* < 4 D): at most 4 D (1 + 2u) + s_f h e_x + ...
                   e_x = n zeta + n u 2 pi (1 + u) + 2 pi u (the n additions of phi^, the
                   reflection), zeta = |phi^ - theta/k| (``factor_terms``)
        flip       h (1 + 2u): the one table step a rounding may cross, whatever the format
        final      u (1 + D)(1 + u) + tau: the product R T
    capped at 2 (1 + D) for the phase and flip together. The flip term does not shrink with u:
    a computed angle within rounding of a bin edge reads the neighbouring entry.
    """
    s = setup_terms(c, theta, setup)
    f = factor_terms(c, s, k)
    u, tau = c.u, c.tau
    theta = np.asarray(theta, np.float64)
    nn = np.asarray(n_sample, np.float64)
    d = s["delta_dot"] + s["dwt"]
    h = math.pi / (n - 1)
    radius = d + (c.gamma(2) / 2 + 2 * u * c.D["sqrt"]) * (1 + d) + tau + 0 * theta
    e_x = nn * f["zeta"] + nn * u * 2 * math.pi * (1 + u) + 2 * math.pi * u + nn * tau
    # atan2's absolute floor F: below 1 radian as declared; a floor of radians is the branch-cut
    # event of accuracy.libm (XLA's float64 atan2 gives -pi for +pi where y is subnormal), an
    # angle equal to the exact one modulo 2 pi, and the kernel reads cos of it (2 pi periodic)
    f_atan2 = c.F["atan2"] if c.F["atan2"] < 1 else 2 * u * math.pi
    lib = 2 * u * c.D["atan2"] * math.pi + f_atan2
    y_round = u * (2 * n + 1) * (1 + 2 * u)
    phase = 4 * d * (1 + 2 * u) + (1 + 2 * u) * (e_x + lib) + h * y_round
    flip = h * (1 + 2 * u) + 0 * theta
    cap = 2 * (1 + d)
    final = u * (1 + d) * (1 + u) + u + tau
    return dict(radius=radius, phase=np.minimum(phase, cap), flip=np.minimum(flip, cap), final=final + 0 * theta)
