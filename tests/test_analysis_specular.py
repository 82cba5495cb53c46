"""The derived bound of the Blinn specular term max(0, H.N)^shininess (``analysis.bound``
with ``view`` and ``shininess``): sound against mpmath on designs the analysis was not
tuned on, its exponent the one each backend computes with, its limits refused by name."""

import warnings

import numpy as np
import pytest

from accuracy import DTYPES, METHODS, analysis, libm, samples, shade, truth
from accuracy.analysis import ball as B
from accuracy.dtypes import FORMATS


def _design(dtype, seed, n=4):
    """Random scanlines and small-angle ones; views random, and a third of them set so that
    H lies near a normal facing the light (the highlight, where x^s is near 1: ``samples.views``)."""
    parts = [samples.corners(dtype, d, n, seed=seed + i) for i, d in enumerate(("random", "small", "near_pi"))]
    na, nb, light = (np.concatenate([p[j] for p in parts]) for j in range(3))
    return na, nb, light, samples.views(na, nb, light, seed=seed + 7)[0]


def _over(method, dtype, backend, shininess, k, seed, n=4):
    na, nb, light, view = _design(dtype, seed, n)
    kw = dict(dtype=dtype, backend=backend, view=view, shininess=shininess)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = analysis.bound(method, na, nb, light, k, **kw)
        got = shade(method, na, nb, light, k, **kw).astype(np.float64)
    exact = np.asarray(truth.shade(method, na, nb, light, k, **kw), np.float64)
    err = np.abs(got - exact)
    return err, b


@pytest.mark.parametrize("dtype", DTYPES)
def test_every_method_specular_bound_holds(dtype):
    """Every method, both arithmetics, shininess 16, k = 8: measured <= derived everywhere
    (fresh seeds: no bound was fitted here)."""
    failures = []
    for method in METHODS:
        for backend in ("numpy", "jax"):
            err, b = _over(method, dtype, backend, 16.0, 8, seed=31000 + 10 * DTYPES.index(dtype), n=2)
            if (err > b).any():
                i = np.unravel_index(np.argmax(err / b), err.shape)
                failures.append(f"{method}/{backend}: err {err[i]:.3g} > bound {b[i]:.3g} at {i}")
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("shininess", [2.0 ** -4, 1.0, 7.3, 200.0, 4096.0])
@pytest.mark.parametrize("dtype", ["bfloat16", "float32"])
def test_specular_bound_holds_over_the_exponents_measured(dtype, shininess):
    """The measured range's ends, an exponent no format holds (7.3 is rounded), a large one."""
    for method in ("slerp", "phong", "demoivre", "gouraud"):
        for backend in ("numpy", "jax"):
            err, b = _over(method, dtype, backend, shininess, 8, seed=32000, n=2)
            assert (err <= b).all(), (method, backend, float(np.max(err / b)))


def test_a_bound_is_not_far_above_the_error():
    """Not only sound: float32, numpy, shininess 16, the scanlines with a nonzero error: the
    median bound / measured is below 60. The threshold was set on seed 33000 with 12
    scanlines (slerp 10, phong 10, De Moivre 13), and on a fresh seed that sample was too
    small for a median (33500: De Moivre 74, from 8 scanlines); with 48 (31-32 with an
    error) seeds 33500 and 33600 gave slerp 26 and 18, De Moivre 35 and 15. The test runs on
    seed 33700, which was not looked at before the threshold and the size were fixed (it
    gave slerp 21, phong 10, De Moivre 20; over 120 more seeds an audit found at most 50
    for slerp and 58 for De Moivre: a guard against a bound gone loose, near its edge). With
    the highlight views of ``samples.views`` made to face the light (2026-12-25; before, two
    thirds of the "highlights" had H.N <= 0): slerp 20, phong 10, De Moivre 23."""
    for method in ("slerp", "phong", "demoivre"):
        err, b = _over(method, "float32", "numpy", 16.0, 16, seed=33700, n=16)
        some = err.max(axis=-1) > 0
        ratio = b[some].max(axis=-1) / err[some].max(axis=-1)
        assert some.sum() >= 24 and np.median(ratio) < 60, (method, np.median(ratio), ratio)


def test_both_backends_raise_to_the_exponent_the_format_holds():
    """shade rounds the shininess to the format once and passes it as a scalar of the format:
    a Python float would reach jax's program as float32 first and ml_dtypes' bfloat16 power
    through float32 (s = 1 + 2^-8 + 2^-30 is then 1, where the format holds 1 + 2^-7). Both
    backends give the values of the once-rounded exponent, and the bound covers them."""
    import ml_dtypes

    s = 1 + 2.0 ** -8 + 2.0 ** -30
    held = float(np.asarray(s).astype(ml_dtypes.bfloat16))
    assert held == 1 + 2.0 ** -7
    na, nb, light, view = _design("bfloat16", 34000)
    for backend in ("numpy", "jax"):
        kw = dict(dtype="bfloat16", backend=backend, view=view)
        a = shade("phong", na, nb, light, 8, shininess=s, **kw)
        assert np.array_equal(a, shade("phong", na, nb, light, 8, shininess=held, **kw)), backend
        assert not np.array_equal(a, shade("phong", na, nb, light, 8, shininess=1.0, **kw)), backend
        err, b = _over("phong", "bfloat16", backend, s, 8, seed=34000)
        assert (err <= b).all(), backend


