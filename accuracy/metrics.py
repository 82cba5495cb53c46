"""Error measures between computed intensities and ground truth.

- ``abs_error``  |x - T|
- ``rel_error``  |x - T| / |T|  (inf where T = 0 and x != 0)
- ``ulps``       the number of floats of the studied format between x and T rounded to
                 that format (FPBench / Herbie's definition: the distance of their
                 ordinals, with -0 = +0)
- ``bits``       log2(1 + ulps), Herbie's bits of error
- ``display_changes``  whether the 8-bit display value round(255 clamp(x, 0, 1)) differs
"""

from __future__ import annotations

import numpy as np

from .dtypes import resolve as resolve_dtype


def _wide(x):
    """float64 view of any input: a studied format, float64, or mpmath numbers."""
    return np.asarray(x).astype(np.float64)


def _finite(name, a):
    if not np.isfinite(a).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return a


def abs_error(x, truth) -> np.ndarray:
    return np.abs(_finite("x", _wide(x)) - _finite("truth", _wide(truth)))


def rel_error(x, truth) -> np.ndarray:
    t = _finite("truth", _wide(truth))
    err = np.abs(_finite("x", _wide(x)) - t)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(err == 0, 0.0, err / np.abs(t))


def ordinal(x, dtype) -> np.ndarray:
    """Map floats of a format to integers in order, consecutive floats to consecutive ints."""
    fmt = resolve_dtype(dtype)
    a = np.asarray(x).astype(fmt.np_dtype)
    bits = a.view(fmt.uint).astype(np.uint64)
    sign = bits >> np.uint64(fmt.bits - 1)
    mag = (bits & np.uint64((1 << (fmt.bits - 1)) - 1)).astype(np.int64)
    return np.where(sign == 1, -mag, mag)


def ulps(x, truth, dtype) -> np.ndarray:
    """Floats of ``dtype`` between x (in that format) and the truth rounded to it."""
    fmt = resolve_dtype(dtype)
    xa = np.asarray(x)
    _finite("x", _wide(xa))
    t = _finite("truth", _wide(truth))
    return np.abs(ordinal(xa.astype(fmt.np_dtype), fmt) - ordinal(t, fmt))


def bits(x, truth, dtype) -> np.ndarray:
    return np.log2(1.0 + ulps(x, truth, dtype).astype(np.float64))


def display_level(x, levels: int = 255) -> np.ndarray:
    return np.rint(np.clip(_wide(x), 0.0, 1.0) * levels).astype(np.int64)


def display_changes(x, truth, levels: int = 255) -> np.ndarray:
    return display_level(x, levels) != display_level(truth, levels)


def summary(x, truth, dtype) -> dict:
    """Max and RMS absolute error, max ULPs and bits, share of changed 8-bit values."""
    e = abs_error(x, truth)
    u = ulps(x, truth, dtype)
    return {"max_abs": float(e.max()), "rms_abs": float(np.sqrt((e ** 2).mean())),
            "max_ulps": int(u.max()), "max_bits": float(np.log2(1.0 + u.max())),
            "display_changed": float(display_changes(x, truth).mean())}
