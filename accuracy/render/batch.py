"""Shading many spans of different lengths with few compilations.

``accuracy.shade_terms`` takes one k per scanline and compiles once per (configuration,
batch shape, max k). Spans are therefore grouped into buckets by length (k <= 8, 64,
512, 4096: powers of 8, so a span computes at most 8x the samples it needs, usually far
fewer) and each bucket is cut into chunks of a fixed number of rows. The last row of
every chunk is a pin span of k = the bucket's size, so the compiled shape is always
(rows, bucket + 1), and the jit cache holds one entry per bucket.
"""

from __future__ import annotations

import numpy as np

from .. import shade_terms

BUCKETS = (8, 64, 512, 4096)
SAMPLES_PER_CHUNK = 1 << 17


def bucket_of(k) -> np.ndarray:
    """Index into BUCKETS of the smallest bucket holding each k."""
    k = np.asarray(k)
    if (k > BUCKETS[-1]).any():
        raise ValueError(f"k: spans longer than {BUCKETS[-1]} samples are not supported")
    return np.searchsorted(np.asarray(BUCKETS), k, side="left")


def rows_for(steps: int) -> int:
    """Rows per chunk for a bucket: about SAMPLES_PER_CHUNK samples, a power of 2 in [64, 8192]."""
    r = 1 << int(np.floor(np.log2(max(SAMPLES_PER_CHUNK // (steps + 1), 1))))
    return int(min(8192, max(64, r)))


def offsets(k) -> np.ndarray:
    """Start of each span's samples in the flat output (spans in order, k+1 samples each)."""
    n = np.asarray(k, np.int64) + 1
    return np.cumsum(n) - n


def shade_spans(method, na, nb, k, *, light, view=None, shininess=None, **kw):
    """Diffuse and (with ``view``) specular samples of every span, flattened.

    na, nb (S, 3), k (S,) int >= 1; light and view (3,) or (S, 3); ``kw`` goes to
    ``accuracy.shade_terms`` (dtype, backend, setup, eps, fallback, normalize). Returns
    (diffuse, specular or None), each of length sum(k + 1) in the studied dtype, span s
    occupying ``offsets(k)[s] : offsets(k)[s] + k[s] + 1``.
    """
    na, nb = np.asarray(na, np.float64), np.asarray(nb, np.float64)
    k = np.asarray(k, np.int64)
    S = k.size
    light = np.broadcast_to(np.asarray(light, np.float64), (S, 3))
    view = None if view is None else np.broadcast_to(np.asarray(view, np.float64), (S, 3))
    starts = offsets(k)
    total = int(k.sum() + S)
    diffuse = specular = None
    which = bucket_of(k)
    for b, steps in enumerate(BUCKETS):
        idx = np.flatnonzero(which == b)
        if idx.size == 0:
            continue
        rows = rows_for(steps)
        per = rows - 1
        for lo in range(0, idx.size, per):
            part = idx[lo:lo + per]
            pad = rows - part.size
            sel = np.concatenate([part, np.full(pad, part[0])])
            kk = np.concatenate([k[part], np.full(pad, steps)])
            args = dict(kw)
            if view is not None:
                args.update(view=view[sel], shininess=shininess)
            d, s = shade_terms(method, na[sel], nb[sel], light[sel], kk, **args)
            if diffuse is None:
                diffuse = np.zeros(total, d.dtype)
                specular = np.zeros(total, d.dtype) if s is not None else None
            # scatter span rows back to the flat layout
            m = np.arange(steps + 1)
            valid = m[None, :] <= k[part][:, None]
            dest = (starts[part][:, None] + m[None, :])[valid]
            diffuse[dest] = d[: part.size][valid]
            if s is not None:
                specular[dest] = s[: part.size][valid]
    return diffuse, specular
