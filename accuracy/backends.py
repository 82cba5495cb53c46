"""The two arithmetics a method runs in.

- ``numpy``: every operation is rounded to the studied format, one at a time (numpy
  evaluates float16 and bfloat16 ufuncs in float32 and rounds each result, which for
  + - * / and sqrt is the correctly rounded result, since 24 >= 2p + 2). This is the
  reference arithmetic of the project.
- ``jax``: the same code traced and compiled by XLA (``jax.jit``): on the CPU it
  contracts ``a*b + c`` into fused multiply-adds in float32 and float64, computes
  bfloat16 one operation at a time in float32 and rounds each result back (no fused
  multiply-adds: Gouraud and Phong in bfloat16 equal the numpy backend bitwise, only its
  transcendental functions differ; tests/test_native.py), computes float16 natively
  where the CPU has AVX512-FP16 (in float32 elsewhere), and may flush subnormals to zero
  (paper/math.md sec. 4). Results name which arithmetic produced them.

A backend is a small namespace: its array module ``xp``, a ``recur`` that runs a
step function ``k`` times (a Python loop over vector operations, or ``lax.scan``),
``ratio`` for the per-scanline parameter ``n / k`` rounded once to the format, and
``native(name, params, steps)``: the whole recurrence as one native kernel
(``accuracy.native``, jax only, the same values as ``recur`` bitwise), or None where
there is none and the method runs its step function through ``recur``.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .dtypes import Format


def _np_recur(step, init, length):
    """Run ``carry, y = step(carry)`` ``length`` times; stack the ys on a new axis 0."""
    carry, outs = init, []
    for _ in range(length):
        carry, y = step(carry)
        outs.append(y)
    if not outs:
        return np.zeros((0,) + np.shape(init[0]), dtype=np.asarray(init[0]).dtype)
    return np.stack(outs)


def _jax_scan_recur(step, init, length):
    """The plain form: ``lax.scan`` stacking the ys on axis 0 (kept as the reference)."""
    from jax import lax

    _, ys = lax.scan(lambda c, _: step(c), init, xs=None, length=length)
    return ys


TILE = 16   # steps per tile: 16 float32 = one 64-byte cache line per scanline


def _jax_recur(step, init, length, tile=TILE):
    """The same recurrence, one step at a time, written in tiles along the last axis.

    A scan stacks the ys as (length, ..., S); the pipeline wants samples contiguous
    (..., S, length), and on the CPU XLA's transpose of the whole output cost more than
    the recurrence itself (experiments/bench_layout.py). Here an inner loop of ``tile`` steps
    fills a small (tile, C*S) block, which is transposed while in cache and written into a
    (C*S, length) buffer; the result is returned as a transposed view, which XLA folds
    into the caller's ``moveaxis`` (``assemble``). Each step is the method's own step
    function, unrolled never: XLA's fused multiply-adds, and so every rounding, are
    those of the scan form (tests/test_bench.py checks bitwise equality).
    """
    import jax
    import jax.numpy as jnp
    from jax import lax

    if length < 2:
        # XLA inlines a one-step loop into its neighbours (different fused multiply-adds);
        # the scan form does the same, so the one-step case is left to it
        return _jax_scan_recur(step, init, length)
    y = jax.eval_shape(lambda c: step(c)[1], init)
    size = math.prod(y.shape)
    # whole tiles only, the last one run past ``length`` and cut off: a shorter loop
    # would be simplified away by XLA and fused with its neighbours, which moves the
    # fused multiply-adds and so changes the rounding
    n_tiles = -(-length // tile)

    def block(m, state):
        def inner(j, s):
            c, t = s
            c, v = step(c)
            return c, lax.dynamic_update_index_in_dim(t, v.reshape(size), j, 0)

        carry, buf = state
        carry, t = lax.fori_loop(0, tile, inner, (carry, jnp.zeros((tile, size), y.dtype)))
        return carry, lax.dynamic_update_slice_in_dim(buf, t.T, m * tile, axis=1)

    # flat (size, n) buffer: with the channel axis kept, XLA did not fold the transposes
    # and copied the whole output twice
    buf = jnp.zeros((size, n_tiles * tile), y.dtype)
    _, buf = lax.fori_loop(0, n_tiles, block, (init, buf))
    return buf[:, :length].T.reshape((length,) + y.shape)


def _no_native(name, params, steps):
    return None


def _value(x, numpy_only=False):
    """``Backend.shared`` of the array backends: the value itself (``numpy_only``: see
    ``accuracy.analysis.arith.BallOps.shared``)."""
    return x


def _jax_native(name, params, steps):
    from . import native

    return native.call(name, params, steps)


@dataclass(frozen=True)
class Backend:
    name: str
    xp: object
    recur: Callable
    rounded_ratio: Callable   # (numerator, denominator, Format) -> quotient rounded once to Format
    native: Callable = _no_native
    # a value a kernel uses along several paths (Phong's N(t), in its dot product and its
    # norm): the rounding-error analysis carries its error as a signed symbol
    # (``accuracy.analysis.affine``); the value itself in the array arithmetics
    shared: Callable = _value

    def cast(self, x, fmt: Format):
        return self.xp.asarray(x).astype(fmt.np_dtype)


def _np_ratio(num, den, fmt):
    # one division, carried out in float64 and rounded once to the format
    return (np.asarray(num, np.float64) / np.asarray(den, np.float64)).astype(fmt.np_dtype)


def _jax_ratio(num, den, fmt):
    import jax.numpy as jnp

    wide = jnp.float64 if fmt.precision > 24 else jnp.float32
    return (jnp.asarray(num).astype(wide) / jnp.asarray(den).astype(wide)).astype(fmt.np_dtype)


def numpy_backend() -> Backend:
    return Backend("numpy", np, _np_recur, _np_ratio)


def jax_backend(native: bool = False) -> Backend:
    """The jax backend; ``native=True`` lets the recurrences run as native kernels."""
    import jax.numpy as jnp

    return Backend("jax", jnp, _jax_recur, _jax_ratio, _jax_native if native else _no_native)


BACKENDS = ("jax", "numpy")


def resolve(name: str, native: bool | None = None) -> Backend:
    """The backend ``name``; for jax, native kernels unless ``native`` is False (None:
    as the environment says, ``accuracy.native.wanted``)."""
    if name == "numpy":
        return numpy_backend()
    if name == "jax":
        if native is None:
            from . import native as native_mod

            native = native_mod.wanted()
        return jax_backend(native)
    raise ValueError(f"backend: unknown backend {name!r}; valid: {', '.join(BACKENDS)}")


def precision_scope(fmt: Format):
    """Enable float64 in JAX for the duration of a float64 computation only.

    The library never sets global JAX state: ``jax.enable_x64`` is used as a context
    manager around tracing and execution, and only where the format needs it.
    """
    if fmt.precision > 24:
        import jax

        return jax.enable_x64(True)
    return contextlib.nullcontext()
