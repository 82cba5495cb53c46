"""The compiled engine of the analysis (accuracy.analysis.compiled): the same bound, traced.

``analysis.bound(..., engine="jit")`` runs the same ball arithmetic as the numpy engine
inside one XLA program. Here it is held to the numpy engine (the reference) and to the
measured error (accuracy.truth) on corner designs on seeds used nowhere else (2900+).
Each configuration compiles once (a recurrence's program takes seconds), so the default
suite runs a few; the whole method x format x arithmetic matrix is marked slow.
"""

import warnings

import numpy as np
import pytest

from accuracy import FORMATS, METHODS, analysis, samples, shade, truth
from accuracy.analysis import compiled, recur

DTYPES = ["float16", "bfloat16", "float32"]
TABLE_METHODS = {"angular"}          # their kernels index a table by the floor of a value


def _design(dtype, seed):
    parts = [samples.corners(dtype, d, 4, seed=seed + i) for i, d in enumerate(samples.CORNERS)]
    na, nb, light = (np.concatenate([p[i] for p in parts]) for i in range(3))
    # and exact zeros: axis-aligned normals and lights (components 0, dot products 0)
    axes = np.array([[[0, 0, 1], [1, 0, 0], [0, 1, 0]], [[1, 0, 0], [0, 1, 0], [0, 0, 1]]], np.float64)
    return (np.concatenate([na, axes[:, 0]]), np.concatenate([nb, axes[:, 1]]),
            np.concatenate([light, axes[:, 2]]))


def _tiny(dtype):
    return 2.0 ** -126 if dtype == "bfloat16" else float(np.finfo(FORMATS[dtype].np_dtype).tiny)


def _check(method, dtype, backend, k=12, seed=2900, **kw):
    na, nb, light = _design(dtype, seed + 10 * DTYPES.index(dtype))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=backend, engine="jit", **kw)
        # the compiled engine carries no affine parts (accuracy.analysis.affine): numpy's
        # engine without them is the same analysis, with them it is as tight or tighter
        ref = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=backend, affine=False, **kw)
        tight = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=backend, **kw)
        got = shade(method, na, nb, light, k, dtype=dtype, backend=backend, **kw).astype(np.float64)
    exact = truth.shade(method, na, nb, light, k, dtype=dtype, backend=backend if kw.get("eps") else None, **kw)
    err = np.abs(got - exact)
    assert not (err > fast).any(), f"{method} {dtype} {backend}: measured error over the compiled bound"
    assert not (err > tight).any(), f"{method} {dtype} {backend}: measured error over the affine bound"
    assert np.all((tight <= ref * (1 + 1e-9) + 1e-300)[np.isfinite(ref)]), "the affine parts loosened the bound"
    # the same analysis: the float64 centres and radii differ in their last bits (XLA contracts
    # and orders some sums otherwise); the numpy engine adds the format's smallest normal after
    # an exact zero whose radius it marks with a float64 subnormal, which XLA may flush
    fin = np.isfinite(ref)
    assert np.array_equal(fin, np.isfinite(fast))
    # never below numpy's by more than 1e-7 of the bound, but after an exact zero (t = 0 / k
    # at n = 0, the dot products of the axis-aligned scanlines) by a few of the format's
    # smallest normals; above it by 1e-5 at most (the centres' wider margins for XLA's library
    # and rewrites, which the acos of a cosine near 1 magnifies at the smallest angles)
    tiny = _tiny(dtype)
    after_zero = (np.arange(ref.shape[-1]) == 0) | (ref < 64 * tiny)
    floor = ref * (1 - 1e-7) - np.where(after_zero, 4 * tiny, 0.0)
    assert np.all((fast >= floor)[fin]), np.max((floor - fast)[fin])
    # (a table index is the floor of a ball: where a wider ball's end crosses an integer, one
    # more entry joins the spread - angular, float32, seed 3920: 11 % at one pixel)
    above = 1.25 if method in TABLE_METHODS else 1 + 1e-5
    assert np.all((fast <= ref * above + 1e-290)[fin]), np.max((fast / ref)[fin])
    return fast, ref


