"""Phong (1975), and what GPUs do per fragment ("nlerp"): lerp the normal, normalize.

    N(t) = (1 - t) Na + t Nb,   I(n) = L.N(t) / |N(t)|,   t = n / k

Source: B. T. Phong, "Illumination for computer generated pictures", CACM 18(6), 1975.
Per pixel: the parameter, a 3-vector lerp, two dot products, a square root, a division.
"""

from ._common import sample_ratio
import numpy as np

from ._bound import SQRT3, input_terms


def phong(na, nb, w, k, steps, *, bk, fmt):
    t = bk.shared(sample_ratio(k, steps, bk, fmt))        # in s = 1 - t and beside it
    s = 1.0 - t
    # N(t)'s error reaches I along L.N and along |N|, and its radial part cancels between
    # them (I is scale-invariant): the analysis carries each component's as a symbol, under
    # numpy's arithmetic only (XLA need not give its uses one rounding: BallOps.shared)
    nx = bk.shared(s * na[..., 0, None] + t * nb[..., 0, None], numpy_only=True)
    ny = bk.shared(s * na[..., 1, None] + t * nb[..., 1, None], numpy_only=True)
    nz = bk.shared(s * na[..., 2, None] + t * nb[..., 2, None], numpy_only=True)
    num = w[..., 0, None] * nx + w[..., 1, None] * ny + w[..., 2, None] * nz
    return num / bk.xp.sqrt(nx * nx + ny * ny + nz * nz)


def bound_terms(c, theta, k, n, setup):
    """Closed-form bound at its largest over n: |N*(t)| >= rho = cos(theta/2) (t = 1/2)
    and the parameter's roundings at t = 1, together.

        N^ errs from N*(t) by eps_N = e_t (1 + nu) + nu + gamma_2 (1 + e_t)(1 + nu) + 3 sqrt(3) tau
        normalizing: 2 eps_N / (rho + max(rho - eps_N, 0))      (Dunkl-Williams)
        the light L^: nu;  the dot product, sqrt and division: (1 + nu) r + gamma_3 (1 + nu) (1 + r)
    with e_t = q_t + u + 2 tau + u (q_t + tau) (t = n / k and 1 - t rounded; q_t = u, under
    jax u + u (1 + u) for XLA's n * (1 / k): ``Consts.quotient``) and r the relative error of
    the computed |N^| and the division (under jax a product with rsqrt). Infinite where |N| may vanish (theta near pi).
    """
    it = input_terms(c)
    u, tau, nv = c.u, c.tau, it["nu_vec"]
    theta = np.asarray(theta, np.float64)
    e_t = c.quotient() + u + 2 * tau + u * (c.quotient() + tau)        # t = n / k, then 1 - t
    eps_n = e_t * (1 + nv) + nv + c.gamma(2) * (1 + e_t) * (1 + nv) + 3 * SQRT3 * tau
    rho = np.cos(theta / 2)
    rho_lo = np.maximum(rho - eps_n, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        base = 1 - c.gamma(3) - np.where(rho_lo > 0, 3 * tau / rho_lo ** 2, np.inf)
        r = np.where(base > 0, (1 + c.quotient(root=True)) / (np.sqrt(np.maximum(base, 1e-300)) * (1 - 2 * u * c.D["sqrt"])) - 1,
                     np.inf) + np.where(rho_lo > 0, tau / rho_lo, np.inf)
        lip = np.minimum(2 * eps_n / (rho + rho_lo), 2.0)
        comp = (1 + nv) * r + (c.gamma(3) * (1 + nv) + 5 * tau / rho_lo) * (1 + r) + tau
    return dict(normal=lip, light=nv + 0 * theta, normalize=comp)
