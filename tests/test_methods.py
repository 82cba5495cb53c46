"""The methods themselves: measured costs, the specular term, fallbacks, batches."""

import numpy as np
import pytest

from accuracy import METHODS, opcount, samples, shade, shade_terms, truth


def test_demoivre_costs_what_the_paper_claims():
    # Hast et al. 2003, sec. 3: "six multiplications" per pixel, no division, square
    # root or trigonometric call - measured from the jaxpr of the traced kernel
    cost = opcount.per_pixel("demoivre")
    assert cost["mul"] == 6 and cost["div"] == 0 and cost["sqrt"] == 0 and cost["trig"] == 0
    assert cost["add"] == 3        # 2 in the complex product, 1 in the dot product


@pytest.mark.parametrize("name", [n for n, m in METHODS.items() if m.claimed_cost])
def test_claimed_costs(name):
    cost = opcount.per_pixel(name)
    for key, claimed in METHODS[name].claimed_cost.items():
        assert cost[key] == claimed, (name, key, cost)


def test_direct_methods_pay_for_their_trig_and_roots():
    assert opcount.per_pixel("slerp")["trig"] == 2         # a cosine and a sine a pixel
    assert opcount.per_pixel("phong")["sqrt"] == 1
    assert opcount.per_pixel("phong")["div"] >= 1


def test_every_recurrence_runs_as_a_recurrence():
    # the recurrences take no trig call per pixel: they never evaluate cos(n phi) directly
    for name, m in METHODS.items():
        if m.recurrence:
            cost = opcount.per_pixel(name)
            assert cost["trig"] == 0 and cost["sqrt"] == 0 and cost["div"] == 0, name


@pytest.mark.parametrize("backend", ["jax", "numpy"])
@pytest.mark.parametrize("name", list(METHODS))
def test_specular_from_the_same_z(backend, name):
    na, nb, light, theta = samples.scanlines(6, seed=2, theta_range=(0.1, 3.0))
    view = samples.sphere(np.random.default_rng(1), 6)
    terms = shade_terms(name, na, nb, light, 32, dtype="float64", backend=backend, view=view, shininess=16)
    exact_d, exact_s = truth.shade_terms(name, na, nb, light, 32, dtype="float64", view=view, shininess=16)
    bound = METHODS[name].bound("float64", 32, theta)
    assert (np.abs(terms.diffuse - exact_d).max(-1) <= bound).all()
    # the power s multiplies the relative error by at most s
    assert (np.abs(terms.specular - exact_s).max(-1) <= 16 * bound).all()
    spec_only = shade(name, na, nb, light, 32, dtype="float64", backend=backend, view=view, shininess=16)
    np.testing.assert_array_equal(spec_only, terms.specular)
    assert (terms.specular >= 0).all()


def test_gouraud_specular_lerps_vertex_highlights():
    na, nb, light, _ = samples.scanlines(3, seed=8)
    view = np.tile([0.0, 0.0, 1.0], (3, 1))
    s = shade("gouraud", na, nb, light, 8, dtype="float64", view=view, shininess=4)
    t = np.linspace(0, 1, 9)
    np.testing.assert_allclose(s, (1 - t) * s[:, :1] + t * s[:, -1:], atol=1e-15)