@pytest.mark.parametrize("method, dtype, backend", [
    ("gouraud", "float16", "jax"), ("phong", "bfloat16", "numpy"), ("slerp", "float32", "jax"),
    ("demoivre", "float32", "jax"), ("angular", "float16", "jax"),
    pytest.param("chebyshev", "bfloat16", "numpy", marks=pytest.mark.slow)])
def test_the_compiled_engine_gives_the_numpy_bound(method, dtype, backend, monkeypatch):
    built = []
    program = compiled._program
    monkeypatch.setattr(compiled, "_program", lambda *a: built.append(a[2:]) or program(*a))
    _check(method, dtype, backend)
    assert built == [(False,)]          # linear recurrences: the norm's program only


@pytest.mark.parametrize("method, dtype, setup", [
    ("slerp", "float32", "atan2"), ("slerp", "bfloat16", "halving:3"),
    pytest.param("demoivre", "float16", "halving:3", marks=pytest.mark.slow),
    pytest.param("slerp", "bfloat16", "maclaurin:4", marks=pytest.mark.slow)])
def test_the_compiled_engine_runs_every_setup(method, dtype, setup):
    _check(method, dtype, "jax", setup=setup)


def test_a_step_with_a_constant_runs_the_componentwise_program(monkeypatch):
    # forward differences add a constant a step: recur's check fails inside the program,
    # and the program built with every recurrence componentwise runs, as numpy's loop does
    built = []
    program = compiled._program
    monkeypatch.setattr(compiled, "_program", lambda *a: built.append(a[2:]) or program(*a))
    _check("quadratic", "float32", "numpy")
    assert built == [(False,), (False, True)]



@pytest.mark.slow
@pytest.mark.parametrize("backend", ["numpy", "jax"])
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("method", list(METHODS))
def test_the_compiled_engine_gives_the_numpy_bound_everywhere(method, dtype, backend):
    _check(method, dtype, backend, seed=3900)


def test_the_compiled_engine_follows_the_fallback_branch_and_ragged_k():
    # eps between the design's small angles: some scanlines take the constant fallback
    from accuracy import shading

    k = np.array([1, 5, 12, 3] * 4)
    k = np.concatenate([k, [7, 2]])        # the design's two axis-aligned scanlines
    fast, _ = _check("slerp", "float32", "jax", k=k, eps=1e-3)
    assert (fast[np.arange(13) > k[:, None]] == 0).all() and (fast[np.arange(13) <= k[:, None]] > 0).all()
    na, nb, light = _design("float32", 2900 + 20)
    taken = np.asarray(shading.fallback_taken("slerp", na, nb, light, k, dtype="float32", backend="jax", eps=1e-3))
    assert 0 < taken.sum() < len(k)       # both branches in the batch


def test_float64_point_lights_and_attribution_stay_on_the_numpy_engine():
    from accuracy import PointLight

    na, nb, light = _design("float64", 2990)
    a = analysis.bound("slerp", na, nb, light, 6, dtype="float64", backend="jax", engine="jit")
    b = analysis.bound("slerp", na, nb, light, 6, dtype="float64", backend="jax")
    assert np.array_equal(a, b)          # long double centres: no XLA type for them
    assert compiled.bound("slerp", na, nb, light, 6, dtype="float64") is None
    na, nb, light = _design("float32", 2991)
    att = analysis.bound("slerp", na, nb, light, 6, by_operation=True, engine="jit")
    assert np.array_equal(att.bound, analysis.bound("slerp", na, nb, light, 6))
    pl = PointLight([[0.3, 0.2, 3.0]], [[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]])
    one = dict(method="phong", na=na[:1], nb=nb[:1], light=pl, k=6)
    assert np.array_equal(analysis.bound(**one, engine="jit"), analysis.bound(**one))


def test_an_unknown_engine_is_refused():
    with pytest.raises(ValueError, match="engine"):
        analysis.bound("slerp", [0, 0, 1], [1, 0, 0], [0, 0.6, 0.8], 4, engine="cuda")