def test_truth_takes_the_exponent_the_method_sees():
    na, nb, light = [0.0, 0.6, 0.8], [0.8, 0.0, 0.6], [0.48, 0.64, 0.6]
    view = [0.0, 0.0, 1.0]
    a = truth.shade("slerp", na, nb, light, 4, dtype="float16", view=view, shininess=7.3)
    b = truth.shade("slerp", na, nb, light, 4, dtype="float16", view=view, shininess=float(np.float16(7.3)))
    assert np.array_equal(a, b) and float(np.float16(7.3)) != 7.3


def test_exponents_outside_the_measured_range_are_refused_by_name():
    na, nb, light, view = [0.0, 0.6, 0.8], [0.8, 0.0, 0.6], [0.48, 0.64, 0.6], [0.0, 0.0, 1.0]
    for s in (2.0 ** -5, 5000.0):
        with pytest.raises(ValueError, match="shininess"):
            analysis.bound("slerp", na, nb, light, 4, view=view, shininess=s)


def test_a_point_light_with_a_view_is_refused():
    from accuracy import PointLight

    with pytest.raises(ValueError, match="view"):
        analysis.bound("slerp", [0.0, 0.6, 0.8], [0.8, 0.0, 0.6],
                       PointLight([0.0, 0.0, 5.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 4,
                       view=[0.0, 0.0, 1.0], shininess=8.0, dtype="float32")


def test_the_power_is_attributed_by_name():
    att = analysis.attribute("slerp", [0.0, 0.6, 0.8], [0.8, 0.0, 0.6], [0.48, 0.64, 0.6], 4,
                             view=[0.0, 0.0, 1.0], shininess=16.0)
    labels = set(att.parts)
    assert "the specular power max(0, H.N)^shininess" in labels
    assert "the half vector's sum L + V" in labels
    assert abs(sum(att.shares().values()) - 1) < 1e-9


def test_a_flushed_base_costs_the_power_at_most_the_smallest_normal_when_s_is_at_least_1():
    """jax's pow reads a subnormal base as 0: x^(1/16) of one errs by up to 2^-8, x^s with s >= 1
    by at most the smallest normal (measured: ``libm.declared_abs_floor_exponent_ge_1``). A ball
    about 0 gets the small floor with s = 16 and the large one with s = 1/16."""
    mdl = B.model(FORMATS["float32"], "jax")
    x = B.maximum(B.Ball(np.array([0.0]), np.array([1e-3]), np.array([1e-3]), mdl), 0.0)
    assert libm.declared_abs_floor("pow", "float32", "jax") >= 2.0 ** -9
    assert (x ** 16.0).r[0] < 1e-30
    assert (x ** (2.0 ** -4)).r[0] >= 2.0 ** -9
    # a ball wholly below 0 is exactly 0 after max(., 0): no radius at all
    z = B.maximum(B.Ball(np.array([-0.5]), np.array([1e-3]), np.array([1e-3]), mdl), 0.0)
    assert z.r[0] == 0 and z.e[0] == 0 and (z ** 16.0).r[0] == 0


def test_the_highlight_views_put_h_near_a_normal_facing_the_light():
    """``samples.views``: at a highlight (L.n* > 0 for the normal n* among Na, Nb and their mid
    normal that faces the light most) the half vector (L + V) / |L + V| lies within the
    spread, 0.05, of n* (H.n* >= 1 / sqrt(1 + 0.05^2)); the rest are uniform; bad shapes and
    counts are refused by name."""
    for design in samples.CORNERS:
        na, nb, light, _ = samples.corners("float32", design, 60, seed=35000)
        v, at = samples.views(na, nb, light, seed=35001)
        np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, rtol=1e-12)
        cand = np.stack([na, nb, (na + nb) / np.linalg.norm(na + nb, axis=1, keepdims=True)], axis=1)
        facing = np.einsum("nij,nj->ni", cand, light).max(axis=1) > 0
        assert not at[20:].any() and (at[:20] == facing[:20]).all() and at.any(), design
        h = light + v
        h /= np.linalg.norm(h, axis=1, keepdims=True)
        near = np.einsum("nij,nj->ni", cand, h).max(axis=1)
        # (within 1e-5: where L.n* is small, L + V cancels - near_pi: 3e-6)
        assert (near[at] >= 1 / np.sqrt(1 + 0.05 ** 2) - 1e-5).all(), design
        # the shininess-512 term is near 1 at the highlight's own normal: x^512 >= 0.5
        assert (near[at] ** 512 >= 0.5).all(), design
    with pytest.raises(ValueError, match="light"):
        samples.views(na, nb, light[:3], seed=1)
    with pytest.raises(ValueError, match="highlights"):
        samples.views(na, nb, light, seed=1, highlights=61)


def test_phong_under_jax_near_pi_at_a_highlight():
    """The bounds sweep's specular block (full form, 2026-12-25) found Phong under jax over
    its bound: near_pi, seed 4034, k = 64, float32 and float64, at highlights, measured 1.71x
    the bound; the signed symbols of N(t) assumed one rounding of it in all its uses, which
    XLA does not give (``BallOps.shared``: numpy only now). Four of those scanlines, s = 4:
    1.75x on the previous code, 0.29 now."""
    na, nb, light, _ = samples.corners("float32", "near_pi", 200, seed=4034)
    view, at = samples.views(na, nb, light, seed=4041)
    i = [39, 44, 51, 59]
    assert at[i].all()
    kw = dict(dtype="float32", backend="jax", view=view[i], shininess=4.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = analysis.bound("phong", na[i], nb[i], light[i], 64, **kw)
        got = shade("phong", na[i], nb[i], light[i], 64, **kw).astype(np.float64)
    err = np.abs(got - np.asarray(truth.shade("phong", na[i], nb[i], light[i], 64, **kw), np.float64))
    assert (err <= b).all() and err.max() > 0, float(np.max(err / np.maximum(b, 1e-300)))
