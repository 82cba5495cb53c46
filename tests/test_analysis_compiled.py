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


def _design(dtype, seed):
    parts = [samples.corners(dtype, d, 4, seed=seed + i) for i, d in enumerate(samples.CORNERS)]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))


def _tiny(dtype):
    return 2.0 ** -126 if dtype == "bfloat16" else float(np.finfo(FORMATS[dtype].np_dtype).tiny)


def _check(method, dtype, backend, k=12, seed=2900, **kw):
    na, nb, light = _design(dtype, seed + 10 * DTYPES.index(dtype))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=backend, engine="jit", **kw)
        ref = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=backend, **kw)
        got = shade(method, na, nb, light, k, dtype=dtype, backend=backend, **kw).astype(np.float64)
    exact = truth.shade(method, na, nb, light, k, dtype=dtype, backend=backend if kw.get("eps") else None, **kw)
    err = np.abs(got - exact)
    assert not (err > fast).any(), f"{method} {dtype} {backend}: measured error over the compiled bound"
    # the same analysis: the float64 centres and radii differ in their last bits (XLA contracts
    # and orders some sums otherwise); the numpy engine adds the format's smallest normal after
    # an exact zero whose radius it marks with a float64 subnormal, which XLA may flush
    fin = np.isfinite(ref)
    assert np.array_equal(fin, np.isfinite(fast))
    slack = 1e-6 * ref[fin] + 4 * _tiny(dtype)
    assert np.all(np.abs(fast[fin] - ref[fin]) <= slack), np.max(np.abs(fast[fin] - ref[fin]) / ref[fin])
    return fast, ref


@pytest.mark.parametrize("method, dtype, backend", [
    ("gouraud", "float16", "jax"), ("phong", "bfloat16", "numpy"), ("slerp", "float32", "jax"),
    ("demoivre", "float32", "jax"), ("chebyshev", "bfloat16", "numpy"),
    # forward differences add a constant a step: recur's check fails in the program, and
    # the program built componentwise runs, as numpy's loop does
    ("quadratic", "float32", "numpy")])
def test_the_compiled_engine_gives_the_numpy_bound(method, dtype, backend):
    _check(method, dtype, backend)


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
    fast, _ = _check("slerp", "float32", "jax", k=k, eps=1e-3)
    assert (fast[np.arange(13) > k[:, None]] == 0).all() and (fast[np.arange(13) <= k[:, None]] > 0).all()
    na, nb, light = _design("float32", 2900 + 20)
    taken = np.asarray(shading.fallback_taken("slerp", na, nb, light, k, dtype="float32", backend="jax", eps=1e-3))
    assert 0 < taken.sum() < len(k)       # both branches in the batch


def test_float64_and_point_lights_stay_on_the_numpy_engine():
    na, nb, light = _design("float64", 2990)
    a = analysis.bound("slerp", na, nb, light, 6, dtype="float64", backend="jax", engine="jit")
    b = analysis.bound("slerp", na, nb, light, 6, dtype="float64", backend="jax")
    assert np.array_equal(a, b)          # long double centres: no XLA type for them
    assert compiled.bound("slerp", na, nb, light, 6, dtype="float64") is None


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
