"""Per-pixel operation counts, measured from the traced computation, not typed in.

A method's kernel is traced by JAX for one scanline at two lengths k1 < k2; every
primitive in the jaxpr is counted with the number of elements it produces (the body of
a ``lax.scan`` counted ``length`` times, nested jaxprs recursed into). The per-pixel
cost is the marginal count (count(k2) - count(k1)) / (k2 - k1): what one more pixel
costs, with the per-scanline setup cancelled out.
"""

from __future__ import annotations

from collections import Counter
from functools import lru_cache

import numpy as np

CATEGORIES = {
    "mul": {"mul", "integer_pow", "square"},
    "add": {"add", "sub", "neg", "add_any"},
    "div": {"div", "rem"},
    "sqrt": {"sqrt", "rsqrt", "cbrt"},
    "trig": {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "log", "pow",
             "sinh", "cosh", "tanh", "exp2", "log1p", "expm1"},
}
COLUMNS = tuple(CATEGORIES)


def _size(aval) -> int:
    return int(np.prod(getattr(aval, "shape", ()), dtype=np.int64))


def _is_float(aval) -> bool:
    dtype = getattr(aval, "dtype", None)
    return dtype is not None and np.issubdtype(np.dtype(dtype), np.floating) or str(dtype) == "bfloat16"


def count_jaxpr(jaxpr) -> Counter:
    """Element-weighted primitive counts of a (closed) jaxpr, by primitive name."""
    counts: Counter = Counter()
    inner = getattr(jaxpr, "jaxpr", jaxpr)
    for eqn in inner.eqns:
        name = eqn.primitive.name
        if name == "scan":
            body = count_jaxpr(eqn.params["jaxpr"])
            for key, v in body.items():
                counts[key] += v * int(eqn.params["length"])
            continue
        if name == "while":
            raise ValueError("opcount: a while loop has no static trip count; use lax.scan or a "
                             "fori_loop with static bounds")
        subs = [p for p in eqn.params.values() if hasattr(p, "eqns") or hasattr(p, "jaxpr")]
        if subs:
            for sub in subs:
                counts.update(count_jaxpr(sub))
            continue
        # floating-point work only: index arithmetic of loops and slices is not a pixel's cost
        counts[name] += sum(_size(v.aval) for v in eqn.outvars if _is_float(v.aval))
    return counts


def categorize(counts: Counter) -> dict:
    return {cat: sum(counts.get(p, 0) for p in prims) for cat, prims in CATEGORIES.items()}


def _trace(method, steps: int, dtype: str):
    import jax
    import jax.numpy as jnp

    from . import backends
    from .dtypes import resolve as resolve_dtype
    from .methods import resolve

    m = resolve(method)
    fmt = resolve_dtype(dtype)
    shapes = {"wa": (1, 1), "wt": (1, 1), "wb": (1, 1), "w": (1, 1, 3), "na": (1, 3), "nb": (1, 3),
              "k": (1,), "theta": (1,), "phi": (1,), "cos_phi": (1,), "sin_phi": (1,), "sin_half_phi": (1,)}
    args = [jax.ShapeDtypeStruct(shapes[f], jnp.int32 if f == "k" else fmt.np_dtype) for f in m.inputs]
    bk = backends.jax_backend()
    with backends.precision_scope(fmt):
        return jax.make_jaxpr(lambda *a: m.kernel(*a, steps, bk=bk, fmt=fmt))(*args)


@lru_cache(maxsize=None)
def per_pixel(method: str, dtype: str = "float32", k1: int = 256, k2: int = 512) -> dict:
    """Marginal operations per pixel of ``method``'s kernel: {mul, add, div, sqrt, trig}."""
    c1 = categorize(count_jaxpr(_trace(method, k1, dtype)))
    c2 = categorize(count_jaxpr(_trace(method, k2, dtype)))
    return {cat: round((c2[cat] - c1[cat]) / (k2 - k1), 2) for cat in COLUMNS}