@pytest.mark.parametrize("fallback", ["constant", "gouraud", "phong"])
@pytest.mark.parametrize("backend", ["jax", "numpy"])
def test_fallback_below_eps(fallback, backend):
    theta = np.array([1e-4, 0.5])
    na, nb, light, _ = samples.scanlines(2, theta, seed=4)
    got = shade("demoivre", na, nb, light, 16, dtype="float32", backend=backend, eps=1e-3, fallback=fallback)
    if fallback == "constant":
        # the paper's Z = (1, 0): Ia all along the scanline
        assert (got[0] == got[0, 0]).all()
    else:
        ref = shade(fallback, na[:1], nb[:1], light[:1], 16, dtype="float32", backend=backend)
        # numpy rounds every operation: bit for bit; XLA fuses the select with the
        # fallback's arithmetic differently, so its multiply-adds may round differently
        tol = 0 if backend == "numpy" else METHODS[fallback].bound("float32", 16, theta[:1])[0]
        np.testing.assert_allclose(got[:1], ref, rtol=0, atol=tol)
    plain = shade("demoivre", na[1:], nb[1:], light[1:], 16, dtype="float32", backend=backend)
    tol = 0 if backend == "numpy" else METHODS["demoivre"].bound("float32", 16, theta[1:])[0]
    np.testing.assert_allclose(got[1:], plain, rtol=0, atol=tol)
    exact = truth.shade("demoivre", na, nb, light, 16, dtype="float32", eps=1e-3, fallback=fallback,
                        backend=backend)
    assert np.abs(got - exact).max() < 1e-5


def test_identical_normals_give_constant_without_nan():
    for name in METHODS:
        got = shade(name, [0.3, 0.4, 0.5], [0.3, 0.4, 0.5], [0, 0.6, 0.8], 16, dtype="float32")
        assert np.isfinite(got).all()
        np.testing.assert_allclose(got, got[0], atol=1e-6)


@pytest.mark.parametrize("backend", ["jax", "numpy"])
def test_per_scanline_k(backend):
    na, nb, light, _ = samples.scanlines(3, seed=6)
    ks = np.array([4, 9, 1])
    got = shade("demoivre", na, nb, light, ks, dtype="float32", backend=backend)
    assert got.shape == (3, 10)
    for i, k in enumerate(ks):
        one = shade("demoivre", na[i], nb[i], light[i], int(k), dtype="float32", backend=backend)
        np.testing.assert_allclose(got[i, : k + 1], one, rtol=0, atol=2e-7)
        assert (got[i, k + 1:] == 0).all()
    exact = truth.shade("demoivre", na, nb, light, ks, dtype="float32")
    assert np.abs(got - exact).max() < 1e-5


def test_broadcasting_shapes():
    na = samples.sphere(np.random.default_rng(0), 4).reshape(2, 2, 3)
    got = shade("slerp", na, [1.0, 0, 0], [0, 0, 1.0], 5)
    assert got.shape == (2, 2, 6)
    assert got.dtype == np.float32


# the result's dtype is the studied format: held for every method x format x arithmetic
# where the derived bound is (tests/test_analysis.py::test_bound_holds_on_unseen_designs)


def test_arithmetics_differ_only_by_rounding():
    # jax-jit (fused multiply-adds) and numpy (every operation rounded) compute the same
    # formula: in float64 they agree to within the declared bounds, yet not bit for bit
    na, nb, light, theta = samples.scanlines(32, seed=12)
    for name, m in METHODS.items():
        a = shade(name, na, nb, light, 256, dtype="float64", backend="jax")
        b = shade(name, na, nb, light, 256, dtype="float64", backend="numpy")
        assert (np.abs(a - b).max(-1) <= 2 * m.bound("float64", 256, theta)).all(), name


def test_normals_are_eq_24():
    na, nb, light, _ = samples.scanlines(4, seed=3)
    n = __import__("accuracy").normals("demoivre", na, nb, 8, dtype="float64")
    assert n.shape == (4, 9, 3)
    np.testing.assert_allclose(n[:, 0], na, atol=1e-15)
    np.testing.assert_allclose(n[:, -1], nb, atol=1e-13)
    # shading with the light is the dot product of the light with these normals
    i = shade("demoivre", na, nb, light, 8, dtype="float64")
    np.testing.assert_allclose(np.einsum("snj,sj->sn", n, light), i, atol=1e-14)
    with pytest.raises(ValueError, match="no normal"):
        __import__("accuracy").normals("gouraud", na, nb, 8)
