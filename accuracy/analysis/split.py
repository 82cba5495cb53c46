"""A recurrence step's values with the carry's deviation split off (``accuracy.analysis.recur``).

Run on the carry's balls (centres m_n, radii w_n >= |delta_n|), a linear step's computed
value differs from its centre by

    x^ - m = lin + eps,   lin = (J delta)'s share: the deviation carried through the
                          step's operations with the constants at their centres, exactly

where eps holds everything else: every operation's rounding, the constants' own
deviations, the centres' roundings, the products of deviations. A ``Split`` carries, beside
the centre, bounds on both parts: ``sr`` and ``se`` with |lin| <= sr (computed value) and
<= se (exact value), ``rl`` and ``el`` with |eps| <= rl and <= el. The recurrence's norm
takes J delta from its own algebra and only eps from the step: so lin's bound never enters
it, and a step whose componentwise propagation |L| |J| is far above |L J| (an output
computed from the new carry; a sum with cancellation, 1 - a in Singleton's step) costs
nothing there. Each operation's rounding is still taken at the binade of the value's whole
ball, |m| + rl + sr (``Ball._round``'s ``slack``): a deviation that may carry a value across
a power of two is rounded at the larger binade.

The rules, for a carry value x and a constant c (a ``Ball``: no lin part):

    x + y:  lin = lin_x + lin_y;   eps = eps_x + eps_y (+ the rounding)
    x * c:  lin = m_c lin_x;       eps = m_c eps_x + m_x (c^ - m_c) + (x^ - m_x)(c^ - m_c)
            |eps| <= |m_c| rl_x + |m_x| r_c + (rl_x + sr_x) r_c (+ the rounding)

Anything else (a product of two carry values, a library function, a comparison) sees a
``Split`` as the ``Ball`` of its whole radii r = rl + sr, e = el + se, so its result, a
plain ``Ball``, is a bound of the whole deviation: sound, with nothing left to split.
"""

from __future__ import annotations

import numpy as np

from .ball import Ball, _is_pow2
from .radii import _up
from .rounding import xp_of


def _lin(x):
    """A bound on |lin| as computed: in numpy as it is (a few float64 roundings below the
    margins of its two uses, the binade's ``UP`` and ``recur``'s rounding up of the whole
    radius; a NaN, from inf * 0, reads there as inf), traced held at the compiled
    analysis's radii's floor (``radii._up_traced``)."""
    return x if xp_of(x) is np else _up(x)


class _Seen:
    """Whether an operation of the step read a value's whole radius (``Split.r``, ``.e``)."""

    def __init__(self):
        self.whole = False


class Split(Ball):
    """A value of one recurrence step: centre m; eps's radii rl, el; lin's radii sr, se."""

    def __init__(self, m, rl, el, sr, se, model, seen=None):   # noqa: D107 (no conversions)
        self.m, self.rl, self.el, self.sr, self.se, self.model = m, rl, el, sr, se, model
        self.seen = seen if seen is not None else _Seen()

    # what every other operation sees: the whole deviation. Such an operation's result is a
    # plain Ball, whose radius a later sum takes into eps while its lin part, a share of
    # J_c delta, is then missing from lin: the step's bound (``recur``) takes every value
    # whole once this has been read
    @property
    def r(self):
        self.seen.whole = True
        return self.rl + self.sr

    @property
    def e(self):
        self.seen.whole = True
        return self.el + self.se

    @property
    def shape(self):
        return np.broadcast_shapes(np.shape(self.m), np.shape(self.rl), np.shape(self.sr),
                                   np.shape(self.el), np.shape(self.se))

    @staticmethod
    def tracker():
        """A fresh record of whole-radius reads, for one step's carries."""
        return _Seen()

    @classmethod
    def carry(cls, m, w_r, w_e, model, seen=None):
        """A carry of the step: all of its deviation is lin (it is delta itself)."""
        xp = xp_of(m, w_r, w_e)
        zero = xp.zeros(np.shape(m))
        return cls(m, zero, zero, w_r, w_e, model, seen)

    def _rounded(self, ball: Ball, sr, se):
        return Split(ball.m, ball.r, ball.e, sr, se, self.model, self.seen)

    def _sum(self, o, sign):
        if isinstance(o, Split):
            orl, oel, osr, ose = o.rl, o.el, o.sr, o.se
        else:                                   # a constant: no lin part
            o = self._lift(o)
            orl, oel, osr, ose = o.r, o.e, 0.0, 0.0
        m = self.m + o.m if sign > 0 else self.m - o.m
        sr, se = _lin(self.sr + osr), _lin(self.se + ose)
        b = self._round(m, self.rl + orl, self.el + oel, kind="add", slack=sr)
        return self._rounded(b, sr, se)

    def __add__(self, other):
        return self._sum(other, +1)

    __radd__ = __add__

    def __sub__(self, other):
        return self._sum(other, -1)

    def __rsub__(self, other):
        return (-self)._sum(other, +1)

    def __neg__(self):
        return Split(-self.m, self.rl, self.el, self.sr, self.se, self.model, self.seen)

    def __mul__(self, other):
        if isinstance(other, Split):            # two carry values: not a linear step's
            return Ball.__mul__(self, other)
        c = self._lift(other)
        xp = xp_of(self.m, c.m)
        ax, ac = xp.abs(self.m), xp.abs(c.m)
        rl = ax * c.r + (ac + c.r) * self.rl + self.sr * c.r
        el = ax * c.e + (ac + c.e) * self.el + self.se * c.e
        sr, se = _lin(ac * self.sr), _lin(ac * self.se)
        exact = not isinstance(other, Ball) and _is_pow2(c.m)
        b = self._round(self.m * c.m, rl, el, rounded=not exact, kind="mul", slack=sr)
        return self._rounded(b, sr, se)

    __rmul__ = __mul__

    def __truediv__(self, other):
        return Ball.__truediv__(self._whole(), other)

    def _whole(self):
        return Ball(self.m, self.r, self.e, self.model)

    def __repr__(self):
        return f"Split(m={self.m!r}, rl={self.rl!r}, sr={self.sr!r})"


def parts(q):
    """(bound on |eps| computed, exact, whether lin was kept apart): a ``Split``'s rl and
    el; a plain ``Ball``'s whole radii, which bound eps + lin together."""
    if isinstance(q, Split):
        return q.rl, q.el, True
    return q.r, q.e, False


__all__ = ["Split", "parts"]
