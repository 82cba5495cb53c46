"""The recurrences on balls (accuracy.analysis.recur): the deviation carried in a norm.

Soundness: the bound holds at k up to 4096 in float32 and float64 on the corner designs
(slerp-family recurrences, both arithmetics), and on synthetic linear steps of every
kind of 2x2 matrix (rotation, Chebyshev's and Reinsch's near a Jordan block, real
eigenvalues) against numpy's own float32 evaluation. Tightness: where componentwise radii
grow like (1 + sqrt 2)^n (Chebyshev) or e^theta (rotations), the norm does not. Steps that
are not linear in their carry fall back to the componentwise loop.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from accuracy import FORMATS, analysis, samples, shade, truth
from accuracy.analysis import ball as B
from accuracy.analysis import recur

RECURRENCES = ["demoivre", "demoivre-blocked", "demoivre-prefix", "singleton", "chebyshev", "reinsch"]


def _corner_batch(dtype, n, seed):
    parts = [samples.corners(dtype, d, n, seed=seed + i) for i, d in enumerate(samples.CORNERS)]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))


def _check(method, na, nb, light, k, dtype, backend):
    b = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=backend)
    got = shade(method, na, nb, light, k, dtype=dtype, backend=backend).astype(np.float64)
    exact = truth.shade(method, na, nb, light, k, dtype=dtype)
    err = np.abs(got - exact)
    over = err > b
    assert not over.any(), (f"{method} {dtype} {backend} k={k}: {int(over.any(-1).sum())} scanline(s) over; "
                            f"worst err {err[over].max():.3g} against {b[over][np.argmax(err[over])]:.3g}")
    return err, b


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("method", RECURRENCES)
def test_bound_holds_at_k_4096(method):
    # one scanline of each corner design, seeds used nowhere else, float32 and float64
    for j, dtype in enumerate(["float32", "float64"]):
        na, nb, light = _corner_batch(dtype, 1, seed=4400 + 10 * j)
        for backend in ("numpy", "jax"):
            _check(method, na, nb, light, 4096, dtype, backend)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("k", [512, 4096])
@pytest.mark.parametrize("method", RECURRENCES)
def test_bound_holds_on_the_corners_at_large_k(method, k):
    for j, dtype in enumerate(["float32", "float64"]):
        na, nb, light = _corner_batch(dtype, 4, seed=4500 + 10 * j)
        for backend in ("numpy", "jax"):
            _check(method, na, nb, light, k, dtype, backend)


def _bounds_both_ways(method, na, nb, light, k, dtype="float32"):
    try:
        recur.NORM = False
        old = analysis.bound(method, na, nb, light, k, dtype=dtype, backend="numpy")
    finally:
        recur.NORM = True
    new = analysis.bound(method, na, nb, light, k, dtype=dtype, backend="numpy")
    return old, new


def test_chebyshev_no_longer_grows_like_one_plus_sqrt2_to_the_n():
    na, nb, light, _ = samples.scanlines(4, seed=4601, theta_range=(0.5, 2.5))
    old, new = _bounds_both_ways("chebyshev", na, nb, light, 256)
    assert (old.max(-1) > 1e50).all()                 # componentwise: (1 + sqrt 2)^256
    assert (new.max(-1) < 0.1).all()                  # the norm: ~ k^2 u / sin(theta), the error itself ~ 1e-3


def test_rotations_lose_no_e_to_the_theta():
    # theta near pi: componentwise radii of a rotation grow like (|c| + |s|)^n ~ e^theta
    na, nb, light, _ = samples.scanlines(4, np.full(4, 3.0), seed=4602)
    for method in ("demoivre", "singleton"):
        old, new = _bounds_both_ways(method, na, nb, light, 2048)
        assert (new[:, -1] < old[:, -1] / 3).all(), method


# -- synthetic linear steps, against numpy's float32 evaluation ----------------------

def _lin_step(j11, j12, j21, j22):
    def step(c):
        x, y = c
        return (j11 * x + j12 * y, j21 * x + j22 * y), x - y
    return step


def _synthetic(J, x0, n):
    """Bound from the analysis's recur (balls of exact float32 constants) and numpy's float32
    values and float64 'exact' values (every constant exact in float32)."""
    mdl = B.model(FORMATS["float32"], "numpy")
    consts32 = [np.float32(v) for v in J]
    consts = [B.Ball.exact(np.float64(v), mdl) for v in consts32]
    init = tuple(B.Ball.exact(np.float64(np.float32(v)), mdl) for v in x0)
    outs = recur.recur(_lin_step(*consts), init, n)
    # numpy in float32, operation by operation, and exact in float64 (error ~ n u64: far below)
    import mpmath
    ctx = mpmath.mp.clone()
    ctx.prec = 200
    x32, y32 = (np.float32(v) for v in x0)
    xe, ye = (ctx.mpf(float(np.float32(v))) for v in x0)
    je = [ctx.mpf(float(v)) for v in consts32]
    res = []
    for i in range(n):
        yv32, yve = x32 - y32, xe - ye
        x32, y32 = consts32[0] * x32 + consts32[1] * y32, consts32[2] * x32 + consts32[3] * y32
        xe, ye = je[0] * xe + je[1] * ye, je[2] * xe + je[3] * ye
        res.append((float(yv32), yve))
    return outs, res


@pytest.mark.parametrize("name,J", [
    ("rotation", (np.cos(0.01), -np.sin(0.01), np.sin(0.01), np.cos(0.01))),
    ("chebyshev", (0.0, 1.0, -1.0, 2 * np.cos(0.003))),
    ("reinsch", (1.0, -4 * np.sin(0.002) ** 2, 1.0, 1 - 4 * np.sin(0.002) ** 2)),
    ("jordan", (0.0, 1.0, -1.0, 2.0)),
    ("real", (0.9, 0.3, 0.1, 0.5)),
])
def test_synthetic_linear_steps_are_bounded(name, J):
    outs, res = _synthetic(J, (0.8, 0.6), 300)
    for n, (ball, (v32, ve)) in enumerate(zip(outs, res)):
        m = float(ball.m)
        assert abs(v32 - m) <= float(ball.r), (name, n)
        assert abs(float(ve) - m) <= float(ball.e) * (1 + 1e-9) + 1e-300, (name, n)


def test_nonlinear_or_affine_steps_fall_back_to_componentwise():
    mdl = B.model(FORMATS["float32"], "numpy")
    c = B.Ball(np.array([0.3, 0.7]), np.array([1e-8, 2e-8]), np.array([1e-9, 1e-9]), mdl)
    init = (B.Ball.exact(np.array([0.5, 0.25]), mdl), B.Ball.exact(np.array([0.125, 0.5]), mdl))

    def quadratic(s):
        x, y = s
        return (x * y, y * c), x + y

    def affine(s):
        x, y = s
        return (x * c + 1.0, y), x

    def three(s):
        x, y, z = s
        return (y, z, x * c), x
    for step, ini in ((quadratic, init), (affine, init), (three, init + (init[0],))):
        got = recur.recur(step, ini, 6)
        want = recur.componentwise(step, ini, 6)
        for g, w in zip(got, want):
            assert np.array_equal(g.m, w.m) and np.array_equal(g.r, w.r) and np.array_equal(g.e, w.e)


def test_elementwise_coupling_falls_back():
    # a step that mixes elements (a sum over the scanlines) is linear but not elementwise
    mdl = B.model(FORMATS["float32"], "numpy")
    init = (B.Ball.exact(np.array([0.5, 0.25, 0.75]), mdl), B.Ball.exact(np.array([0.125, 0.5, 0.0]), mdl))

    def mixing(s):
        x, y = s
        return (B.Ball(x.m[::-1], x.r[::-1], x.e[::-1], mdl) * 0.5, y), x
    got = recur.recur(mixing, init, 4)
    want = recur.componentwise(mixing, init, 4)
    assert all(np.array_equal(g.r, w.r) for g, w in zip(got, want))


def test_a_rounding_the_deviation_carries_across_a_power_of_two_is_counted():
    # 0.999 +- 0.002 times 0.9999 may land above 1, where float32 rounds at binade 1 (half
    # an ulp 2^-24), not 1/2: the norm path must bound what the componentwise ball step
    # (whose rounding sees the whole ball) bounds, and it did not while it took the step's
    # rounding at the centre alone (1.99986e-3 against 1.99992e-3)
    mdl = B.model(FORMATS["float32"], "numpy")
    a, b = (B.Ball.exact(np.float64(np.float32(v)), mdl) for v in (0.9999, 0.01))

    def step(c):
        x, y = c
        xn = a * x - b * y
        return (xn, b * x + a * y), xn
    for r in (0.0, 1e-6, 2e-3):
        init = (B.Ball(np.array([0.999]), np.array([r]), np.array([r / 4]), mdl), B.Ball.exact(np.array([0.0]), mdl))
        first = recur.recur(step, init, 1)[0]
        ball = recur.componentwise(step, init, 1)[0]
        assert float(first.r[0]) >= float(ball.r[0]) and float(first.e[0]) >= float(ball.e[0]), r


@settings(max_examples=40, deadline=None)
@given(st.tuples(*[st.floats(-1.2, 1.2)] * 4), st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
       st.floats(0, 0.05), st.sampled_from([-1.0, -0.5, 0.5, 1.0]))
def test_any_carry_in_the_initial_ball_stays_inside(J, x0, rel, t):
    """Numpy's float32 run of a linear step from a point of the initial balls (a computed
    carry the setup may hand over) stays within the bound at every step: the deviation moves
    every operation's value, and with it the binade it is rounded at."""
    mdl = B.model(FORMATS["float32"], "numpy")
    c32 = [np.float32(v) for v in J]
    consts = [B.Ball.exact(np.float64(v), mdl) for v in c32]
    m0 = [np.float64(np.float32(v)) for v in x0]
    r0 = [rel * abs(v) for v in m0]
    start = [np.float32(m + t * r) for m, r in zip(m0, r0)]
    if any(abs(np.float64(s) - m) > r for s, m, r in zip(start, m0, r0)):
        return                                   # the rounded start left the ball: no case
    init = tuple(B.Ball(np.array([m]), np.array([r]), np.array([0.0]), mdl) for m, r in zip(m0, r0))
    outs = recur.recur(_lin_step(*consts), init, 24)
    x, y = start
    for n, ball in enumerate(outs):
        v = x - y
        x, y = c32[0] * x + c32[1] * y, c32[2] * x + c32[3] * y
        if not np.isfinite(float(ball.r[0])):
            break
        assert abs(float(v) - float(ball.m[0])) <= float(ball.r[0]), n


def test_a_step_through_an_operation_the_split_does_not_follow_is_bounded_whole():
    # x / b goes through Ball's division (a plain Ball: its share of J_c delta is not in
    # lin): the step is bounded whole - never below the componentwise ball's bound
    mdl = B.model(FORMATS["float32"], "numpy")
    a, b = (B.Ball.exact(np.float64(np.float32(v)), mdl) for v in (0.75, 1.25))

    def step(c):
        x, y = c
        xn = x * a + y / b
        return (xn, y * a), xn
    init = (B.Ball(np.array([0.999]), np.array([2e-3]), np.array([1e-4]), mdl),
            B.Ball(np.array([0.5]), np.array([1e-3]), np.array([1e-4]), mdl))
    got, ball = recur.recur(step, init, 4), recur.componentwise(step, init, 4)
    for g, w in zip(got, ball):
        assert float(g.r[0]) >= float(w.r[0]) * (1 - 1e-12) and float(g.e[0]) >= float(w.e[0]) * (1 - 1e-12)
