"""Affine refinement of a ball: a few error symbols carried with their signs.

A ball (``accuracy.analysis.ball``) bounds each value's deviation by a radius, and a radius
has no sign: where one error reaches a result along two paths that cancel, the ball adds
them. The largest such loss in the pipeline is the normalization of the inputs: the norm
s = sqrt(v . v) a vector is divided by errs by a relative few u, one error shared by the
three components, and it enters c = Na . Nb, Ia = L . Na, the tangent Nt and theta, whose
effects partly cancel in I(t) (slerp's I = Ia cos(t theta) + It sin(t theta)). A ball
counts each path's magnitude: on 60 random float32 scanlines at k = 16 (seed 4242),
taking the norms as exact would bring slerp's median bound / measured error from 20.9 to
12.2 (numpy arithmetic); carried as symbols they bring it to 14.2 (jax: 27.1 to 17.8;
phong 10.9 to 8.3).

The same holds of any value computed once and used along several paths, and the pipeline
marks them (``ops.shared`` in the setups, ``Backend.shared`` in a kernel): per scanline
the norms, c = Na . Nb (in theta and in Nt) and theta (in phi and, for slerp, in every
t theta); per sample, Phong's t (in 1 - t and beside it) and the components of N(t),
whose radial error cancels between L . N and |N| (I is scale-invariant). On 40 float32
scanlines at k = 16 (seed 8200) the plain / affine bound has a median of 1.86 for slerp,
1.84 for phong (random design), 1.51 for phong and 1.42 for demoivre within 0.05 of pi.

So beside its radius r a ball may carry an affine part (``Aff``): for its computed value q^,

    q^ - m  in  sum_j g_j eps_j + [-rr, rr],     eps_j in [-1, 1],

with one symbol eps_j a shared error (``symbol``: the unsigned rest of a shared value's
deviation, g_j its size) and rr everything else (every other rounding, the products of
deviations, the library functions' errors). It is a second enclosure of the same deviation, so each operation
keeps r <= sum_j |g_j| + rr (an intersection: both hold), and dropping the affine part is
always sound - an operation that does not follow it (atan2, a table lookup, a
recurrence's step: ``Ball.settled``) makes a plain ball of radius r.

The rules (x, y with parts G + rho; R the whole radius of each; m' the result's centre):

    x +- y:   G_x +- G_y,  rr_x + rr_y  (+ the rounding, as the ball adds it)
    x * y:    m_x G_y + m_y G_x,  |m_x| rr_y + |m_y| rr_x + R_x R_y
    x / y:    D = G_x - m' G_y (rr_D = rr_x + |m'| rr_y);  D / m_y,
              rr_D / |m_y| + |D| R_y / (|m_y| (|m_y| - R_y))           (|m_y| > R_y)
    f(x):     f'(m) G,  |f'(m)| rr + sup |f''| R^2 / 2     (sqrt, acos, cos, sin: Taylor's
              theorem with the remainder over the ball [m - R, m + R])

plus the coefficients' own float64 roundings, into rr (``combine``).
A branch or a max that the ball decides keeps its side's part; one it leaves undecided
keeps none (the hull, as the ball). This is affine arithmetic (Comba & Stolfi 1993; de
Figueiredo & Stolfi, Numer. Algorithms 37, 2004) on a handful of symbols, with its
nonlinear remainder bounded as in Taylor models (Makino & Berz 2003).

A symbol is one value per scanline (or per sample of a scanline): the pipeline never
combines two scanlines, nor, outside a recurrence (whose steps take settled balls), two
samples, so no sum runs over a symbol's copies; the components of a vector share their
norm's symbol, which is what makes the signs count. That needs every use of a shared value
to see one computed value: the three divisions v_i / s one computed s, the two paths of c,
theta, t and N(t) one value each. numpy computes each once; XLA computes it once and
broadcasts it, or recomputes it in another fusion from the same operations, which gives
the same bits (its contraction into fused multiply-adds is decided per operation of the
expression, the same in every copy), and no fast-math flag rewrites them
(``accuracy.analysis.ASSUMPTIONS``).
"""

from __future__ import annotations

import itertools

import numpy as np

from .rounding import xp_of

_IDS = itertools.count()
U64 = 2.0 ** -53         # float64's unit roundoff: the coefficients' own roundings (``combine``)


class Aff:
    """The affine part of a ball's computed deviation: symbols' coefficients, remainder."""

    __slots__ = ("g", "rr", "_gs")

    def __init__(self, g: dict, rr):
        self.g, self.rr, self._gs = g, rr, None

    def gs(self):
        """sum_j |g_j| (computed once), summed in the symbols' order of creation: a dict's
        order follows the sets it was built from, and a set of ints iterates by their hash
        slots, which move with the global counter from call to call (the same bound came out
        in two last bits on alternate calls)."""
        if self._gs is None:
            xp = xp_of(self.rr, *self.g.values())
            out = 0.0
            for j in sorted(self.g):
                out = out + xp.abs(self.g[j])
            self._gs = out
        return self._gs

    def radius(self):
        """sum_j |g_j| + rr: the enclosure's half-width."""
        return self.gs() + self.rr

    def map(self, fn):
        """The same part with ``fn`` applied to every array (an index, a reshape, a move)."""
        return Aff({j: fn(v) for j, v in self.g.items()}, fn(self.rr))


