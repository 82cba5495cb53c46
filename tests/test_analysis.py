"""The rounding-error analysis (accuracy.analysis): a bound, on inputs nobody tuned it on.

The bound is derived from the code's own operations (ball arithmetic over the pipeline),
not fitted: here it is checked against the measured error (accuracy.truth) on fresh
designs - random scanlines, theta log-uniform from 4u to 30 sqrt(u), theta within 64u
of pi, the light along the tangent Nt - in every format and both arithmetics.
"""

import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from accuracy import FORMATS, METHODS, analysis, samples, shade, truth
from accuracy.analysis import ball as B

DTYPES = ["float16", "bfloat16", "float32", "float64"]


def _check(method, na, nb, light, k, dtype, backend, **kw):
    bound = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=backend, **kw)
    got = shade(method, na, nb, light, k, dtype=dtype, backend=backend, **kw)
    # the values come back in the studied format (every method x format x arithmetic runs
    # here: test_bound_holds_on_unseen_designs)
    assert got.dtype == FORMATS[dtype].np_dtype, (method, dtype, backend, got.dtype)
    got = got.astype(np.float64)
    exact = truth.shade(method, na, nb, light, k, dtype=dtype, backend=backend if kw.get("eps") else None,
                        **kw)
    err = np.abs(got - exact)
    over = err > bound
    assert not over.any(), (f"{method} {dtype} {backend}: {int(over.any(axis=-1).sum())} scanline(s) over; "
                            f"worst err {err[over].max():.3g} against bound {bound[over][np.argmax(err[over])]:.3g}")
    return err, bound


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("method", list(METHODS))
def test_bound_holds_on_unseen_designs(method, dtype):
    # the corner designs on seeds 900+, used nowhere else in the project; one batch
    parts = [samples.corners(dtype, d, 5, seed=900 + 10 * DTYPES.index(dtype) + i)
             for i, d in enumerate(samples.CORNERS)]
    na, nb, light = (np.concatenate([p[i] for p in parts]) for i in range(3))
    for backend in ("numpy", "jax"):
        for k in (1, 12):
            _check(method, na, nb, light, k, dtype, backend)


@pytest.mark.parametrize("backend", ["numpy", "jax"])
@pytest.mark.parametrize("method", ["slerp", "demoivre", "reinsch", "singleton"])
def test_bound_holds_where_the_fitted_one_failed(method, backend):
    # issue 10's case: float32, k = 16, light along Nt, theta log-uniform in [6e-5, 1e-3];
    # the fitted ErrorBound was exceeded by up to 2.16x here (the computed c rounds to 1)
    rng = np.random.default_rng(977)
    theta = np.exp(rng.uniform(np.log(6e-5), np.log(1e-3), 80))
    na, nb, _, _ = samples.scanlines(len(theta), theta, seed=977)
    err, bound = _check(method, na, nb, samples.tangent_light(na, nb), 16, "float32", backend)
    assert np.isfinite(bound).all()


@pytest.mark.parametrize("backend", ["numpy", "jax"])
def test_bound_follows_the_fallback_branch(backend):
    # the eps case of issue 9: the computed theta (9.77e-4) falls under eps = 9.9e-4
    na, nb, light = [0.0, 0.0, 1.0], [np.sin(1e-3), 0.0, np.cos(1e-3)], [0.9, 0.1, 0.4]
    err, bound = _check("demoivre", [na], [nb], [light], 16, "float32", backend, eps=9.9e-4)
    u = FORMATS["float32"].unit_roundoff
    assert bound.max() <= 16 * u          # the constant fallback: a dot product's rounding


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_regular_scanlines_get_finite_bounds(dtype):
    na, nb, light, _ = samples.scanlines(6, seed=931, theta_range=(0.05, np.pi - 0.05))
    for method in METHODS:
        b = analysis.bound(method, na, nb, light, 16, dtype=dtype, backend="numpy")
        assert np.isfinite(b).all(), method
        # zero only where the value is exact: Bishop-Weimer's clamp to [-1, 1] where both the
        # computed and the exact series lie beyond it (the value is then +-1, no error at all)
        zero = b == 0
        if zero.any():
            got = shade(method, na, nb, light, 16, dtype=dtype, backend="numpy")
            assert method.startswith("bishop-weimer") and (np.abs(got[zero].astype(np.float64)) == 1).all(), method


