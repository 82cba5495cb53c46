"""Direct slerp: the paper's eq. (14) with a cosine and a sine per pixel.

    I(n) = Ia cos(t theta) + It sin(t theta),   t = n / k

Source: K. Shoemake, "Animating rotation with quaternion curves", SIGGRAPH 1985 (slerp);
T. Duff, "Smoothly shaded renderings of polyhedral objects on raster displays",
SIGGRAPH 1979 (interpolate the scalar); Hast et al. 2003, eq. (14).
"""

from ._common import sample_ratio


def slerp(wa, wt, theta, k, steps, *, bk, fmt):
    xp = bk.xp
    ang = sample_ratio(k, steps, bk, fmt) * theta[..., None]
    return wa[..., None] * xp.cos(ang) + wt[..., None] * xp.sin(ang)
