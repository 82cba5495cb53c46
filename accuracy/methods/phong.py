"""Phong (1975), and what GPUs do per fragment ("nlerp"): lerp the normal, normalize.

    N(t) = (1 - t) Na + t Nb,   I(n) = L.N(t) / |N(t)|,   t = n / k

Source: B. T. Phong, "Illumination for computer generated pictures", CACM 18(6), 1975.
Per pixel: the parameter, a 3-vector lerp, two dot products, a square root, a division.
"""

from ._common import sample_ratio


def phong(na, nb, w, k, steps, *, bk, fmt):
    t = sample_ratio(k, steps, bk, fmt)
    s = 1.0 - t
    nx = s * na[..., 0, None] + t * nb[..., 0, None]
    ny = s * na[..., 1, None] + t * nb[..., 1, None]
    nz = s * na[..., 2, None] + t * nb[..., 2, None]
    num = w[..., 0, None] * nx + w[..., 1, None] * ny + w[..., 2, None] * nz
    return num / bk.xp.sqrt(nx * nx + ny * ny + nz * nz)
