"""Ball arithmetic for a rounding-error analysis: the code runs on sets of values.

A ``Ball`` stands for one intermediate quantity q of a computation in a studied format.
It holds, elementwise,

    m    a centre, the same expression evaluated in the centre's type (``Model.centre``:
         float64, or for the float64 format the platform's extended ``long double``
         where it is wider, so that the centre's own rounding is far below the format's);
    r    a radius with |q^ - m| <= r for EVERY admissible computed value q^;
    e    a radius with |q* - m| <= e for the exact value q* (exact arithmetic, exact
         library functions, on the same rounded inputs: what ``accuracy.truth`` computes).

so |q^ - q*| <= r + e, which is the bound the analysis reports.

"Admissible" is the rounding model (``Model``), per operation z = x op y:

    z^ = (x^ op y^)(1 + d) + h,   |d| <= u_eff,   |h| <= tiny where z could be subnormal

with u_eff the format's u (widened by the wider rounding of the operations carried out in
float32 (XLA's 16-bit arithmetic) or float64 (numpy's n/k) and rounded back:
(1 + u_w)(1 + u) - 1 = u + u_w (1 + u)), and tiny the
smallest normal (a flush to zero moves a value by less). Every d may be 0, so an operation
that is not rounded - the product inside a fused multiply-add, an intermediate that XLA
keeps in float32 - is a case of the model: one model covers numpy's per-operation
rounding and XLA's contraction alike. The relative error is taken in its sharp form,
|d (x^ op y^)| <= u_eff binade(|x^ op y^|) with binade(y) = 2^floor(log2 y) (``binade``). It does not cover a reassociation (no fast-math
flags; ``accuracy.analysis.ASSUMPTIONS``). Library functions contribute their measured,
declared error (``accuracy.libm``): |f^(x^) - f(x^)| <= D ulp(f(x^)) + floor, with
ulp(y) = 2 u max(binade(|y|), tiny).

Each new radius is the sum of the first-order terms and the products of radii (the
second-order terms are kept, not dropped: |x^ y^ - m_x m_y| <= |m_x| r_y + |m_y| r_x +
r_x r_y), plus the centre's own rounding (u_c |m|, u_c its type's unit roundoff), and is
rounded up by a factor (1 + 2^-48), more than the few float64 roundings of the radius
expression itself. The centre's rounding enters both radii (|q^ - m| and |q* - m|): with
float64 centres for a float64 format it would count three times the format's own u per
operation, so there the centre is carried in ``long double`` (x86-64: a 64-bit significand,
u_c = 2^-64) where the platform has one wider than float64, float64 (u_c = 2^-53) where not.
Monotone functions (sqrt, acos) map the interval's end points; sin and cos use
|f(x + t) - f(x)| <= |f'(x)| |t| + t^2 / 2. Comparisons of balls give a ``Cond``, which
may be undecided; ``where`` on an undecided condition takes the hull of both branches.
Beside its radii a ball may carry an affine part, a few shared errors with their signs
(``accuracy.analysis.affine``), which every operation here propagates and cuts r to.
This module holds the ``Ball`` type with its arithmetic (its comparisons' outcome, ``Cond``, is
``accuracy.analysis.conditions``; the radii's rounding up and ``binade``,
``accuracy.analysis.radii``); the model's constants per format and
backend are ``accuracy.analysis.rounding``; the library
functions on balls are ``accuracy.analysis.ball_libm``, the exact and array operations
``accuracy.analysis.ball_functions`` (both importable from here too).

Source of the method: running error analysis (Wilkinson; Higham, *Accuracy and
Stability of Numerical Algorithms*, 2nd ed., sec. 3.3) carried as midpoint-radius
intervals (ball arithmetic: Rump, Acta Numerica 19, 2010; van der Hoeven), so that
higher-order terms and library errors are inside the bound.
"""

from __future__ import annotations

import copy

import numpy as np

from . import affine
from .conditions import Cond
from .radii import UP, XLA_LIBM_ULPS, _acc, _radius, _report_divisor, _up, _up_own, below_tiny, binade
from .rounding import Model, model, xp_of  # noqa: F401  (the rounding model; reached as ball.model too)