def part(b):
    """The affine part of a ball: its own, or none (rr = r) for a plain ball."""
    a = getattr(b, "a", None)
    return a if a is not None else Aff({}, b.r)


def any_part(*balls) -> bool:
    return any(getattr(b, "a", None) is not None for b in balls)


def _f64(x):
    xp = xp_of(x)
    return xp.asarray(x).astype(np.float64) if xp is np else xp.asarray(x, np.float64)


def combine(terms, extra=0.0) -> Aff:
    """sum c_i A_i for signed coefficients c_i (arrays or numbers) and parts A_i, with
    ``extra`` added to the remainder. The coefficients' own float64 roundings go into it
    too: per symbol, the cast of c_i to float64 (from a long double centre), the product
    and the n - 1 sums err by at most (n + 1.01) u64 sum_i |c_i g_ij| (Higham, eq. 3.5),
    so (n + 2) u64 sum_i |c_i| sum_j |g_ij| covers every symbol."""
    g: dict = {}
    rr = _f64(extra) if not isinstance(extra, float) else extra
    own = 0.0
    for c, A in terms:
        unit = isinstance(c, float) and abs(c) == 1.0
        if not unit:
            c = _f64(c)
        xp = xp_of(c, A.rr, *A.g.values())
        for j, v in A.g.items():
            cv = (v if c > 0 else -v) if unit else c * v
            g[j] = g[j] + cv if j in g else cv
        ac = 1.0 if unit else xp.abs(c)
        rr = rr + ac * A.rr
        if A.g:
            own = own + ac * A.gs()
    if g:
        rr = rr + (len(terms) + 2) * U64 * own
    return Aff(g, rr)


def symbol(b):
    """b with the unsigned rest of its computed deviation carried as a new symbol (a value
    per scanline or per sample, used along several paths): its part's remainder rr becomes
    the new symbol's coefficient, beside the symbols it has (g = {..., new: rr}, rr = 0); a plain
    ball's whole radius does (g = {new: r}). Exact: the remainder is one number in
    [-rr, rr], rr eps_new. The ball is otherwise unchanged."""
    from .ball import Ball

    out = Ball._of(b.m, b.r, b.e, b.model)
    out.root_lo = b.root_lo
    xp = xp_of(b.r)
    zero = xp.zeros_like(b.r) if xp is not np else np.zeros(np.shape(b.r))
    if b.a is None:
        out.a = Aff({next(_IDS): b.r}, zero)
    else:
        out.a = Aff({**b.a.g, next(_IDS): b.a.rr + zero}, zero)
    return out


def where_parts(t_only, f_only, a, b, hull_r):
    """The part of where(cond, a, b): a's where only True is possible, b's where only False,
    none (rr = the hull's radius) where both are."""
    xp = xp_of(t_only, f_only, hull_r)
    pa, pb = part(a), part(b)
    g = {}
    for j in sorted(set(pa.g) | set(pb.g)):
        ga, gb = pa.g.get(j, 0.0), pb.g.get(j, 0.0)
        g[j] = xp.where(t_only, ga, xp.where(f_only, gb, 0.0))
    rr = xp.where(t_only, pa.rr, xp.where(f_only, pb.rr, hull_r))
    return Aff(g, rr)


def stacked(balls, fn, shapes):
    """The part of stack/concatenate: each ball's part broadcast to its shape in ``shapes``
    (a missing symbol is a zero coefficient), then ``fn`` on the lists."""
    parts = [part(b) for b in balls]
    xp = xp_of(*(p.rr for p in parts), *(v for p in parts for v in p.g.values()))
    keys = sorted(set().union(*(p.g for p in parts)))

    def full(p, j, shape):
        v = p.g.get(j, 0.0) if j is not None else p.rr
        return xp.broadcast_to(xp.asarray(v, np.float64), shape)

    return Aff({j: fn([full(p, j, s) for p, s in zip(parts, shapes)]) for j in keys},
               fn([full(p, None, s) for p, s in zip(parts, shapes)]))


def tightened(r, aff):
    """r cut to the affine part's radius, rounded up (both bound the same deviation; NaN,
    an undefined part, leaves r as it is)."""
    if aff is None:
        return r
    xp = xp_of(r, aff.rr, *aff.g.values())
    R = aff.radius() * (1.0 + 2.0 ** -48)
    # fmin keeps r where R is NaN; an undefined r (NaN: no bound) stays undefined
    return xp.where(xp.isnan(r), r, xp.fmin(r, R))
