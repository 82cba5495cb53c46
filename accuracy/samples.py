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


def bound_set(dtype: str, *, seed: int = 7, n_regular: int = 24, n_edge: int = 8):
    """A fixed seeded design (the truth engines' tests use it): (na, nb, light, theta), float64.
    The bounds are tested on ``corners`` (fresh seeds, the edges), not on this.

    ``n_regular`` scanlines with theta uniform in [0.05, pi - 0.05]; ``n_edge`` each of:
    theta log-uniform in [1e-7, 1e-2]; theta = pi - delta, delta log-uniform over two
    decades from 16u of the format (closer to pi the rounded normals are antipodal);
    and a grazing light (perpendicular to Na) at random theta.
    """
    from .dtypes import resolve

    u = resolve(dtype).unit_roundoff
    rng = np.random.default_rng(seed)
    lo = np.log10(16 * u)
    delta = np.minimum(10 ** rng.uniform(lo, lo + 2, n_edge), 1.0)
    parts = [scanlines(n_regular, seed=seed, theta_range=(0.05, np.pi - 0.05)),
             scanlines(n_edge, 10 ** rng.uniform(-7, -2, n_edge), seed=seed + 1),
             scanlines(n_edge, np.pi - delta, seed=seed + 2),
             scanlines(n_edge, seed=seed + 3, grazing=True)]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(4))


CORNERS = ("random", "small", "near_pi", "tangent")


def rounded_theta(na, nb, dtype: str):
    """The angle between the normals as the format rounds them (what truth sees), in float64:
    atan2(|a x b|, a . b) of the rounded vectors, accurate at 0 and at pi alike. The
    closed-form bounds (``Method.bound``) take this angle. Each vector is scaled by a power
    of two first (its largest component into [0.5, 1)), so that no square or cross product
    of a tiny or huge float64 vector under- or overflows."""
    from .dtypes import resolve
    from .inputs import scale_pow2

    f = resolve(dtype).np_dtype
    a, b = (scale_pow2(np.asarray(v, np.float64).astype(f), resolve("float64")) for v in (na, nb))
    a, b = (v / np.linalg.norm(v, axis=-1, keepdims=True) for v in (a, b))
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), (a * b).sum(-1))


def tangent_light(na, nb):
    """The unit tangent Nt = (Nb - (Na.Nb) Na) / |...| of unit na, nb (float64): a light along
    it puts all of the intensity in It, none in Ia."""
    return _unit(nb - (na * nb).sum(-1, keepdims=True) * na)


def corners(dtype: str, design: str, n: int, *, seed: int):
    """Scanlines where error bounds break if they are going to: (na, nb, light, theta).

    - ``random``: theta uniform in (1e-3, pi - 1e-3), light uniform on the sphere;
    - ``small``: theta log-uniform from 4u to 30 sqrt(u) of the format (where the rounding
      of cos(theta) meets 1 - cos(theta), and below);
    - ``near_pi``: pi - theta log-uniform from 64u to max(0.05, 256u) (the tangent's
      conditioning; closer, the rounded normals are antipodal);
    - ``tangent``: theta as ``small``, the light along the unit tangent Nt (all of It).
    """
    from .dtypes import resolve

    u = resolve(dtype).unit_roundoff
    rng = np.random.default_rng(seed)
    small = np.exp(rng.uniform(np.log(4 * u), np.log(30 * np.sqrt(u)), n))
    if design == "random":
        return scanlines(n, seed=seed)
    if design == "small":
        return scanlines(n, small, seed=seed)
    if design == "near_pi":
        return scanlines(n, np.pi - np.exp(rng.uniform(np.log(64 * u), np.log(max(0.05, 256 * u)), n)),
                         seed=seed)
    if design == "tangent":
        na, nb, _, theta = scanlines(n, small, seed=seed)
        return na, nb, tangent_light(na, nb), theta
    raise ValueError(f"design: unknown design {design!r}; valid: {', '.join(CORNERS)}")


def views(na, nb, light, *, seed: int, highlights: int | None = None, spread: float = 0.05):
    """Unit view directions for the Blinn term, one a scanline (float64), and which of them
    sit at a highlight: ``(view, at_highlight)``.

    Uniform on the sphere, except for the first ``highlights`` scanlines (default a third,
    n // 3): there the half vector is set near the normal n* among Na, Nb and their mid
    normal that faces the light the most (L.n* > 0): H* = (n* + spread w) / |...| with w a
    random unit vector orthogonal to n* and w.L >= 0 (so that L.H* > 0), and
    V = 2 (L.H*) H* - L, the reflection of the unit L about H*, so that
    (L + V) / |L + V| = H* and max(0, H.N)^s is near 1 where N passes n*:
    the highlight, where the power multiplies the error of H.N by s. A scanline whose
    normals all face away from the light (no L.n* > 0) keeps its uniform view and is not a
    highlight. With L nearly orthogonal to n* (the ``tangent`` design) L + V is small and H
    is formed from a cancelling sum: a corner of its own."""
    na, nb, light = (np.asarray(a, np.float64) for a in (na, nb, light))
    for name, a in (("na", na), ("nb", nb), ("light", light)):
        if a.ndim != 2 or a.shape[-1] != 3 or a.shape != na.shape:
            raise ValueError(f"{name}: expected an (n, 3) array like na{na.shape}, got shape {a.shape}")
    n = len(na)
    count = n // 3 if highlights is None else highlights
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 0 <= count <= n:
        raise ValueError(f"highlights: expected an integer in 0..{n}, got {highlights!r}")
    rng = np.random.default_rng(seed)
    v = _unit(rng.normal(size=na.shape))
    w = rng.normal(size=na.shape)
    cand = _unit(np.stack([na, nb, na + nb + 1e-300], axis=1))           # (n, 3 candidates, 3), unit
    facing = np.einsum("nij,nj->ni", cand, light)
    best = np.argmax(facing, axis=1)
    star = cand[np.arange(n), best]
    w = _unit(w - np.sum(w * star, axis=-1, keepdims=True) * star)
    w = np.where(np.sum(w * light, axis=-1, keepdims=True) < 0, -w, w)     # L.H* > L.n* > 0: H* faces L
    h = _unit(star + spread * w)
    mirror = 2 * np.sum(light * h, axis=-1, keepdims=True) * h - light
    at = (np.arange(n) < int(count)) & (facing[np.arange(n), best] > 0)
    v[at] = _unit(mirror[at])
    return v, at
