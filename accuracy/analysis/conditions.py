"""The outcome of comparing balls (``accuracy.analysis.ball``): a ``Cond`` says, elementwise,
where the comparison may be true and where it may be false - both where the balls overlap,
so a branch on it is undecided there (``ball.where`` then takes the hull of both branches).
"""

from __future__ import annotations

from .rounding import xp_of


class Cond:
    """The outcome of comparing balls: where it may be true, where it may be false."""

    def __init__(self, maybe_true, maybe_false):
        xp = xp_of(maybe_true, maybe_false)
        self.maybe_true = xp.asarray(maybe_true, bool)
        self.maybe_false = xp.asarray(maybe_false, bool)

    @property
    def shape(self):
        return self.maybe_true.shape

    def __getitem__(self, idx):
        return Cond(self.maybe_true[idx], self.maybe_false[idx])

    def __and__(self, other):
        o = _cond(other)
        return Cond(self.maybe_true & o.maybe_true, self.maybe_false | o.maybe_false)

    def __or__(self, other):
        o = _cond(other)
        return Cond(self.maybe_true | o.maybe_true, self.maybe_false & o.maybe_false)

    def __invert__(self):
        return Cond(self.maybe_false, self.maybe_true)

    def __bool__(self):
        raise TypeError("a Cond has no single truth value; use Ball.where")


def _cond(c):
    if isinstance(c, Cond):
        return c
    c = xp_of(c).asarray(c, bool)
    return Cond(c, ~c)
