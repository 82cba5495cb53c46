"""Direct slerp: the paper's eq. (14) with a cosine and a sine per pixel.

    I(n) = Ia cos(t theta) + It sin(t theta),   t = n / k

Source: K. Shoemake, "Animating rotation with quaternion curves", SIGGRAPH 1985 (slerp);
T. Duff, "Smoothly shaded renderings of polyhedral objects on raster displays",
SIGGRAPH 1979 (interpolate the scalar); Hast et al. 2003, eq. (14).
"""

from ._common import sample_ratio
import numpy as np

from ._bound import setup_terms


def slerp(wa, wt, theta, k, steps, *, bk, fmt):
    xp = bk.xp
    ang = sample_ratio(k, steps, bk, fmt) * theta[..., None]
    return wa[..., None] * xp.cos(ang) + wt[..., None] * xp.sin(ang)


def bound_terms(c, theta, k, n, setup):
    """Closed-form bound at its largest over n (t = 1); a = t theta^ rounded:

        |I^ - I*| <= delta_dot + dwt min(1, a_hi)          Ia^, It^ (the tangent's error)
                   + t Dtheta + (q_t + u (1 + q_t)) t theta_hi + 2 tau   the angle: acos's, t theta's
                                               (q_t = u, t = n / k; under jax ``Consts.quotient``)
                   + M_w (2u D_cos + F) + M_t (2u D_sin min(1, a_hi) + F)   cos, sin
                   + gamma_2 (M_w + M_t) (1 + 2u D) + 3 tau        two products and a sum
    """
    s = setup_terms(c, theta, setup)
    u, tau = c.u, c.tau
    a_hi = np.minimum(1.0, s["theta_hi"] * (1 + 2 * u) + 2 * tau)
    lib = 1 + 2 * u * max(c.D["cos"], c.D["sin"]) + c.F["cos"] + c.F["sin"]
    return dict(weights=s["delta_dot"] + s["dwt"] * a_hi,
                angle=s["d_theta"] + (c.quotient() + u * (1 + c.quotient())) * s["theta_hi"] + 2 * tau,
                libm=s["m_w"] * (2 * u * c.D["cos"] + c.F["cos"]) + s["m_t"] * (2 * u * c.D["sin"] * a_hi + c.F["sin"]),
                final=c.gamma(2) * (s["m_w"] + s["m_t"] * a_hi) * lib + 3 * tau)
