"""Calling a function as the pipeline calls it (numpy ufunc, jax.jit), and its exact value in mpmath."""

from __future__ import annotations

import functools

import numpy as np

from .. import truth
from ..dtypes import resolve as resolve_dtype
from ._declared import BACKENDS, FUNCTIONS, _CHUNK


@functools.lru_cache(maxsize=None)
def _jitted(module: str, ufunc: str):
    """jax.jit of ``jax.<module>.<ufunc>`` (``LibFunction.jax_module``)."""
    import jax
    import jax.numpy  # noqa: F401  (jax.numpy, jax.lax as attributes)

    return jax.jit(getattr(getattr(jax, module), ufunc))


def _padded_size(n: int) -> int:
    return _CHUNK if n > _CHUNK // 2 else max(1024, 1 << (n - 1).bit_length())


def _strided(a: np.ndarray) -> np.ndarray:
    buf = np.empty(2 * a.size, a.dtype)
    buf[::2] = a
    return buf[::2]


def evaluate(function: str, dtype, backend: str, args, layout: str | None = None) -> np.ndarray:
    """The library's result on arrays of the format, as the pipeline calls it."""
    f, fmt = FUNCTIONS[function], resolve_dtype(dtype)
    args = [np.ascontiguousarray(a, dtype=fmt.np_dtype) for a in args]
    if backend == "numpy":
        ufunc = getattr(np, f.ufunc)
        if (layout or "contiguous") == "strided":
            args = [_strided(a) for a in args]
        with np.errstate(all="ignore"):
            return np.asarray(ufunc(*args), fmt.np_dtype)
    if backend == "jax":
        from ..backends import precision_scope

        n = args[0].size
        size = _padded_size(n)
        out = np.empty(n, fmt.np_dtype)
        fn = _jitted(f.jax_module, f.ufunc)
        with precision_scope(fmt):
            for start in range(0, n, size):
                part = [a[start:start + size] for a in args]
                m = part[0].size
                if m < size:
                    part = [np.concatenate([p, np.full(size - m, p[0], fmt.np_dtype)]) for p in part]
                out[start:start + m] = np.asarray(fn(*part))[:m]
        return out
    raise ValueError(f"backend: unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")


# -- the exact value ----------------------------------------------------------------------

def _mp_function(ctx, function):
    if function == "atan2":
        def atan2(y, x, xneg):
            if y == 0:
                return +ctx.pi if (x < 0 or (x == 0 and xneg)) else ctx.mpf(0)
            return ctx.atan2(y, x)
        return atan2
    if function == "pow":
        def power(x, s, _):
            return ctx.mpf(0) if x == 0 else ctx.power(x, s)     # s > 0: 0^s = 0
        return power
    if function == "rsqrt":
        return lambda x: 1 / ctx.sqrt(x)             # x > 0: the domain has no zero
    return {"acos": ctx.acos, "cos": ctx.cos, "sin": ctx.sin, "sqrt": ctx.sqrt}[function]


def exact(function: str, dtype, args):
    """The exact value of the function at every argument: (m_hi, m_lo, ex) with
    f = (m_hi + m_lo) 2^ex, |m_hi| in [1/2, 1) (0 for a zero), to 2^-106 relative."""
    import mpmath

    fmt = resolve_dtype(dtype)
    ctx = mpmath.mp.clone()
    ctx.prec = truth.default_precision(fmt)
    fn = _mp_function(ctx, function)
    cols = [np.asarray(a, fmt.np_dtype).astype(np.float64) for a in args]
    n = cols[0].size
    hi, lo, ex = np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
    mpf, frexp = ctx.mpf, ctx.frexp
    if len(cols) == 2:
        ys, xs = cols[0].tolist(), cols[1].tolist()
        xneg = np.signbit(cols[1]).tolist()
        values = (fn(mpf(y), mpf(x), s) for y, x, s in zip(ys, xs, xneg))
    else:
        values = (fn(mpf(x)) for x in cols[0].tolist())
    for i, e in enumerate(values):
        if e == 0:
            continue
        m, k = frexp(e)
        h = float(m)
        hi[i], lo[i], ex[i] = h, float(m - h), k
    return hi, lo, ex
