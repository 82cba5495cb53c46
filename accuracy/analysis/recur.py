"""The recurrences on balls: the deviation carried in a norm the step preserves.

A kernel's recurrence is ``carry, y = step(carry)`` run ``length`` times
(``bk.recur``). Run on balls one step at a time, componentwise radii grow like the
spectral radius of |J|, the step matrix with its entries replaced by their absolute
values, not like J's own: for a rotation J = [[c, -s], [s, c]] (De Moivre, Singleton,
the blocked powers) like (|c| + |s|)^n, about e^theta over a scanline; for Chebyshev's
[[0, 1], [-1, 2c]] like (1 + sqrt 2)^n. This is the wrapping effect of interval
arithmetic (Moore 1966; Lohner 1987; Rump, Acta Numerica 19, 2010, sec. 10; Neumaier,
"The wrapping effect, ellipsoid arithmetic, stability and confidence regions", 1993):
the box around the set of values is rotated and boxed again at every step.

Here the deviation from the centre is carried instead as one number in a norm in which
the step is (nearly) a contraction, chosen per scanline from the step itself.

The model
---------
Every recurrence step of the kernels is linear in its 2-vector carry x with
per-scanline constant coefficients, and so is its output y. Let J be the step's matrix
at the constants' centres (the step run once on the exact unit carries e_1, e_2:
"probes"), m_n the float64 centre of the computed carry x^_n and delta_n = x^_n - m_n.
Then

    delta_{n+1} = J delta_n + E_n

and E_n is bounded by the ball arithmetic itself: the step runs on the carry's balls
(centres m_n, radii w_n >= |delta_n| componentwise) with the carry's deviation kept apart
(``accuracy.analysis.split``): each value's deviation from its centre is lin, the carried
delta through the operations at the constants' centres (for the new carry exactly
J_c delta_n, J_c the step's matrix in exact arithmetic on those centres), plus eps,
everything else - each operation's rounding, the constants' own deviations, the centres'
roundings, products of deviations - with |eps| <= rl. So

    |E_n| <= rl_n + |J_c - J| w_n,     |J_c - J| <= Re (the probes' exact radii)

for every carry in the ball and every admissible evaluation, rounding terms included: each
operation's rounding is taken at the binade of the value's whole ball, |m| + rl + |lin|'s
bound (``ball``'s sharp form u binade(|m| + r)), so a value that the deviation may carry
across a power of two is rounded at the larger binade. (Taking the rounding at the point
carry m_n alone, as this module once did, misses that: 0.999 +- 0.002 times 0.9999 rounds
at binade 1, not 1/2; ``tests/test_analysis_recur.py`` holds the case.) Nor does lin's
bound (|L| |J| w componentwise, far above |L J| w for an output computed from the new
carry) enter: J delta is the norm's. The same for the exact value (no rounding: the e
radii), and |F(0)| <= H, the step run on a zero carry of a vanishing radius, which admits
the underflow term h at every operation. A step's value that is not a ``Split`` (it went
through an operation the split does not follow) bounds its whole deviation, and E_n
is then bounded by that plus |J| w_n.

For ANY invertible S, with D_n >= ||S delta_n||_2:

    D_{n+1} <= ||S J S^-1|| D_n + || |S| (|E_n| + H) ||
    |delta_n,i| <= || row_i |S^-1| || D_n

(Cauchy-Schwarz for the last), and the output y_n = L x_n + ... likewise:
|y^_n - m_y| <= min(||L S^-1|| D_n, |L| w_n) + |L_c - L| w_n + rl_y + H_y. S is a choice of
tightness, never of soundness: every norm and inverse above is bounded rigorously from
its float64 evaluation (2x2 closed forms, relative margins far above float64's roundings,
the inverse's own error carried as a relative bound on |S^-1|). The probes' radii R
(what the step adds at the unit carries) size each candidate norm's growth
||S J S^-1|| + || |S| R |S^-1| || for the choice of S only.

The choice of S (the norms' algebra is ``accuracy.analysis.norms``)
------------------------------------------------------------------
Where J's eigenvalues are a complex pair lambda = alpha +- i beta (every recurrence
here: |lambda| = |Z| or 1), T = [Re v, Im v] for an eigenvector v brings J to
T^-1 J T = [[alpha, beta], [-beta, alpha]], |lambda| times a rotation: its norm is
|lambda| and the deviation does not grow (Gentleman, Computer Journal 12(2), 1969,
analyses the Goertzel/Chebyshev recurrence in these coordinates). But T is as
ill-conditioned as the eigenproblem: cond(T) ~ 1/sin(phi) for Chebyshev's and Reinsch's
J, near a Jordan block at phi = 0. There the family T_t = [Re v, t Im v] trades
cond(T_t) against the growth ||T_t^-1 J T_t|| (a shear of size ~ 1/t): for a horizon of
n steps t ~ 1/(n phi) gives growth O(1) and cond ~ n, the n^2 u of the two-term
recurrences at small phi. Per scanline the candidate with the smallest predicted bound
cond(S) (G^n - 1)/(G - 1) wins; the identity (the 2-norm, exact for the rotation-like
steps) is always a candidate.

The componentwise carry runs beside it: the step's whole radii rl + |lin|'s bound, plus H,
bound |delta_{n+1}| by themselves,
each feeding the other its bound (both are bounds: the smaller is one): it is the tighter
in the first steps, where a norm's cond(S) costs more than a few steps of |J|'s growth,
and where the deviation is anisotropic (De Moivre's radial drift n |eta| against its far
smaller phase drift, which one norm ball cannot tell apart). A step that is not
linear in its carry - checked on the centres at pseudo-random carries, which also
catches a step that mixes elements - or a carry that is not a pair of balls runs
componentwise only.
"""

