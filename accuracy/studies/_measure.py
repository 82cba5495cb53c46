"""Error measures that tolerate non-finite results (a drifting recurrence can overflow).

``accuracy.metrics`` refuses NaN and infinity, rightly for a single comparison; a sweep
must record them instead: a non-finite sample counts as an infinite error.
"""

from __future__ import annotations

import numpy as np

from .. import metrics, truth
from ..dtypes import resolve as resolve_dtype


def abs_err(x, t) -> np.ndarray:
    x = np.asarray(x).astype(np.float64)
    e = np.abs(x - np.asarray(t, np.float64))
    return np.where(np.isfinite(x), e, np.inf)


def ulp_err(x, t, dtype) -> np.ndarray:
    fmt = resolve_dtype(dtype)
    x = np.asarray(x).astype(np.float64)
    ok = np.isfinite(x)
    xs = np.where(ok, x, 0.0).astype(fmt.np_dtype)
    d = np.abs(metrics.ordinal(xs, fmt) - metrics.ordinal(np.asarray(t, np.float64), fmt)).astype(np.float64)
    return np.where(ok, d, np.inf)


def per_scanline(x, t, dtype) -> dict:
    """{metric: (S,) array}: max and RMS absolute error, max and RMS ULPs, per scanline."""
    e = abs_err(x, t)
    u = ulp_err(x, t, dtype)
    with np.errstate(over="ignore", invalid="ignore"):
        return {"max_abs": e.max(axis=-1), "rms_abs": np.sqrt((e ** 2).mean(axis=-1)),
                "max_ulps": u.max(axis=-1), "rms_ulps": np.sqrt((u ** 2).mean(axis=-1))}


def truth_prec(dtype) -> int:
    return truth.default_precision(resolve_dtype(dtype))