def test_unanalysed_setup_is_refused_by_name():
    with pytest.raises(ValueError, match="setup"):
        analysis.bound("demoivre", [0, 0, 1], [1, 0, 0], [0, 0.6, 0.8], 4, setup="table:16")


@pytest.mark.parametrize("flags", ["--xla_cpu_enable_fast_math=true", "--xla_cpu_enable_fast_math",
                                   "--xla_cpu_enable_fast_math=1", "--xla_cpu_enable_fast_math=True",
                                   "--xla_cpu_enable_fast_math=false --xla_cpu_enable_fast_math=yes",
                                   "--xla_dump_to=/tmp/x  --xla_cpu_enable_fast_min_max=true"])
def test_fast_math_flags_are_refused(monkeypatch, flags):
    monkeypatch.setenv("XLA_FLAGS", flags)
    with pytest.raises(ValueError, match="fast math"):
        analysis.bound("demoivre", [0, 0, 1], [1, 0, 0], [0, 0.6, 0.8], 4, backend="jax")
    with pytest.raises(ValueError, match="fast math"):     # the compiled analysis is an XLA program
        analysis.bound("demoivre", [0, 0, 1], [1, 0, 0], [0, 0.6, 0.8], 4, backend="numpy", engine="jit")


@pytest.mark.parametrize("flags, want", [
    ("", None), ("--xla_cpu_enable_fast_math=false", False), ("--xla_cpu_enable_fast_math=0", False),
    ("--xla_cpu_enable_fast_math=NO", False), ("--xla_cpu_enable_fast_math_x=true", None),
    ("--xla_cpu_enable_fast_math=true --xla_cpu_enable_fast_math=false", False),
    ("--xla_cpu_enable_fast_math=maybe", True)])
def test_xla_flags_are_read_as_absl_reads_them(flags, want):
    assert analysis.xla_flag("xla_cpu_enable_fast_math", flags) is want


def test_a_bound_of_values_computed_off_the_cpu_is_refused(monkeypatch):
    import jax

    monkeypatch.setattr(jax, "default_backend", lambda: "gpu")
    with pytest.raises(ValueError, match="CPU"):
        analysis.bound("demoivre", [0, 0, 1], [1, 0, 0], [0, 0.6, 0.8], 4, backend="jax")
    # numpy's values, and the compiled analysis (its own program on the CPU), are not refused
    analysis.bound("demoivre", [0, 0, 1], [1, 0, 0], [0, 0.6, 0.8], 4, backend="numpy")


OPS = st.sampled_from(["add", "sub", "mul", "div"])


@given(st.sampled_from(DTYPES), st.lists(st.tuples(OPS, st.floats(-2, 2), st.floats(-2, 2)),
                                         min_size=1, max_size=6))
def test_ball_contains_the_numpy_result_and_the_exact_value(dtype, chain):
    """A chain x <- x op c of numpy operations in the format: the ball holds both the value
    numpy computes and the exact one (mpmath at 300 bits), within r and e respectively."""
    fmt = FORMATS[dtype]
    mdl = B.model(fmt, "numpy")
    ctx = mpmath.mp.clone()
    ctx.prec = 300
    x0 = float(np.asarray(0.75).astype(fmt.np_dtype))
    xb, xn, xe = B.Ball.exact(x0, mdl), np.asarray(x0).astype(fmt.np_dtype), ctx.mpf(x0)
    for op, a, _ in chain:
        c = float(np.asarray(a).astype(fmt.np_dtype))
        if op == "div" and abs(c) < 0.25:
            continue
        cb, cn, ce = B.Ball.exact(c, mdl), np.asarray(c).astype(fmt.np_dtype), ctx.mpf(c)
        if op == "add":
            xb, xn, xe = xb + cb, xn + cn, xe + ce
        elif op == "sub":
            xb, xn, xe = xb - cb, xn - cn, xe - ce
        elif op == "mul":
            xb, xn, xe = xb * cb, xn * cn, xe * ce
        else:
            xb, xn, xe = xb / cb, xn / cn, xe / ce
    # the centre exactly (a long double for the float64 format: ball.Model.centre)
    num, den = xb.m[()].as_integer_ratio()
    m = ctx.mpf(num) / den
    assert abs(ctx.mpf(float(xn)) - m) <= float(xb.r)
    assert abs(m - xe) <= float(xb.e) * (1 + 1e-12)