class Ball:
    """A quantity of the computation: centre m, radii r (computed) and e (exact)."""

    __array_priority__ = 1000      # numpy defers to Ball's reflected operators
    a = None                       # an affine part of the computed deviation (``affine``), or none
    # a square root's ball: the lower end of its computed argument (XLA may divide by it as a
    # product with rsqrt of that argument: ``Model.quotient_slack``), kept through indexing,
    # reshapes, broadcasts and the shared symbol; None for any other value
    root_lo = None

    def __init__(self, m, r, e, model: Model):
        self.m = xp_of(m).asarray(m, model.centre)
        self.r = _radius(r)
        self.e = _radius(e)
        self.model = model

    # -- construction --------------------------------------------------------------
    @classmethod
    def _of(cls, m, r, e, model: Model):
        """A ball of arrays already in their types (m the centres', r and e float64): the
        rounding's results, made without ``__init__``'s conversions."""
        b = object.__new__(cls)
        b.m, b.r, b.e, b.model = m, r, e, model
        return b

    @classmethod
    def exact(cls, x, model: Model):
        """Values known exactly (the rounded inputs, exact constants)."""
        xp = xp_of(x)
        x = xp.asarray(x, model.centre)
        return cls(x, xp.zeros(x.shape), xp.zeros(x.shape), model)

    def _lift(self, x):
        """A plain number or array beside this ball: a constant of the code.

        Python floats in the kernels (0.5, 2.0, 4.0, 1.0, 0.0) are exact in every format;
        a constant that is not (checked here) would be rounded, so it is refused."""
        if isinstance(x, Ball):
            return x
        if xp_of(x) is not np:
            return Ball.exact(x, self.model)   # a traced array of the code (compiled analysis)
        a = np.asarray(x, self.model.centre)
        fmt_dtype = _np_dtype(self.model.dtype)
        if not np.array_equal(a.astype(fmt_dtype).astype(self.model.centre), a):
            raise ValueError(f"constant {x!r} is not exact in {self.model.dtype}: use ops.const")
        return Ball.exact(a, self.model)

    # -- shape ------------------------------------------------------------------------
    @property
    def shape(self):
        return np.broadcast_shapes(self.m.shape, self.r.shape, self.e.shape)

    @property
    def ndim(self):
        return len(self.shape)

    def _full(self):
        s = self.shape
        xp = xp_of(self.m, self.r, self.e)
        return (xp.broadcast_to(self.m, s), xp.broadcast_to(self.r, s), xp.broadcast_to(self.e, s))

    def __getitem__(self, idx):
        m, r, e = self._full()
        out = _with(Ball(m[idx], r[idx], e[idx], self.model), self._part_map(lambda v: v[idx]))
        return _root_map(out, self, lambda v: v[idx])

    def reshape(self, *shape):
        m, r, e = self._full()
        out = _with(Ball(m.reshape(*shape), r.reshape(*shape), e.reshape(*shape), self.model),
                    self._part_map(lambda v: v.reshape(*shape)))
        return _root_map(out, self, lambda v: v.reshape(*shape))

    def _part_map(self, fn):
        """The affine part broadcast to the ball's shape, then ``fn`` on every array."""
        if self.a is None:
            return None
        s = self.shape
        xp = xp_of(self.m, self.a.rr, *self.a.g.values())
        return self.a.map(lambda v: fn(xp.broadcast_to(xp.asarray(v, np.float64), s)))

    def astype(self, dtype):
        return self

    # -- arithmetic ----------------------------------------------------------------
    def _round(self, m, r, e, rounded=True, kind="op", slack=None, aff=None):
        """Add one operation's rounding to the result's radii (see the module docstring);
        ``rounded=False``: an exact operation (a power-of-two scaling), barring underflow.
        ``kind`` names the operation for the attribution (``accuracy.analysis.attribution``).
        ``slack``: a further deviation of the value that r does not hold (carried beside it,
        ``accuracy.analysis.split``): the rounding and the underflow test see it, r does not
        take it in. ``aff``: the result's affine part before this rounding (``affine``):
        r is cut to it, and the rounding's terms are added to its remainder."""
        u, tiny = (self.model.u if rounded else 0.0), self.model.tiny
        xp = xp_of(m, r, e, 0.0 if slack is None else slack)
        if xp is not np:
            return self._round_traced(xp, m, r, e, rounded, kind, slack, aff)
        m = np.asarray(m, self.model.centre)
        r, e = np.asarray(r, np.float64), np.asarray(e, np.float64)
        r = affine.tightened(r, aff)
        am = np.abs(m)
        if self.model.only is not None and not self.model.only.counts(kind):
            return _with(Ball(m, _up(r), _up(e), self.model), aff)   # its own error left out
        # r + u binade(|m| (1 + u_c) + r) + h + c, with c = u_c |m| the centre's own rounding:
        # the value rounded is within r + c of m, and its rounding moves it by at most u times
        # the binade of its magnitude (``binade``; |m| (1 + u_c) + r rounded up in float64)
        uc = self.model.uc if rounded else 0.0
        # an underflow (or a flush to zero) moves a value by less than the smallest normal,
        # where |m| - r < tiny (taken wider, never narrower); an exact zero stays exact. The
        # tests run on the centre in its own type: a long double centre below float64's
        # range is not zero (its float64 cast would be)
        rs = r if slack is None else r + slack
        low = below_tiny(am, rs, tiny)
        amc = am
        am = am.astype(np.float64, copy=False)      # rounded to nearest: within the UP margin
        amu = am * uc
        en = amu + e if rounded else e + 0.0
        own = amu                                   # this operation's own terms, added to r
        if u:
            # (1 + u_c) rounds to 1 in float64: UP's margin covers the centre's rounding
            own = _acc(own, u * binade((am + rs) * UP))
        if low.any():
            nonzero = (amc > 0) | (rs > 0)
            own = _acc(own, np.where(low & nonzero, tiny, 0.0))
        # the centre's subnormal spacing where it underflows (a power-of-two scaling is
        # exact above that)
        sub = amc < self.model.tiny_c
        if sub.any():
            c = np.where(sub, float(max(self.model.sub_c, 2.0 ** -1074)), 0.0)
            own, en = _acc(own, c), _acc(en, c)
        out = Ball._of(m, _up_own(r + own), _up_own(en), self.model)
        if aff is not None:
            out.a = affine.Aff(aff.g, _up(aff.rr + own))            # the same terms
        return out

    def _round_traced(self, xp, m, r, e, rounded, kind, slack=None, aff=None):
        """``_round`` on jax arrays (the compiled analysis): the same terms, each where it
        applies instead of behind a test of the whole array; float64 centres only."""
        u, tiny = (self.model.u if rounded else 0.0), self.model.tiny
        m = xp.asarray(m, np.float64)
        r, e = xp.asarray(r, np.float64), xp.asarray(e, np.float64)
        r = affine.tightened(r, aff)
        if self.model.only is not None and not self.model.only.counts(kind):
            return _with(Ball._of(m, _up(r), _up(e), self.model), aff)
        am = xp.abs(m)
        # XLA may compute a centre's division as a product with a rounded reciprocal, or with
        # rsqrt (within XLA_LIBM_ULPS float64 ulps, relative 2 XLA_LIBM_ULPS u_c): then the product
        uc = (self.model.uc * (1 + 2 * XLA_LIBM_ULPS if kind == "div" else 1)) if rounded else 0.0
        amu = am * uc
        own = amu
        rs = r if slack is None else r + slack
        if u:
            own = own + u * binade((am + rs) * UP)
        en = amu + e if rounded else e
        low = below_tiny(am, rs, tiny)
        own = own + xp.where(low & ((am > 0) | (rs > 0)), tiny, 0.0)
        # the centre's underflow: its subnormal spacing in numpy; here its smallest normal,
        # which a flush to zero cannot erase (``_up_traced``)
        c = xp.where(am < self.model.tiny_c, self.model.sub_c, 0.0)
        out = Ball._of(m, _up(r + own + c), _up(en + c), self.model)
        if aff is not None:
            out.a = affine.Aff(aff.g, _up(aff.rr + own + c))
        return out

    def __add__(self, other):
        o = self._lift(other)
        aff = affine.combine([(1.0, affine.part(self)), (1.0, affine.part(o))]) if affine.any_part(self, o) else None
        return self._round(self.m + o.m, self.r + o.r, self.e + o.e, kind="add", aff=aff)

    __radd__ = __add__

    def __neg__(self):
        out = Ball(-self.m, self.r, self.e, self.model)
        if self.a is not None:
            out.a = affine.Aff({j: -v for j, v in self.a.g.items()}, self.a.rr)
        return out

    def __sub__(self, other):
        o = self._lift(other)
        aff = affine.combine([(1.0, affine.part(self)), (-1.0, affine.part(o))]) if affine.any_part(self, o) else None
        return self._round(self.m - o.m, self.r + o.r, self.e + o.e, kind="add", aff=aff)

    def __rsub__(self, other):
        return self._lift(other) - self

    def __mul__(self, other):
        o = self._lift(other)
        xp = xp_of(self.m, o.m)
        ax, ay = xp.abs(self.m), xp.abs(o.m)
        # |x^ y^ - m_x m_y| <= |m_x| r_y + (|m_y| + r_y) r_x
        r = _acc(ax * o.r, (ay + o.r) * self.r)
        e = _acc(ax * o.e, (ay + o.e) * self.e)
        # a constant power of two scales exactly (no rounding, barring underflow)
        exact = not isinstance(other, Ball) and _is_pow2(o.m)
        aff = None
        if affine.any_part(self, o):
            # x^ y^ - m_x m_y = m_x (y^ - m_y) + m_y (x^ - m_x) + (x^ - m_x)(y^ - m_y)
            aff = affine.combine([(self.m, affine.part(o)), (o.m, affine.part(self))], extra=self.r * o.r)
        return self._round(self.m * o.m, r, e, rounded=not exact, kind="mul", aff=aff)

    __rmul__ = __mul__

    def __truediv__(self, other, unit_numerator=False):
        o = self._lift(other)
        xp = xp_of(self.m, o.m, o.r, o.e)
        ay = xp.abs(o.m)
        with np.errstate(divide="ignore", invalid="ignore"):
            gap = ay - o.r
            _report_divisor(xp, gap)
            # a divisor whose ball holds 0: no bound (r = inf), and a finite centre for what
            # follows (``clamp_magnitude`` may still bound the quotient by what it means)
            m = xp.where(ay > 0, self.m / xp.where(ay > 0, o.m, 1.0), 0.0)
            r = xp.where(gap > 0, (xp.abs(self.m) * o.r + ay * self.r) / (ay * gap), np.inf)
            g2 = ay - o.e
            e = xp.where(g2 > 0, (xp.abs(self.m) * o.e + ay * self.e) / (ay * g2), np.inf)
            aff = None
            if affine.any_part(self, o):
                # x^ / y^ - m = (D + (m_x - m m_y)) / y^,  D = (x^ - m_x) - m (y^ - m_y);
                # D / y^ = D / m_y - D (y^ - m_y) / (y^ m_y); m_x - m m_y is the centre's own
                # rounding, which _round adds (u_c |m|), here widened by |m_y| / (|m_y| - R_y)
                d = affine.combine([(1.0, affine.part(self)), (-m, affine.part(o))])
                ok = gap > 0
                inv = xp.where(ok, 1.0 / xp.where(ok, o.m, 1.0), 0.0)
                safe = xp.where(ok, ay * gap, 1.0)
                extra = xp.where(ok, d.radius() * o.r / safe + self.model.uc * xp.abs(m) * ay / xp.where(ok, gap, 1.0),
                                 np.inf)
                aff = affine.combine([(inv, d)], extra=extra)
        rho = self._quotient_slack(other, o, unit_numerator)
        if rho is not None:
            # XLA's rewrite (``Model.quotient_slack``): x * R with R = (1 / y)(1 + d),
            # |d| <= rho, before the product's own rounding (``_round``)
            extra = rho * (xp.abs(m).astype(np.float64) + r)
            # and the reciprocal's underflow, where 1 / y may be below the smallest normal:
            # x (1 / y + h), |h| <= tiny
            tiny = self.model.tiny
            extra = extra + xp.where((ay + o.r) * tiny > 0.5, (xp.abs(self.m).astype(np.float64) + self.r) * tiny, 0.0)
            r = r + extra
            if aff is not None:
                aff = affine.Aff(aff.g, aff.rr + extra)
        return self._round(m, r, e, kind="div", aff=aff)

    def _quotient_slack(self, other, o, unit_numerator):
        """The relative slack of this division under the model's backend (an array where the
        divisor is a square root's ball), or None (none: numpy, a power-of-two constant
        divisor, 1 / y for a y that is not a root; attribution without the divisions)."""
        rho, rho_root = self.model.quotient_slack
        if not rho or (self.model.only is not None and not self.model.only.counts("div")):
            return None
        if not isinstance(other, Ball) and _is_pow2(o.m):
            return None                       # x / 2^j: x * 2^-j, exact either way
        if o.root_lo is None:
            return None if unit_numerator else rho
        xp = xp_of(o.root_lo)
        # rsqrt's declared error holds for a normal argument (XLA flushes a subnormal: inf)
        return xp.where(o.root_lo >= self.model.tiny, rho_root, np.inf)

    def __rtruediv__(self, other):
        if not isinstance(other, Ball) and np.ndim(other) == 0 and other == 1:
            return self._lift(other).__truediv__(self, unit_numerator=True)
        return self._lift(other) / self

    def __pow__(self, exponent):
        """x ** s, a scalar s > 0 on x >= 0 (``ball_libm.power``: the Blinn term)."""
        if isinstance(exponent, Ball) or np.ndim(exponent) != 0:
            raise TypeError("a ball's power takes a scalar exponent (the shininess)")
        return power(self, exponent)

    def __abs__(self):
        xp = xp_of(self.m)
        out = Ball(xp.abs(self.m), self.r, self.e, self.model)
        if self.a is not None:
            # |x^| - |m| = sign(m) (x^ - m) where the ball stays on one side of 0; elsewhere
            # only the radius is known
            sign = xp.where(xp.abs(self.m) > self.r, xp.sign(self.m), 0.0).astype(np.float64)
            one_side = sign != 0
            out.a = affine.Aff({j: sign * v for j, v in self.a.g.items()},
                               xp.where(one_side, self.a.rr, self.r))
        return out

    def settled(self):
        """This ball without its affine part (``affine``): a plain ball of radius r, which
        already holds the part's bound. A recurrence's steps take and give settled balls (``recur``)."""
        if self.a is None:
            return self
        out = copy.copy(self)
        out.a = None
        return out

    # -- comparisons -----------------------------------------------------------------
    def _interval(self):
        w = self.r + self.e            # both the computed and the exact value lie in it
        return self.m - w, self.m + w

    def __gt__(self, other):
        lo, hi = self._interval()
        olo, ohi = _interval_of(other)
        return Cond(hi > olo, lo <= ohi)

    def __ge__(self, other):
        lo, hi = self._interval()
        olo, ohi = _interval_of(other)
        return Cond(hi >= olo, lo < ohi)

    def __lt__(self, other):
        return ~(self >= other)

    def __le__(self, other):
        return ~(self > other)

    def __eq__(self, other):
        lo, hi = self._interval()
        olo, ohi = _interval_of(other)
        point = (lo == hi) & (olo == ohi) & (lo == olo)
        return Cond((lo <= ohi) & (olo <= hi), ~point)

    __hash__ = None

    def bound(self):
        """|computed - exact| <= r + e, rounded up."""
        return _up(self.r + self.e)

    def __repr__(self):
        return f"Ball(m={self.m!r}, r={self.r!r}, e={self.e!r})"


