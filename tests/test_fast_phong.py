"""The fast-Phong methods (duff, bishop-weimer, quadratic, angular:N): costs, models, bounds."""

import numpy as np
import pytest

from accuracy import METHODS, analysis, opcount, samples, shade, truth

FAST = ["duff", "bishop-weimer", "bishop-weimer-start", "quadratic", "angular", "angular:32"]
DTYPES = ["float16", "bfloat16", "float32", "float64"]


def test_registered_through_the_public_path():
    for name in ("duff", "bishop-weimer", "bishop-weimer-start", "quadratic", "angular"):
        assert METHODS[name].public, name


def test_measured_costs():
    assert opcount.per_pixel("duff")["sqrt"] == 1 and opcount.per_pixel("duff")["div"] == 1
    for name in ("bishop-weimer", "bishop-weimer-start", "quadratic"):
        c = opcount.per_pixel(name)
        assert c["add"] == 2 and c["mul"] == 0 and c["div"] == 0 and c["sqrt"] == 0, (name, c)
    c = opcount.per_pixel("angular")
    assert c["trig"] == 0 and c["sqrt"] == 0 and c["div"] == 0


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("method", FAST)
def test_analysis_bound_holds_on_unseen_corners(method, dtype):
    # tests/test_analysis.py's pattern (which runs these methods on its seeds 900+), measured
    # <= bound, on corner designs of their own: seeds 1900+
    parts = [samples.corners(dtype, d, 5, seed=1900 + 10 * DTYPES.index(dtype) + i)
             for i, d in enumerate(samples.CORNERS)]
    na, nb, light = (np.concatenate([p[i] for p in parts]) for i in range(3))
    exact = truth.shade(method, na, nb, light, 12, dtype=dtype)
    for backend in ("numpy", "jax"):
        bound = analysis.bound(method, na, nb, light, 12, dtype=dtype, backend=backend)
        got = shade(method, na, nb, light, 12, dtype=dtype, backend=backend).astype(np.float64)
        assert not (np.abs(got - exact) > bound).any(), (method, dtype, backend)


def test_duff_is_phong_exactly_and_its_rounding_is_small():
    na, nb, light, _ = samples.scanlines(8, seed=71, theta_range=(0.1, 2.5))
    np.testing.assert_array_equal(truth.shade("duff", na, nb, light, 32, dtype="float32"),
                                  truth.shade("phong", na, nb, light, 32, dtype="float32"))
    got = shade("duff", na, nb, light, 32, dtype="float32", backend="numpy").astype(np.float64)
    exact = truth.shade("duff", na, nb, light, 32, dtype="float32")
    assert np.abs(got - exact).max() <= METHODS["duff"].bound("float32", 32, 2.5)


def test_model_errors_against_phong():
    # the model gap (exact method against exact Phong): zero at the interpolation nodes of the
    # quadratic, the midpoint expansion better than the vertex one, and the table's error
    # falling like 1/N to the slerp-Phong gap
    na, nb, light, _ = samples.scanlines(16, seed=72, theta_range=(0.2, 1.0))
    phong = truth.shade("phong", na, nb, light, 16, dtype="float64")
    gap = {m: np.abs(truth.shade(m, na, nb, light, 16, dtype="float64") - phong).max()
           for m in ("quadratic", "bishop-weimer", "bishop-weimer-start", "angular:16", "angular:1024", "slerp")}
    q = truth.shade("quadratic", na, nb, light, 16, dtype="float64")
    np.testing.assert_allclose(q[:, [0, 8, 16]], phong[:, [0, 8, 16]], atol=1e-15)
    assert gap["bishop-weimer"] < gap["bishop-weimer-start"]
    assert gap["angular:1024"] < gap["angular:16"] <= np.pi / 15 / 2 + gap["slerp"]
    assert gap["angular:1024"] <= np.pi / 1023 / 2 + gap["slerp"] + 1e-12


def test_same_refusals_as_the_rest():
    for name in FAST:
        with pytest.raises(ValueError, match="opposite normals"):
            shade(name, [0, 0, 1], [0, 0, -1], [0, 0.6, 0.8], 4)
        with pytest.raises(ValueError, match="k"):
            shade(name, [0, 0, 1], [1, 0, 0], [0, 0.6, 0.8], 0)


def test_exact_curves_are_the_textbook_polynomials():
    # the exact curves (their loops' invariants made once) are the polynomials as their
    # sources write them: Seiler's parabola in Lagrange's form through exact Phong at
    # t = 0, 1/2, 1 (exactly there: exact Phong may be 0 at a node, and so must the curve),
    # Bishop & Weimer's degree-2 Taylor polynomial about t0 (SIGGRAPH 1986) term by term
    from accuracy.methods import bishop_weimer, quadratic
    from accuracy.truth_forms import phong_sample

    ctx = truth.context(160)
    f = {"na": [ctx.mpf(0.6), ctx.mpf(0), ctx.mpf(0.8)], "nb": [ctx.mpf(0), ctx.mpf(1), ctx.mpf(0)],
         "w": [ctx.mpf(0.3), ctx.mpf(-0.4), ctx.mpf(0.5)]}
    k, tol = 37, ctx.mpf(2) ** -150
    p0, pm, p1 = (phong_sample(ctx, f["na"], f["nb"], f["w"], ctx.mpf(t)) for t in (0, 0.5, 1))
    got = quadratic.curve(f, k, ctx)
    assert (got[0], got[k]) == (p0, p1)
    assert quadratic.curve(f, 2 * k, ctx)[k] == pm
    zero = dict(f, nb=[ctx.mpf(1), ctx.mpf(0), ctx.mpf(0)], w=[ctx.mpf(0), ctx.mpf(0.6), ctx.mpf(0.8)])
    assert quadratic.curve(zero, 8, ctx)[8] == 0            # L . Nb = 0: exact Phong is 0 at t = 1
    for n, v in enumerate(got):
        t = ctx.mpf(n) / k
        want = p0 * (1 - t) * (1 - 2 * t) + pm * 4 * t * (1 - t) + p1 * t * (2 * t - 1)
        assert abs(v - want) <= tol, n
    for t0, curve in ((0.5, bishop_weimer.curve_midpoint), (0, bishop_weimer.curve_start)):
        c0, c1, c2 = ctx.taylor(lambda t: phong_sample(ctx, f["na"], f["nb"], f["w"], t), ctx.mpf(t0), 2)
        for n, v in enumerate(curve(f, k, ctx)):
            x = ctx.mpf(n) / k - t0
            want = min(max(c0 + c1 * x + c2 * x ** 2, ctx.mpf(-1)), ctx.mpf(1))
            assert abs(v - want) <= tol, (t0, n)
