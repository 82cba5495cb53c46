"""Exact per-scanline angles on the rounded inputs, for setup errors (mpmath, private context)."""

from __future__ import annotations

import numpy as np

from ..dtypes import resolve as resolve_dtype
from ..truth import context


def exact_angles(na, nb, k, dtype, prec):
    """(theta, cos(theta/k), sin(theta/k)) as float64 arrays, exactly from the inputs
    rounded to ``dtype`` and normalized exactly; theta = atan2(|a x b|, a . b)."""
    fmt = resolve_dtype(dtype)
    ctx = context(prec)
    a64 = np.asarray(na, np.float64).astype(fmt.np_dtype).astype(np.float64)
    b64 = np.asarray(nb, np.float64).astype(fmt.np_dtype).astype(np.float64)
    out = np.zeros((3, len(a64)))
    for i in range(len(a64)):
        a = [ctx.mpf(float(x)) for x in a64[i]]
        b = [ctx.mpf(float(x)) for x in b64[i]]
        ra = ctx.sqrt(sum(x * x for x in a))
        rb = ctx.sqrt(sum(x * x for x in b))
        a = [x / ra for x in a]
        b = [x / rb for x in b]
        d = sum(x * y for x, y in zip(a, b))
        cx = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
        th = ctx.atan2(ctx.sqrt(sum(x * x for x in cx)), d)
        c, s = ctx.cos_sin(th / k)
        out[:, i] = float(th), float(c), float(s)
    return out[0], out[1], out[2]
