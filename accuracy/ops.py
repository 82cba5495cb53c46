"""Elementary functions over three arithmetics, so that one formula serves all three.

The per-scanline setup (``accuracy.setup``) is written once against this interface and
runs on numpy arrays (rounded per operation), on JAX arrays (traced by XLA), and on
mpmath numbers in a private context (the exact value, for ``accuracy.truth``).
Constants are given exactly (ints or ``fractions.Fraction``); ``const`` turns them into
a Python float for the array arithmetics (rounded to the format at first use, as a
weakly typed scalar) and into an mpf at the context's precision for mpmath.
"""

from __future__ import annotations

from fractions import Fraction


class ArrayOps:
    """numpy or jax.numpy; arrays keep their (studied) dtype through every operation."""

    def __init__(self, xp):
        self.xp = xp
        self.sqrt = xp.sqrt
        self.acos = xp.arccos
        self.asin = xp.arcsin
        self.atan2 = xp.arctan2
        self.cos = xp.cos
        self.sin = xp.sin
        self.abs = xp.abs
        self.maximum = xp.maximum
        self.minimum = xp.minimum
        self.where = xp.where
        self.floor = xp.floor

    @staticmethod
    def const(x) -> float:
        return float(x)

    @staticmethod
    def unit_components(v, of=None):
        """The components of a unit vector, as computed (the rounding-error analysis's
        arithmetic, ``accuracy.analysis``, uses the fact |v_i| <= 1 here, and with
        ``of = (x, s)`` that v is x / s for s the computed |x|)."""
        return v

    @staticmethod
    def shared(x, numpy_only=False):
        """A value computed once and used along several paths (the norm a vector is divided
        by, c = Na . Nb, theta): the rounding-error analysis carries its error as a signed
        symbol (``accuracy.analysis.affine``; ``numpy_only``: under numpy's arithmetic only,
        ``BallOps.shared``); the value itself, here."""
        return x

    def to_int(self, x):
        """Truncate a non-negative float array to int32 (an index)."""
        return x.astype(self.xp.int32)

    def clip_int(self, i, lo: int, hi: int):
        return self.xp.clip(i, lo, hi)

    def lookup(self, values, i, like):
        """values[i] for a table of exact constants, each rounded once to like's dtype."""
        import numpy as np

        table = np.asarray([float(v) for v in values], dtype=np.float64).astype(like.dtype)
        return self.xp.take(self.xp.asarray(table), i)

    def pi(self) -> float:
        import math

        return math.pi


class MpOps:
    """A private mpmath context (never the global ``mp``): scalars, not arrays."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.sqrt = ctx.sqrt
        self.acos = ctx.acos
        self.asin = ctx.asin
        self.atan2 = ctx.atan2
        self.cos = ctx.cos
        self.sin = ctx.sin
        self.abs = abs

    def maximum(self, a, b):
        return a if a >= b else b

    def minimum(self, a, b):
        return a if a <= b else b

    @staticmethod
    def where(cond, a, b):
        return a if cond else b

    def floor(self, x):
        return self.ctx.floor(x)

    @staticmethod
    def to_int(x) -> int:
        return int(x)

    @staticmethod
    def clip_int(i, lo: int, hi: int) -> int:
        return min(max(int(i), lo), hi)

    def lookup(self, values, i, like=None):
        """values[i], the exact table entry at the context's precision."""
        return self.const(values[int(i)])

    @staticmethod
    def unit_components(v, of=None):
        return v

    @staticmethod
    def shared(x, numpy_only=False):
        return x

    def const(self, x):
        if isinstance(x, Fraction):
            return self.ctx.mpf(x.numerator) / x.denominator
        return self.ctx.mpf(x)

    def pi(self):
        return +self.ctx.pi


def dot3(a, b):
    """a . b over the last axis of length 3, summed left to right (no reduction op). An
    operand that knows more about its dot products than its components do (the rounding-error
    analysis's ball of a unit vector, ``accuracy.analysis.ball.UnitBall``) tightens the result."""
    out = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]
    for x, y in ((b, a), (a, b)):
        tighten = getattr(x, "tighten_dot", None)
        if tighten is not None:
            return tighten(y, out)
    return out
