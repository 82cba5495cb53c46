"""The analysis's arithmetic: ``ops``, an array namespace and a backend over ``Ball``s.

They stand in for ``accuracy.ops.ArrayOps``, ``numpy`` and ``accuracy.backends``' numpy
backend, so that the pipeline's own code - ``shading.compute``, the setups of
``accuracy.setup``, every method's kernel - runs unchanged on balls and gives, for every
intermediate value, a bound on its rounding error under the model of ``ball.Model``.
"""

from __future__ import annotations

from fractions import Fraction
from types import SimpleNamespace

import numpy as np

from ..backends import Backend
from . import affine
from . import ball as B
from . import radii
from .ball import Ball, Cond


class BallOps:
    """``accuracy.ops`` for balls of one rounding model."""

    def __init__(self, model: B.Model):
        self.model = model
        self.xp = namespace(model)
        self.sqrt, self.acos, self.atan2 = B.sqrt, B.acos, B.atan2
        self.cos, self.sin, self.abs = B.cos, B.sin, abs
        self.maximum, self.minimum, self.where = B.maximum, B.minimum, B.where

    def const(self, x) -> Ball:
        """A constant of the code, rounded once to the format (as numpy and XLA take a Python
        float beside an array of the format): exact value x, centre float(x)."""
        exact = Fraction(x)
        m = float(exact)
        rounded = float(np.asarray(m).astype(B._np_dtype(self.model.dtype)))
        e = abs(float(Fraction(m) - exact))
        r = abs(float(Fraction(rounded) - exact))
        if self.model.only is not None and not self.model.only.counts("const"):
            r = e = 0.0                      # its own error left out (attribution)
        return Ball(m, r * radii.UP, e * radii.UP, self.model)

    def pi(self) -> Ball:
        import math

        # math.pi is pi rounded to float64: within 1.3e-16 of pi
        rounded = float(np.asarray(math.pi).astype(B._np_dtype(self.model.dtype)))
        if self.model.only is not None and not self.model.only.counts("const"):
            return Ball.exact(math.pi, self.model)       # attribution: left out
        return Ball(math.pi, abs(rounded - math.pi) + 2e-16, 2e-16, self.model)

    def unit_components(self, v, of=None):
        """Components of a unit vector: |exact| <= 1, |computed| <= 1 + 4u (a division by a
        norm computed in a few roundings); the balls are cut there (``ball.clamp_magnitude``).
        ``of = (x, s)``: v is where(s > 0, x / s, 0) with s = sqrt(dot3(x, x)) as the code
        computes them, and the norm-wise bound of ``ball.unit_quotient`` cuts them too."""
        v = B.clamp_magnitude(v, 1 + 4 * self.model.u + self.model.tiny)
        if of is not None:
            g3 = 3 * self.model.u / (1 - 3 * self.model.u)
            v = B.unit_quotient(v, of[0], of[1], g3)
        return v

    def shared(self, x, numpy_only=False):
        """A value used along several paths (the norm a vector is divided by, c, theta,
        Phong's N(t)): the unsigned rest of its computed deviation becomes a symbol of
        ``accuracy.analysis.affine`` (``affine.symbol``), which every use shares with its
        sign (where the model carries them: ``Model.affine``). ``numpy_only``: a value that
        only numpy's arithmetic is known to compute once for all its uses; under jax it
        stays a plain ball. Phong's N(t) is one: under jax, with the specular channel, the
        symbols gave a bound the measured error exceeded (1.71x; the bounds sweep's specular
        block, near pi at a highlight), where the plain balls hold; XLA fuses N(t) into
        several consumers and rewrites L.N / |N| as L.N * rsqrt(|N|^2), so its uses need not
        see one rounding of it. A square root shared under jax (the input norms of
        ``shading.normalize``) must have its division as its only use: XLA divides by rsqrt
        of its argument there and the symbol stands for the unrounded root its ball holds."""
        if numpy_only and self.model.backend == "jax":
            return x
        return affine.symbol(x) if isinstance(x, Ball) and self.model.affine else x

    def _unsupported(self, *a, **k):
        raise ValueError("setup: a table lookup (table:N) is not analysed yet; use acos, atan2, "
                         "maclaurin:N, maclaurin-half:N or halving:N")

    floor = to_int = clip_int = lookup = _unsupported


def _asarray(x, *a, **k):
    return x if isinstance(x, (Ball, Cond)) else B.xp_of(x).asarray(x, *a, **k)


def floor(x):
    """floor of a ball (a table index, ``accuracy.methods._table``): exact, monotone, so every
    computed and exact value's floor lies between the floors of the interval's end points
    (taken one float64 step outward, past the end points' own rounding)."""
    if not isinstance(x, Ball):
        return B.xp_of(x).floor(x)
    m, r, e = x._full()
    xp = B.xp_of(m, r, e)
    c = xp.floor(m)
    lo_r = xp.floor(xp.nextafter(m - r, -np.inf))
    hi_r = xp.floor(xp.nextafter(m + r, np.inf))
    lo_e = xp.floor(xp.nextafter(m - e, -np.inf))
    hi_e = xp.floor(xp.nextafter(m + e, np.inf))
    return Ball(c, xp.maximum(c - lo_r, hi_r - c), xp.maximum(c - lo_e, hi_e - c), x.model)