from __future__ import annotations

import contextvars

import numpy as np

from .ball import Ball
from .norms import _candidates, _mat, _Norm, _up, _usable
from .rounding import xp_of
from .split import Split, parts

NORM = True                    # False: componentwise only (the comparison of tests/test_analysis_recur.py)


def componentwise(step, init, length):
    """The plain loop: every step on the carry's balls, radii componentwise. On traced
    balls (the compiled analysis) the first step runs as written and the others as one
    ``lax.scan`` (the carry's structure is fixed from the second step on); the ys are then
    one stacked ball, not a list."""
    carry, outs = init, []
    for n in range(length):
        carry, y = step(carry)
        outs.append(y)
        if n == 0 and length > 1 and _traced((carry, y)):
            _, ys = _scan(step, carry, length - 1)
            from .ball_functions import concatenate

            first = y.reshape(1, *y.shape)
            return concatenate([first, ys])
    return outs


def _scan(f, carry, length):
    """``lax.scan`` of ``f(carry) -> (carry, y)``. The divisor checks the compiled analysis
    collects while tracing (``radii.DIVISORS``) are made inside the body, returned as one of
    its outputs and joined outside: a tracer of the body never leaves it."""
    import jax
    import jax.numpy as jnp

    from .radii import DIVISORS

    outer = DIVISORS.get()
    if outer is None:
        return jax.lax.scan(lambda c, _: f(c), carry, None, length=length)

    def body(c, _):
        mine = []
        token = DIVISORS.set(mine)
        try:
            c2, y = f(c)
        finally:
            DIVISORS.reset(token)
        return c2, (y, jnp.all(jnp.stack(mine)) if mine else jnp.asarray(True))

    c, (ys, oks) = jax.lax.scan(body, carry, None, length=length)
    outer.append(jnp.all(oks))
    return c, ys


def _traced(tree):
    """Whether a carry holds jax arrays (balls traced into the compiled analysis)."""
    leaves = []

    def walk(t):
        if isinstance(t, Ball):
            leaves.extend((t.m, t.r, t.e))
        elif isinstance(t, (tuple, list)):
            for x in t:
                walk(x)
        else:
            leaves.append(t)
    walk(tree)
    return xp_of(*leaves) is not np


# where the compiled analysis collects the checks it cannot make while tracing (is a step
# linear in its carry?): ``accuracy.analysis.compiled`` sets a list of traced booleans, its
# program returns them, and where one of them failed it runs its program built with
# COMPONENTWISE set, as numpy takes the componentwise loop then
CHECKS = contextvars.ContextVar("accuracy_analysis_recur_checks", default=None)
COMPONENTWISE = contextvars.ContextVar("accuracy_analysis_recur_componentwise", default=False)