def _with(ball, aff):
    """``ball`` with the affine part ``aff`` (or none)."""
    if aff is not None:
        ball.a = aff
    return ball


def _root_map(out, ball, fn):
    """``out`` (made from ``ball`` by indexing, a reshape or a broadcast) with ball's
    ``root_lo`` mapped by ``fn`` the same way."""
    if ball.root_lo is not None:
        xp = xp_of(ball.root_lo)
        out.root_lo = fn(xp.broadcast_to(ball.root_lo, ball.shape))
    return out


def _interval_of(x):
    if isinstance(x, Ball):
        return x._interval()
    a = xp_of(x).asarray(x, np.float64)
    return a, a


def _is_pow2(a):
    a = np.abs(np.asarray(a, np.float64))
    if a.size == 0 or not np.all(a > 0):
        return False
    mant, _ = np.frexp(a)
    return bool(np.all(mant == 0.5))


def _np_dtype(name):
    from ..dtypes import resolve

    return resolve(name).np_dtype


# The library functions (ball_libm) and the exact and array operations on balls (ball_functions)
# live in their own modules; they are importable from here, where the analysis's code reaches them (``B.sqrt``, ``B.where``).
from .ball_functions import (UnitBall, broadcast_to, clamp_magnitude, concatenate, maximum,  # noqa: E402
                             minimum, moveaxis, ones_like, stack, unit_quotient, where, zeros_like)
from .ball_libm import acos, atan2, cos, power, sin, sqrt  # noqa: E402

__all__ = ["Ball", "Cond", "Model", "model", "sqrt", "acos", "cos", "sin", "atan2", "power", "maximum",
           "minimum", "where", "clamp_magnitude", "unit_quotient", "UnitBall", "stack", "concatenate", "moveaxis", "broadcast_to",
           "ones_like", "zeros_like"]
