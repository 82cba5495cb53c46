"""Triangles walked scanline by scanline, vectorized over triangles and rows.

For each front-facing triangle with vertices sorted by y (y0 <= y1 <= y2), every pixel
row j whose centre c = j + 1/2 lies in [y0, y2) crosses the long edge 0-2 and one short
edge (0-1 above y1, 1-2 below). On an edge a-b the crossing has parameter

    s = (c - ya) / (yb - ya),   x = xa + s (xb - xa),   1/z = (1-s)/za + s/zb

and the row's span covers the pixels whose centres lie in [xl, xr): columns
ceil(xl - 1/2) .. ceil(xr - 1/2) - 1 (half-open on both axes, so triangles sharing an
edge do not both cover a pixel centre on it). Each covered pixel has its position
t = (i + 1/2 - xl) / (xr - xl) in the span. This is the classic scanline walk of
Gouraud 1971 and Phong 1975; here it is a set of numpy array operations over all
(triangle, row) pairs at once.

Visibility: the depth 1/z is interpolated linearly across the span (exact in screen
space) and the z-buffer keeps, per pixel, the span with the largest 1/z (the nearest).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Edge:
    """Per span, one end: the edge's vertex indices (a, b) and the crossing parameter s."""
    a: np.ndarray
    b: np.ndarray
    s: np.ndarray


@dataclass(frozen=True)
class Spans:
    """The scanline spans of a mesh, and their pixels.

    Per span (S): triangle, row, the edge crossings ``xl``, ``xr``, the ends ``left`` and
    ``right`` (``Edge``), the first and last covered columns ``i0``, ``i1``, and the
    positions ``t0``, ``t1`` of those pixel centres in [xl, xr].
    Per covered pixel (P, before visibility): ``pixel_span``, ``pixel_n`` (its index
    from the span's first pixel), ``pixel_flat`` (row * width + column), ``pixel_invz``.
    """
    width: int
    height: int
    triangle: np.ndarray
    row: np.ndarray
    xl: np.ndarray
    xr: np.ndarray
    left: Edge
    right: Edge
    i0: np.ndarray
    i1: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    pixel_span: np.ndarray
    pixel_n: np.ndarray
    pixel_flat: np.ndarray
    pixel_invz: np.ndarray

    @property
    def count(self) -> int:
        return int(self.triangle.size)

    @property
    def pixels(self) -> np.ndarray:
        """Covered pixels per span: i1 - i0 + 1."""
        return self.i1 - self.i0 + 1


def front_facing(mesh, eye) -> np.ndarray:
    """Triangles whose face (oriented by its vertex normals) looks toward the eye."""
    v = mesh.vertices[mesh.triangles]                     # (T, 3, 3)
    fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    fn *= np.sign((fn * mesh.normals[mesh.triangles].sum(1)).sum(-1))[:, None]
    return (fn * (np.asarray(eye, np.float64) - v.mean(1))).sum(-1) > 0


def walk(mesh, camera, *, cull=True) -> Spans:
    """All spans of the (front-facing) triangles of ``mesh`` seen by ``camera``."""
    W, H = camera.width, camera.height
    px, py, iz = camera.project(mesh.vertices)
    tid_all = np.flatnonzero(front_facing(mesh, camera.eye)) if cull else np.arange(len(mesh.triangles))
    tris = mesh.triangles[tid_all]
    # sort each triangle's vertices by y (ties by index, so the order is deterministic)
    order = np.lexsort((np.broadcast_to(np.arange(3), tris.shape), py[tris]), axis=-1)
    tv = np.take_along_axis(tris, order, axis=-1)
    y = py[tv]
    # rows whose centre c = j + 1/2 lies in [y0, y2)
    j_lo = np.maximum(np.ceil(y[:, 0] - 0.5), 0).astype(np.int64)
    j_hi = np.minimum(np.ceil(y[:, 2] - 0.5), H).astype(np.int64)     # exclusive
    nrows = np.maximum(j_hi - j_lo, 0)
    tri = np.repeat(np.arange(len(tv)), nrows)
    row = j_lo[tri] + (np.arange(tri.size) - np.repeat(np.cumsum(nrows) - nrows, nrows))
    c = row + 0.5
    v0, v1, v2 = tv[tri, 0], tv[tri, 1], tv[tri, 2]
    upper = c < py[v1]
    sa, sb = np.where(upper, v0, v1), np.where(upper, v1, v2)

    def cross(a, b):
        s = (c - py[a]) / (py[b] - py[a])
        return s, px[a] + s * (px[b] - px[a]), (1 - s) * iz[a] + s * iz[b]

    s_long, x_long, z_long = cross(v0, v2)
    s_short, x_short, z_short = cross(sa, sb)
    long_left = x_long <= x_short
    xl = np.where(long_left, x_long, x_short)
    xr = np.where(long_left, x_short, x_long)
    zl = np.where(long_left, z_long, z_short)
    zr = np.where(long_left, z_short, z_long)
    left = Edge(np.where(long_left, v0, sa), np.where(long_left, v2, sb),
                np.where(long_left, s_long, s_short))
    right = Edge(np.where(long_left, sa, v0), np.where(long_left, sb, v2),
                 np.where(long_left, s_short, s_long))
    i0 = np.maximum(np.ceil(xl - 0.5), 0).astype(np.int64)
    i1 = np.minimum(np.ceil(xr - 0.5), W).astype(np.int64) - 1
    keep = (i1 >= i0) & (xr > xl)
    sel = lambda a: a[keep]
    tri, row, xl, xr, zl, zr, i0, i1 = map(sel, (tri, row, xl, xr, zl, zr, i0, i1))
    left = Edge(*(sel(a) for a in (left.a, left.b, left.s)))
    right = Edge(*(sel(a) for a in (right.a, right.b, right.s)))
    width = xr - xl
    t0 = (i0 + 0.5 - xl) / width
    t1 = (i1 + 0.5 - xl) / width
    npx = i1 - i0 + 1
    span = np.repeat(np.arange(tri.size), npx)
    n = np.arange(span.size) - np.repeat(np.cumsum(npx) - npx, npx)
    col = i0[span] + n
    tp = (col + 0.5 - xl[span]) / width[span]
    invz = (1 - tp) * zl[span] + tp * zr[span]
    return Spans(W, H, tid_all[tri], row, xl, xr, left, right, i0, i1, t0, t1,
                 span, n, row[span] * W + col, invz)


def visible(spans: Spans):
    """The z-buffer: per covered pixel, the nearest span. Returns (flat pixel, pixel index).

    ``pixel index`` points into the per-pixel arrays of ``spans``; ties in depth go to the
    lower pixel index, so the result is deterministic.
    """
    order = np.lexsort((np.arange(spans.pixel_flat.size), -spans.pixel_invz, spans.pixel_flat))
    flat = spans.pixel_flat[order]
    first = np.ones(flat.size, bool)
    first[1:] = flat[1:] != flat[:-1]
    return flat[first], order[first]
