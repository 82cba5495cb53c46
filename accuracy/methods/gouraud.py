"""Gouraud (1971): interpolate the vertex intensities, not the normal.

    I(n) = (1 - t) L.Na + t L.Nb,   t = n / k

Source: H. Gouraud, "Continuous shading of curved surfaces", IEEE Trans. Computers
C-20(6), 1971. Per pixel: the parameter t, two multiplies and two adds.
"""

from ._common import sample_ratio


def gouraud(wa, wb, k, steps, *, bk, fmt):
    t = sample_ratio(k, steps, bk, fmt)
    return (1.0 - t) * wa[..., None] + t * wb[..., None]