def test_a_traced_step_that_is_not_linear_is_reported():
    # recur's checks cannot stop a traced program: they come back as booleans, and where
    # one is false the compiled engine runs its componentwise program
    import jax
    import jax.numpy as jnp

    from accuracy import FORMATS as F
    from accuracy.analysis import ball as B

    model = B.model(F["float32"], "jax")

    def checks_of(step):
        def run(x):
            b = B.Ball.exact(x, model)
            got = []
            token = recur.CHECKS.set(got)
            try:
                out = recur.recur(step, (b, b * 0.5), 4)
            finally:
                recur.CHECKS.reset(token)
            return jnp.all(jnp.stack([jnp.asarray(c) for c in got])), out.m
        with jax.enable_x64(True):
            ok, m = jax.jit(run)(np.array([0.3, 0.7]))
        return bool(ok), np.asarray(m)

    rot = lambda c: ((c[0] * 0.5 - c[1] * 0.25, c[0] * 0.25 + c[1] * 0.5), c[0])   # noqa: E731
    ok, m = checks_of(rot)
    assert ok and m.shape == (4, 2)
    square = lambda c: ((c[0] * c[0], c[1]), c[0])                                   # noqa: E731
    assert not checks_of(square)[0]


def test_xla_float64_functions_are_checked_on_this_cpu():
    # the centres' margin assumes XLA's float64 functions within LIBM_ULPS; measured here
    # against mpmath (jax's records elsewhere: acos 1.384, the others 0.561 or less)
    errs = compiled.xla_libm_errors()
    assert set(errs) == {"acos", "atan2", "cos", "sin", "sqrt", "rsqrt"}
    assert all(0 < v <= compiled.LIBM_ULPS for v in errs.values()), errs
    assert errs["sqrt"] <= 0.5 + 1e-9           # IEEE: correctly rounded


def _numpy_given(monkeypatch, what, module=compiled, **patch):
    na, nb, light = _design("float32", 2990)
    ref = analysis.bound("slerp", na, nb, light, 6, dtype="float32", backend="jax")
    for name, value in patch.items():
        monkeypatch.setattr(module, name, value)
    compiled._built.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match=what):
            got = analysis.bound("slerp", na, nb, light, 6, dtype="float32", backend="jax", engine="jit")
    finally:
        compiled._built.cache_clear()
    assert np.array_equal(got, ref)


def test_a_library_off_its_assumed_ulps_sends_the_call_to_numpy(monkeypatch):
    _numpy_given(monkeypatch, "acos errs by 9 ulps", xla_libm_errors=lambda: {"acos": 9.0, "sqrt": 0.5})


def test_a_divisor_near_zero_sends_the_call_to_numpy(monkeypatch):
    # every divisor gap of a real design is far above 2^-200: a threshold of 2 catches them all
    from accuracy.analysis import radii

    _numpy_given(monkeypatch, "divisor", module=radii, TINY_DIVISOR=2.0)


def test_a_division_inside_a_recurrence_step_is_checked_too():
    # a scan's body collects its own divisor checks and returns them (no tracer leaks out)
    import jax

    from accuracy.analysis import ball as B, radii
    mdl = B.model(FORMATS["float32"], "jax")
    import dataclasses
    mdl = dataclasses.replace(mdl, compiled=True)

    def run(x0, c):
        cb = B.Ball.exact(c, mdl)

        def step(s):
            x, y = s
            return (x / cb, y * cb), x
        checks, lin = [], []
        t1, t2 = radii.DIVISORS.set(checks), recur.CHECKS.set(lin)
        try:
            out = recur.recur(step, (B.Ball.exact(x0, mdl), B.Ball.exact(x0, mdl)), 5)
        finally:
            radii.DIVISORS.reset(t1)
            recur.CHECKS.reset(t2)
        return out.r, jax.numpy.all(jax.numpy.stack(checks))
    with jax.enable_x64(True):
        r, ok = jax.jit(run)(np.array([0.5, 0.25]), np.array([1.5, 1e-70]))
        assert bool(ok) is False                   # 1e-70 is no divisor gap under 2^-200...
        r, ok = jax.jit(run)(np.array([0.5, 0.25]), np.array([1.5, 0.75]))
        assert bool(ok) and np.isfinite(np.asarray(r)).all()
