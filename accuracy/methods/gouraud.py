"""Gouraud (1971): interpolate the vertex intensities, not the normal.

    I(n) = (1 - t) L.Na + t L.Nb,   t = n / k

Source: H. Gouraud, "Continuous shading of curved surfaces", IEEE Trans. Computers
C-20(6), 1971. Per pixel: the parameter t, two multiplies and two adds.
"""

from ._common import sample_ratio
from ._bound import input_terms


def gouraud(wa, wb, k, steps, *, bk, fmt):
    t = sample_ratio(k, steps, bk, fmt)
    return (1.0 - t) * wa[..., None] + t * wb[..., None]


def bound_terms(c, theta, k, n, setup):
    """Closed-form bound (``_bound.ClosedBound``), at its largest over n (t = 1):

        |I^ - I*| <= delta_dot                      the two weights L.Na, L.Nb
                   + M_w (q_t + u + 2 tau + u (q_t + tau))  t = n/k and 1 - t, rounded
                                               (q_t = u; under jax ``Consts.quotient``)
                   + gamma_2 M_w (1 + 3u + tau) + 3 tau   two products and a sum
    """
    it = input_terms(c)
    u, tau, mw = c.u, c.tau, it["m_w"]
    q_t = c.quotient()                     # t = n / k (under jax n * (1 / k): ``Consts.quotient``)
    return dict(weights=it["delta_dot"], parameter=mw * (q_t + u + 2 * tau + u * (q_t + tau)),
                final=c.gamma(2) * mw * (1 + 3 * u + tau) + 3 * tau)