def _as_ball(x, like: Ball):
    return x if isinstance(x, Ball) else Ball.exact(xp_of(x).asarray(x, np.float64), like.model)


def _bc(a, shape):
    """``xp.broadcast_to`` where it does something (the step loop calls it a dozen times a
    step, mostly on arrays already of that shape)."""
    return a if getattr(a, "shape", None) == shape else xp_of(a).broadcast_to(a, shape)


def _probe(step, carry):
    """The step on a carry: (new carry's two balls, output)."""
    (c1, c2), y = step(carry)
    return c1, c2, y


def _settled(tree):
    """Balls without their affine parts (``Ball.settled``), in a carry's nesting."""
    if isinstance(tree, Ball):
        return tree.settled()
    if isinstance(tree, (tuple, list)):
        return type(tree)(_settled(t) for t in tree)
    return tree


def _settling(step):
    """The step with its carry and output settled: a recurrence carries its deviation in
    its own split (below), and a scan's carry (the compiled analysis) holds no affine part,
    so neither engine carries one across a step (``accuracy.analysis.affine``)."""
    def settled_step(carry):
        c, y = step(carry)
        return _settled(c), _settled(y)
    return settled_step


def recur(step, init, length):
    """``carry, y = step(carry)`` ``length`` times on balls; the ys (a list of balls, or on
    traced balls one stacked ball, the loop a ``lax.scan``)."""
    init = _settled(tuple(init))
    step = _settling(step)
    if (not NORM or COMPONENTWISE.get() or length == 0 or len(init) != 2
            or not any(isinstance(c, Ball) for c in init)):
        return componentwise(step, init, length)
    like = next(c for c in init if isinstance(c, Ball))
    model = like.model
    x1, x2 = (_as_ball(c, like) for c in init)
    P0 = np.broadcast_shapes(x1.shape, x2.shape)

    def exact(a):
        return Ball.exact(np.broadcast_to(np.asarray(a, np.float64), P0), model)

    with np.errstate(all="ignore"):
        try:
            p1 = _probe(step, (exact(1.0), exact(0.0)))
            p2 = _probe(step, (exact(0.0), exact(1.0)))
            z = Ball(np.zeros(P0), np.full(P0, 1e-300), np.zeros(P0), model)
            h = _probe(step, (z, z))
        except (TypeError, ValueError):
            return componentwise(step, init, length)
        if not all(isinstance(v, Ball) for v in p1 + p2 + h):
            return componentwise(step, init, length)
        xp = xp_of(*(a for v in (x1, x2) + p1 + p2 + h for a in (v.m, v.r, v.e)))
        traced = xp is not np
        if traced and CHECKS.get() is None:
            return componentwise(step, init, length)     # nowhere to report the checks
        P = np.broadcast_shapes(P0, p1[0].shape, p1[1].shape, p2[0].shape, p2[1].shape)
        Y = np.broadcast_shapes(p1[2].shape, p2[2].shape)
        try:
            if np.broadcast_shapes(Y, P) != Y:
                return componentwise(step, init, length)
        except ValueError:
            return componentwise(step, init, length)
        bc = lambda a: _bc(a, P)          # noqa: E731
        # J and L in float64 (the norm's algebra); where the centres are wider (long double,
        # ``ball.Model.centre``) the difference joins the radii: |A - J64| <= R + |J - J64|
        Jc = _mat([[bc(p1[0].m), bc(p2[0].m)], [bc(p1[1].m), bc(p2[1].m)]])
        J = Jc.astype(np.float64)
        cut = _up(xp.abs(Jc - J).astype(np.float64))
        # R: the probes' radii, what the step adds at the unit carries: they size the norms'
        # growth for the choice of S (``_Norm.predicted``); the bound itself takes the step's
        # own radius at every carry (``beyond``), never R
        Rr = _mat([[bc(p1[0].r), bc(p2[0].r)], [bc(p1[1].r), bc(p2[1].r)]]) + cut
        Re = _mat([[bc(p1[0].e), bc(p2[0].e)], [bc(p1[1].e), bc(p2[1].e)]]) + cut
        by = lambda a: _bc(a, Y)          # noqa: E731
        L1c, L2c = by(p1[2].m), by(p2[2].m)
        L1, L2 = L1c.astype(np.float64), L2c.astype(np.float64)
        cut1, cut2 = _up(xp.abs(L1c - L1).astype(np.float64)), _up(xp.abs(L2c - L2).astype(np.float64))
        Le1, Le2 = by(p1[2].e) + cut1, by(p2[2].e) + cut2
        H1, H2, Hy = bc(h[0].r), bc(h[1].r), by(h[2].r)
        # linearity, elementwise: no constant term, and the probes' matrix reproduces the step
        # at pseudo-random carries (a coupling of elements or a nonlinearity shows at once);
        # traced, the checks go to the compiled program's outputs (``CHECKS``)
        linear = [xp.all(v.m == 0) for v in h]
        if not traced and not all(linear):
            return componentwise(step, init, length)
        rng = np.random.default_rng(20101969)
        for _ in range(2):
            v1, v2 = rng.uniform(-2, 2, P), rng.uniform(-2, 2, P)
            q = _probe(step, (Ball.exact(v1, model), Ball.exact(v2, model)))
            want = (J[0, 0] * v1 + J[0, 1] * v2, J[1, 0] * v1 + J[1, 1] * v2,
                    L1 * by(v1) + L2 * by(v2))
            scale = (xp.abs(J[0, 0] * v1) + xp.abs(J[0, 1] * v2), xp.abs(J[1, 0] * v1) + xp.abs(J[1, 1] * v2),
                     xp.abs(L1 * by(v1)) + xp.abs(L2 * by(v2)))
            for got, w, s in zip(q, want, scale):
                ok = xp.all(xp.abs(got.m - w) <= 1e-9 * s + 1e-290)
                if not traced and not ok:
                    return componentwise(step, init, length)
                linear.append(ok)
        if traced:
            CHECKS.get().extend(linear)

        # the norm: per element the candidate S with the smallest predicted bound
        if traced:
            # the candidates side by side on a new axis (one program, not one per candidate:
            # the same elementwise operations)
            Sall = xp.stack([xp.broadcast_to(c, (2, 2) + P) for c in _candidates(J)], axis=2)
            ax = lambda a: a[:, :, None]          # noqa: E731
            pred = _Norm(Sall, ax(J), ax(Rr), ax(Re)).predicted(length)
            best = xp.argmin(pred, axis=0)
            S = xp.take_along_axis(Sall, best[None, None, None], axis=2)[:, :, 0]
        else:
            norms = [_Norm(S, J, Rr, Re) for S in _candidates(J)]
            pred = np.stack([n.predicted(length) for n in norms])
            best = np.argmin(pred, axis=0)
            pick = lambda f: np.choose(best, [f(n) for n in norms])  # noqa: E731
            S = np.stack([np.stack([pick(lambda n, i=i, j=j: np.broadcast_to(n.S[i, j], P)) for j in (0, 1)])
                          for i in (0, 1)])
        N = _Norm(S, J, Rr, Re)
        rows0, rows1 = bc(N.rows[0]), bc(N.rows[1])
        lyn = N.row_norm(L1, L2)
        usable = N.ok
        if not traced:
            usable = True if usable.all() else usable      # where the norm's constants are not finite: inf
        Yusable = usable if usable is True else by(usable)

    m1, m2 = xp.broadcast_to(x1.m, P), xp.broadcast_to(x2.m, P)
    w1r, w2r = xp.broadcast_to(x1.r, P), xp.broadcast_to(x2.r, P)
    w1e, w2e = xp.broadcast_to(x1.e, P), xp.broadcast_to(x2.e, P)
    Dr, De = N.of(w1r, w2r), N.of(w1e, w2e)
    aJ, aL1, aL2 = xp.abs(J), xp.abs(L1), xp.abs(L2)

    def eps(q, i, v1, v2, exact, whole):
        """A bound on |E| for the new carry's component i: (computed or exact) - centre -
        (J delta)_i, |delta| <= v. A ``Split`` kept lin apart: eps, and |J_centres - J| |delta|
        (the probes' e radii bound it); a plain ``Ball`` bounds the whole deviation."""
        rl, el, kept = parts(q)
        if whole:
            rl, el, kept = q.r, q.e, False
        own = _bc(el if exact else rl, P)
        far = Re if kept else aJ
        return _up(own + far[i, 0] * v1 + far[i, 1] * v2)

    def one(m1, m2, w1r, w2r, w1e, w2e, Dr, De):
        """One step: the output's ball, and the next carry's centres and bounds."""
        with np.errstate(all="ignore"):
            # the step on the carry's balls, their deviation kept apart (``split``)
            seen = Split.tracker()
            q1, q2, qy = _probe(step, (Split.carry(m1, w1r, w1e, model, seen), Split.carry(m2, w2r, w2e, model, seen)))
            # a whole radius read inside the step (an operation the split does not follow):
            # no value's lin is then known to be J_c delta's (``split``), all are whole
            whole = seen.whole
            b1, b2, b1e, b2e = by(w1r), by(w2r), by(w1e), by(w2e)
            # the output: min(||L S^-1|| D, |L| |delta|) + |L_centres - L| |delta| + eps_y
            rly, ely, kept = parts(qy)
            if kept and not whole:
                lin_r = xp.minimum(_usable(lyn * by(Dr), Yusable), aL1 * b1 + aL2 * b2)
                lin_e = xp.minimum(_usable(lyn * by(De), Yusable), aL1 * b1e + aL2 * b2e)
                yr = _up(lin_r + Le1 * b1 + Le2 * b2 + _bc(rly, Y) + Hy)
                ye = _up(lin_e + Le1 * b1e + Le2 * b2e + _bc(ely, Y))
            else:
                yr, ye = _up(_bc(qy.r, Y) + Hy), _bc(qy.e, Y)
            # the carry: in the norm, D_{n+1} <= ||S J S^-1|| D_n + || |S| (|E| + H) ||
            nDr = _usable(_up(N.gj * Dr + N.of(eps(q1, 0, w1r, w2r, False, whole) + H1,
                                               eps(q2, 1, w1r, w2r, False, whole) + H2)), usable)
            nDe = _usable(_up(N.gj * De + N.of(eps(q1, 0, w1e, w2e, True, whole),
                                               eps(q2, 1, w1e, w2e, True, whole))), usable)
            # and componentwise: the step's whole radii
            c1r, c2r = _up(_bc(q1.r, P) + H1), _up(_bc(q2.r, P) + H2)
            c1e, c2e = _bc(q1.e, P), _bc(q2.e, P)
            # each bound feeds the other (both are bounds: the smaller is one)
            w1r, w2r = xp.minimum(c1r, _up(rows0 * nDr)), xp.minimum(c2r, _up(rows1 * nDr))
            w1e, w2e = xp.minimum(c1e, _up(rows0 * nDe)), xp.minimum(c2e, _up(rows1 * nDe))
            Dr, De = xp.minimum(nDr, N.of(w1r, w2r)), xp.minimum(nDe, N.of(w1e, w2e))
            y = (_bc(qy.m, Y), yr, ye)
            return (_bc(q1.m, P), _bc(q2.m, P), w1r, w2r, w1e, w2e, Dr, De), y

    carry = (m1, m2, w1r, w2r, w1e, w2e, Dr, De)
    if traced:
        f64 = lambda a: xp.asarray(a, np.float64)   # noqa: E731  (one carry type throughout)
        carry = tuple(f64(xp.broadcast_to(a, P)) for a in carry)

        def body(c):
            c2, y = one(*c)
            return tuple(f64(a) for a in c2), tuple(f64(a) for a in y)
        _, (ym, yr, ye) = _scan(body, carry, length)
        return Ball(ym, yr, ye, model)
    outs = []
    for _ in range(length):
        carry, (ym, yr, ye) = one(*carry)
        outs.append(Ball(ym, yr, ye, model))
    return outs


__all__ = ["recur", "componentwise"]
