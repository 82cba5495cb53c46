"""Triangle meshes with per-vertex normals; the paper's test object is a torus.

A torus of major radius R (centre to tube centre) and minor radius r (tube), axis z:

    P(u, v) = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)
    N(u, v) = (cos v cos u, cos v sin u, sin v)          the exact unit normal

sampled on an n_major x n_minor grid (u = 2 pi i / n_major, v = 2 pi j / n_minor), each
grid cell split into two triangles. The vertex normals are the surface's exact normals,
so every difference between shading methods comes from interpolation, not from
averaged face normals. Source for the shape: Hast et al. 2003, Figure 2 (a torus).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """vertices (V, 3), unit normals (V, 3), triangles (T, 3) of vertex indices (float64)."""
    vertices: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray

    def __post_init__(self):
        v, n, t = self.vertices, self.normals, self.triangles
        if v.ndim != 2 or v.shape[1] != 3 or n.shape != v.shape:
            raise ValueError(f"vertices, normals: need matching (V, 3) arrays, got {v.shape}, {n.shape}")
        if t.ndim != 2 or t.shape[1] != 3 or t.min() < 0 or t.max() >= len(v):
            raise ValueError(f"triangles: need (T, 3) indices into {len(v)} vertices")


def torus(major: float = 1.0, minor: float = 0.4, n_major: int = 48, n_minor: int = 24) -> Mesh:
    """The torus above: n_major x n_minor vertices, 2 n_major n_minor triangles."""
    if not (major > minor > 0):
        raise ValueError(f"major, minor: need major > minor > 0, got {major}, {minor}")
    if n_major < 3 or n_minor < 3:
        raise ValueError(f"n_major, n_minor: need at least 3 each, got {n_major}, {n_minor}")
    u = 2 * np.pi * np.arange(n_major) / n_major
    v = 2 * np.pi * np.arange(n_minor) / n_minor
    uu, vv = np.meshgrid(u, v, indexing="ij")                 # (n_major, n_minor)
    normals = np.stack([np.cos(vv) * np.cos(uu), np.cos(vv) * np.sin(uu), np.sin(vv)], -1)
    ring = major + minor * np.cos(vv)
    verts = np.stack([ring * np.cos(uu), ring * np.sin(uu), minor * np.sin(vv)], -1)
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    a = i * n_minor + j
    b = ((i + 1) % n_major) * n_minor + j
    c = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
    d = i * n_minor + (j + 1) % n_minor
    tris = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                           np.stack([a, c, d], -1).reshape(-1, 3)])
    return Mesh(verts.reshape(-1, 3), normals.reshape(-1, 3), tris.astype(np.int64))