def lookup_exact(values, index, size=None):
    """values[i] for a table of exact constants (Fractions), i an integer-valued ball clipped
    to the table: the computed value is the entry rounded to the format at any index the
    ball admits, the exact value the exact entry at any index its exact radius admits; the
    result is their hull (wide balls: the table's whole range)."""
    model = index.model
    exact = np.array([float(v) for v in values], np.float64)           # within 2^-53 relative
    comp = exact.astype(B._np_dtype(model.dtype)).astype(np.float64)
    n = len(exact)
    m, r, e = index._full()
    xp = B.xp_of(m, r, e)
    traced = xp is not np
    slack_e = 2.0 ** -52 * np.abs(exact).max(initial=0.0)
    if traced:
        comp, exact = xp.asarray(comp), xp.asarray(exact)
    clip = lambda v: xp.clip(v, 0, n - 1).astype(np.int64)   # noqa: E731
    centre = comp[clip(xp.rint(m))]

    def spread(table, rad, slack):
        lo = clip(xp.ceil(xp.nextafter(m - rad, -np.inf)))
        hi = clip(xp.floor(xp.nextafter(m + rad, np.inf)))
        width = hi - lo
        out = xp.abs(table[lo] - centre)
        wide = width > 64
        if traced:             # a NaN index (numpy would refuse it) reads as 0 in XLA: no bound
            wide = wide | ~xp.isfinite(m - rad) | ~xp.isfinite(m + rad)
        # traced, the widths are unknown while the program is built: all 64 offsets
        reach = 64 if traced else int(min(width.max(initial=0), 64))
        for d in range(1, reach + 1):
            out = xp.maximum(out, xp.where(d <= width, xp.abs(table[xp.minimum(lo + d, n - 1)] - centre), 0.0))
        if traced or wide.any():
            out = xp.where(wide, xp.maximum(xp.abs(table.max() - centre), xp.abs(table.min() - centre)), out)
        return out + slack
    r_out = spread(comp, r, 0.0)
    e_out = spread(exact, e, slack_e)
    return Ball(centre, radii._up(r_out), radii._up(e_out), model)


def namespace(model: B.Model):
    """The array functions the pipeline's code calls, for balls (plain arrays pass through)."""
    return SimpleNamespace(
        stack=B.stack, concatenate=B.concatenate, moveaxis=B.moveaxis, broadcast_to=B.broadcast_to,
        ones_like=B.ones_like, zeros_like=B.zeros_like, asarray=_asarray, arange=np.arange,
        sqrt=B.sqrt, cos=B.cos, sin=B.sin, arccos=B.acos, arctan2=B.atan2, maximum=B.maximum,
        minimum=B.minimum, where=B.where, abs=abs, floor=floor, lookup_exact=lookup_exact)


def _recur(step, init, length):
    """``carry, y = step(carry)`` ``length`` times, the ys stacked on a new axis 0; the
    deviation is carried in a norm the step preserves (``accuracy.analysis.recur``)."""
    from .recur import recur

    outs = recur(step, init, length)
    if isinstance(outs, Ball):       # traced (the compiled analysis): already one stacked ball
        return outs
    if not outs:               # no step (k = 1 of a two-term recurrence): an empty axis
        first = init[0]
        return Ball.exact(np.zeros((0,) + first.shape), first.model)
    return B.stack(outs)


def _ratio(model):
    def ratio(num, den, fmt):
        """num / den rounded once to the format (n / k of the kernels, theta / k of the setups)."""
        xp = B.xp_of(num, den)
        if isinstance(num, Ball):
            return num / Ball.exact(xp.asarray(den, np.float64), model)
        if model.quotient_slack[0] and not (np.ndim(num) == 0 and num == 1):
            # under jax n / k[:, None] is n * (1 / k) (XLA's rewrite, ``Model.quotient_slack``)
            return Ball.exact(xp.asarray(num, np.float64), model) / Ball.exact(xp.asarray(den, np.float64), model)
        # the centre in the centres' type (its own rounding is u_c, which _round adds)
        q = xp.asarray(num, model.centre) / xp.asarray(den, model.centre)
        return Ball.exact(q, model)._round(q, xp.zeros(q.shape), xp.zeros(q.shape), kind="div")
    return ratio


def backend(model: B.Model) -> Backend:
    """The kernels' backend on balls: a Python loop for ``recur``, no native kernels."""
    return Backend("ball", namespace(model), _recur, _ratio(model), shared=BallOps(model).shared)
