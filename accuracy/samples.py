"""Seeded random scanlines: the inputs of tests, demos and sweeps.

``scanlines(n, theta, seed)`` draws Na uniformly on the sphere, a tangent direction
uniformly orthogonal to it, and Nb at exactly the requested angle theta (in float64),
and a light uniformly on the sphere; ``grazing=True`` puts the light perpendicular to
Na, in the plane of Na and Nb's normal direction.
"""

from __future__ import annotations

import numpy as np


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def sphere(rng, n):
    return _unit(rng.standard_normal((n, 3)))


def scanlines(n: int, theta=None, *, seed: int = 0, theta_range=(1e-3, np.pi - 1e-3), grazing=False):
    """(na, nb, light, theta) as float64 arrays: n scanlines at angle(s) theta."""
    rng = np.random.default_rng(seed)
    na = sphere(rng, n)
    r = rng.standard_normal((n, 3))
    tangent = _unit(r - (r * na).sum(-1, keepdims=True) * na)
    if theta is None:
        lo, hi = theta_range
        theta = rng.uniform(lo, hi, n)
    theta = np.broadcast_to(np.asarray(theta, np.float64), (n,))
    nb = np.cos(theta)[:, None] * na + np.sin(theta)[:, None] * tangent
    light = sphere(rng, n)
    if grazing:
        light = _unit(np.cross(na, tangent))
    return na, nb, light, theta
