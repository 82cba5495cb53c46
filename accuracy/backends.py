"""The two arithmetics a method runs in.

- ``numpy``: every operation is rounded to the studied format, one at a time (numpy
  evaluates float16 and bfloat16 ufuncs in float32 and rounds each result, which for
  + - * / and sqrt is the correctly rounded result, since 24 >= 2p + 2). This is the
  reference arithmetic of the project.
- ``jax``: the same code traced and compiled by XLA (``jax.jit``): on the CPU it
  contracts ``a*b + c`` into fused multiply-adds, widens bfloat16 (and float16 without
  AVX512-FP16) to float32 inside fused kernels, and may flush subnormals to zero
  (MATH.md sec. 3). Results name which arithmetic produced them.

A backend is a small namespace: its array module ``xp``, a ``recur`` that runs a
step function ``k`` times (a Python loop over vector operations, or ``lax.scan``), and
``ratio`` for the per-scanline parameter ``n / k`` rounded once to the format.
"""

from __future__ import annotations

import contextlib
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


def _jax_recur(step, init, length):
    from jax import lax

    _, ys = lax.scan(lambda c, _: step(c), init, xs=None, length=length)
    return ys


@dataclass(frozen=True)
class Backend:
    name: str
    xp: object
    recur: Callable
    exact_ratio: Callable   # (numerator, denominator, Format) -> quotient rounded once to Format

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


def jax_backend() -> Backend:
    import jax.numpy as jnp

    return Backend("jax", jnp, _jax_recur, _jax_ratio)


BACKENDS = ("jax", "numpy")


def resolve(name: str) -> Backend:
    if name == "numpy":
        return numpy_backend()
    if name == "jax":
        return jax_backend()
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