def test_bounds_study_counts_no_case_over_the_bound(tmp_path):
    # the study behind paper/bounds.md, on part of its quick grid
    from accuracy.sweep.runner import run
    from accuracy.studies import bounds

    table = run("bounds", tmp_path / "out", quick=True, workers=0, progress=False,
                select={"method": {"demoivre", "gouraud"}, "dtype": {"float16"}})
    s = bounds.summarize(table)
    assert set(s.method) == {"demoivre", "gouraud"} and (s.cases > 0).all()
    assert (s.over == 0).all()
    assert (s.median_tightness >= 1).all()     # a bound is never below what happens


def test_a_declared_floor_is_added_where_a_value_may_be_subnormal_and_only_there():
    """jax's float64 atan2 returns -pi for a subnormal y > 0 and x < 0 (its declared floor,
    8, says so: ``libm.declared_abs_floor``). Where an argument's ball reaches the subnormals
    the floor is in the radius and covers what XLA computes; where every argument and the
    result are normal it is not, and the radius is the declared ulps' (angular's float64
    jax bound was once about 3 on every scanline, the floor everywhere)."""
    import jax
    import jax.numpy as jnp
    from accuracy import libm

    assert libm.declared_abs_floor("atan2", "float64", "jax") >= 2 * np.pi
    mdl = B.model(FORMATS["float64"], "jax")
    sub = 2.0 ** -1060
    y = B.Ball(np.array([sub, 0.5, 0.5, 1e-300]), np.array([0.0, 1e-16, 1e-16, 1e-300]), np.zeros(4), mdl)
    x = B.Ball(np.array([-1.0, -1.0, 0.25, 1.0]), np.array([0.0, 1e-16, 1e-16, 1e-16]), np.zeros(4), mdl)
    a = B.atan2(y, x)
    with jax.enable_x64(True):
        got = np.asarray(jax.jit(jnp.arctan2)(jnp.asarray(y.m.astype(np.float64)), jnp.asarray(x.m.astype(np.float64))))
    exact = [float(mpmath.atan2(mpmath.mpf(float(v)), mpmath.mpf(float(w)))) for v, w in zip(y.m, x.m)]
    assert abs(got[0] - exact[0]) <= a.r[0] + 1e-12                 # whatever XLA returns there
    assert a.r[0] >= 8 and a.r[3] >= 8                              # y's ball meets the subnormals
    assert a.r[1] < 1e-14 and a.r[2] < 1e-14                       # normal: the ulps, no floor


def test_atan2_across_its_branch_cut_spans_the_whole_range():
    # y's ball holds 0 and x < 0: atan2 may be near pi or near -pi (numpy: atan2(+-1e-7, -1))
    mdl = B.model(FORMATS["float32"], "numpy")
    x = B.Ball.exact(np.array([-1.0, -1.0, -1.0, 1.0]), mdl)
    y = B.Ball(np.array([1e-7, 0.0, 1e-3, 1e-7]), np.array([2e-7, 0.0, 2e-7, 2e-7]), np.zeros(4), mdl)
    a = B.atan2(y, x)
    lo = np.arctan2(y.m - y.r, x.m)
    assert abs(lo[0] - a.m[0]) > 6 and a.r[0] >= abs(lo[0] - a.m[0])        # -pi against +pi
    assert a.r[1] >= 2 * np.pi                                              # a signed zero picks the side
    assert a.r[2] < 1e-5 and a.r[3] < 1e-5           # off the cut: the slope bound and the declared ulps
