"""Error-bound regression: every method, format and arithmetic against its closed form.

The bounds are derived, not fitted (``accuracy.methods._bound.ClosedBound``; each
method's ``bound_terms``, derived in paper/bounds.md): named terms from the operations
the code performs. Here they are held above the measured error on designs nobody
tuned anything on (fresh seeds, the corners of ``samples.corners``: theta from 4u to
30 sqrt(u), within 64u of pi, the light along Nt), the typical growth exponent is
fitted as diffrax checks a solver's order, and a few fixed configurations record the
bound itself, so that a kernel change which makes the bound grow fails.
"""

import numpy as np
import pytest

from accuracy import DTYPES, FORMATS, METHODS, analysis, samples, shade, truth
from accuracy.dtypes import resolve as resolve_dtype
from accuracy.samples import rounded_theta
from accuracy.methods import _bound

BACKENDS = ("numpy", "jax")


def exact_curve(cache, name, dtype, k, design):
    """Truth for the design; the slerp family shares one curve (test_truth proves it)."""
    m = METHODS[name]
    curve = m.ideal
    key = (curve, dtype, k, design)
    if key not in cache:
        na, nb, light, _ = DESIGNS[design](dtype)
        cache[key] = truth.shade(curve, na, nb, light, k, dtype=dtype)
    return cache[key]


def _corners(dtype, seed):
    parts = [samples.corners(dtype, d, 4, seed=seed) for d in samples.CORNERS]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(4))


DESIGNS = {
    # seeds no bound was ever set from
    "corners": lambda dtype: _corners(dtype, 2027),
    "regular": lambda dtype: samples.scanlines(16, seed=21, theta_range=(0.05, np.pi - 0.05)),
}


KS = (1, 16, 256)


# every k of KS in one call per method and arithmetic (a k per scanline: one compiled
# program, not one a k); k = 4096 alone under `slow`: there the truth of Gouraud and Phong
# alone takes seconds
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("ks", [KS, pytest.param((4096,), marks=pytest.mark.slow)], ids=["k1-16-256", "k4096"])
def test_closed_form_holds_on_unseen_corners(truth_cache, dtype, ks):
    na, nb, light, _ = DESIGNS["corners"](dtype)
    theta = rounded_theta(na, nb, dtype)
    s = len(theta)
    kk = np.repeat(np.asarray(ks, np.int64), s)
    failures = []

    def shaded(name, backend, k):
        """(computed, bound) at k; None where the method refused a non-finite value, whose
        bound must then say so too (not finite, or past 1)."""
        bound = METHODS[name].bound(dtype, k, theta, backend=backend)
        try:
            got = shade(name, na, nb, light, k, dtype=dtype, backend=backend).astype(np.float64)
        except ValueError as exc:         # a diverging recurrence says so: its bound must too
            assert "non-finite" in str(exc)
            assert not np.isfinite(bound).all() or (bound > 1).any(), (name, backend, k)
            return None
        return got, bound

    for name, m in METHODS.items():
        for backend in BACKENDS:
            try:
                tiled = [np.tile(a, (len(ks), 1)) for a in (na, nb, light)]
                got_all = shade(name, *tiled, kk, dtype=dtype, backend=backend).astype(np.float64)
                runs = [(got_all[j * s:(j + 1) * s, :k + 1], m.bound(dtype, k, theta, backend=backend))
                        for j, k in enumerate(ks)]
            except ValueError:            # some k diverged: each k on its own, as the refusal says
                runs = [shaded(name, backend, k) for k in ks]
            for k, run in zip(ks, runs):
                if run is None:
                    continue
                got, bound = run
                err = np.abs(got - exact_curve(truth_cache, name, dtype, k, "corners")).max(axis=-1)
                if (err > bound).any():
                    i = int(np.argmax(err / bound))
                    failures.append(f"{name}/{backend} k={k}: scanline {i} theta={theta[i]:.3g} "
                                    f"err={err[i]:.3g} > bound {bound[i]:.3g}")
    assert not failures, "\n".join(failures)


# Recorded bounds (u of the format) at fixed configurations: the closed form's value, as
# derived; not fitted to any measurement. Two values a configuration: with the library
# functions at their measured errors (the implementation measured: accuracy/data/
# libm_errors.json), and at the documented worst cases + 1 ulp (any other implementation).
# A change that moves a bound by more than 1 % either way fails here: a growth is a kernel
# or setup made less accurate, a fall a derivation changed; either is re-recorded on
# purpose. Re-recorded on 2026-12-24 (the earlier values mixed the two paths: demoivre's
# 6163.85 u was the unmeasured one); the jax rows again on 2026-12-25, when the closed forms
# took XLA's division rewrites (``Consts.quotient``: n * (1 / k), v * rsqrt(v.v)).
RECORDED = {
    # (method, dtype, backend, k, theta): (bound / u measured, bound / u unmeasured)
    ("gouraud", "float32", "numpy", 16, 1.0): (14.00, 14.00),
    ("phong", "float32", "jax", 16, 1.0): (30.67, 38.52),
    ("slerp", "float32", "numpy", 16, 1.0): (65.35, 87.82),
    ("demoivre", "float32", "jax", 1024, 1.0): (4146.94, 6223.82),
    ("chebyshev", "float64", "numpy", 64, 0.5): (28331.63, 48817.86),
    ("reinsch", "float32", "jax", 1024, 1.0): (1661.68, 1699.59),
    ("singleton", "float32", "numpy", 1024, 1.0): (1513.94, 1529.30),
    # recorded on 2026-12-25: every method has one
    ("demoivre-prefix", "float32", "jax", 1024, 1.0): (4146.94, 6223.82),
    ("demoivre-blocked", "float32", "numpy", 1024, 1.0): (5903.08, 13221.48),
    ("duff", "float32", "jax", 64, 1.0): (691.37, 772.85),
    ("bishop-weimer", "float32", "numpy", 64, 1.0): (770.75, 770.75),
    ("bishop-weimer-start", "float64", "jax", 64, 1.0): (1214.52, 1214.52),
    ("quadratic", "float32", "jax", 16, 1.0): (1394.97, 1662.79),
    ("angular", "float32", "numpy", 16, 1.0): (207048.33, 207065.94),
}

# Recorded per-pixel bounds (``accuracy.analysis.bound``, numpy's engine with its symbols):
# the largest over the samples, in u of the format, of one fixed scanline given exactly
# (PIXEL_SCANLINE: theta = acos(0.48) = 1.07, the light off both normals), with the library
# functions at the data file's first measurement (``_libm_as``). Derived by the analysis of
# the kernels' code, not fitted; recorded on 2026-12-25 (commit after ad99dc5). A kernel,
# setup or analysis change that moves one by more than 1 % fails here: re-record on purpose.
PIXEL_SCANLINE = (np.array([0.0, 0.6, 0.8]), np.array([0.8, 0.0, 0.6]), np.array([0.48, 0.64, 0.6]))
PIXEL_RECORDED = {
    # (method, dtype, backend, k): max bound / u
    ("gouraud", "float32", "numpy", 16): 8.014,
    ("gouraud", "float32", "jax", 16): 14.830,
    ("gouraud", "bfloat16", "jax", 8): 11.317,
    ("gouraud", "float64", "numpy", 64): 8.034,
    ("phong", "float32", "numpy", 16): 6.930,
    # jax: N(t) without its signed symbols since 2026-12-25 (BallOps.shared, numpy only: a
    # soundness fix; 6.930 and 7.382 before, a bound the specular block found exceeded).
    # Every jax row re-recorded later that day, when the analysis took XLA's division
    # rewrites (ball.Model.quotient_slack: x * (1 / y), x * rsqrt(z) within its 1.75 ulps in
    # float32): phong 11.362 -> 24.385, slerp 15.450 -> 30.213, gouraud 8.014 -> 14.830
    ("phong", "float32", "jax", 16): 24.385,
    ("phong", "bfloat16", "jax", 8): 16.489,
    ("phong", "float64", "numpy", 64): 7.041,
    ("slerp", "float32", "numpy", 16): 14.544,
    ("slerp", "float32", "jax", 16): 30.213,
    ("slerp", "bfloat16", "jax", 8): 21.727,
    ("slerp", "float64", "numpy", 64): 17.634,
    ("demoivre", "float32", "numpy", 16): 60.372,
    ("demoivre", "float32", "jax", 16): 68.934,
    ("demoivre", "bfloat16", "jax", 8): 45.208,
    ("demoivre", "float64", "numpy", 64): 248.554,
    ("demoivre-prefix", "float32", "numpy", 16): 69.251,
    ("demoivre-prefix", "float32", "jax", 16): 65.773,
    ("demoivre-prefix", "bfloat16", "jax", 8): 40.472,
    ("demoivre-prefix", "float64", "numpy", 64): 330.609,
    ("demoivre-blocked", "float32", "numpy", 16): 74.474,
    ("demoivre-blocked", "float32", "jax", 16): 80.795,
    ("demoivre-blocked", "bfloat16", "jax", 8): 51.047,
    ("demoivre-blocked", "float64", "numpy", 64): 349.143,
    ("chebyshev", "float32", "numpy", 16): 995.693,
    ("chebyshev", "float32", "jax", 16): 1066.777,
    ("chebyshev", "bfloat16", "jax", 8): 390.800,
    ("chebyshev", "float64", "numpy", 64): 18790.357,
    ("reinsch", "float32", "numpy", 16): 48.673,
    ("reinsch", "float32", "jax", 16): 85.494,
    ("reinsch", "bfloat16", "jax", 8): 57.226,
    ("reinsch", "float64", "numpy", 64): 91.564,
    ("singleton", "float32", "numpy", 16): 31.807,
    ("singleton", "float32", "jax", 16): 53.475,
    ("singleton", "bfloat16", "jax", 8): 37.671,
    ("singleton", "float64", "numpy", 64): 62.950,
    ("duff", "float32", "numpy", 16): 45.569,
    ("duff", "float32", "jax", 16): 83.497,
    ("duff", "bfloat16", "jax", 8): 63.509,
    ("duff", "float64", "numpy", 64): 82.253,
    ("bishop-weimer", "float32", "numpy", 16): 84.065,
    ("bishop-weimer", "float32", "jax", 16): 196.424,
    ("bishop-weimer", "bfloat16", "jax", 8): 134.122,
    ("bishop-weimer", "float64", "numpy", 64): 113.886,
    ("bishop-weimer-start", "float32", "numpy", 16): 30.621,
    ("bishop-weimer-start", "float32", "jax", 16): 73.865,
    ("bishop-weimer-start", "bfloat16", "jax", 8): 97.379,
    ("bishop-weimer-start", "float64", "numpy", 64): 46.041,
    ("quadratic", "float32", "numpy", 16): 121.852,
    ("quadratic", "float32", "jax", 16): 330.355,
    ("quadratic", "bfloat16", "jax", 8): 193.618,
    ("quadratic", "float64", "numpy", 64): 150.460,
    ("angular", "float32", "numpy", 16): 10.022,
    ("angular", "float32", "jax", 16): 21.444,
    ("angular", "bfloat16", "jax", 8): 35.138,
    ("angular", "float64", "numpy", 64): 11.629,
}
# the float64 analysis carries its centres in long double: x87's 64-bit significand here
X87 = np.finfo(np.longdouble).nmant == 63


def _libm_as(monkeypatch, measured: bool):
    """The library functions at the errors of the data file's first measurement (its
    implementations taken to be this process's) or at the documented worst cases (none of
    them), whatever this CPU is: ``libm.declared_ulps`` gives a measured bound only where
    this process runs the very implementation measured (numpy's SIMD dispatch, the CPU's
    flags, the C library, jaxlib), and each machine's loops err differently, so without this
    the recorded values would depend on the machine the test runs on."""
    from accuracy.libm import _declared

    first = {key: recs[0].get("implementation") for key, recs in _declared._load().items()}
    monkeypatch.setattr(_declared, "implementation",
                        (lambda f, d, b: first[(f, resolve_dtype(d).name, b)]) if measured
                        else (lambda f, d, b: {"unmeasured": True}))


def _bound_u(key):
    name, dtype, backend, k, theta = key
    return float(METHODS[name].bound(dtype, k, np.array([theta]), backend=backend)[0]) / FORMATS[dtype].unit_roundoff


@pytest.mark.parametrize("measured", [True, False], ids=["measured", "unmeasured"])
@pytest.mark.parametrize("key", list(RECORDED))
def test_bound_is_the_recorded_one(key, measured, monkeypatch):
    _libm_as(monkeypatch, measured)
    value, want = _bound_u(key), RECORDED[key][0 if measured else 1]
    assert value <= want * 1.01, f"{key}: the bound grew to {value:.2f} u from {want} u"
    assert value >= want * 0.99, f"{key}: the bound fell to {value:.2f} u from {want} u: re-record it"


@pytest.mark.parametrize("key", list(PIXEL_RECORDED))
def test_per_pixel_bound_is_the_recorded_one(key, monkeypatch):
    name, dtype, backend, k = key
    if dtype == "float64" and not X87:
        pytest.skip("recorded with x87 long double centres; this platform's long double differs")
    _libm_as(monkeypatch, True)
    b = analysis.bound(name, *PIXEL_SCANLINE, k, dtype=dtype, backend=backend)
    value, want = float(b.max()) / FORMATS[dtype].unit_roundoff, PIXEL_RECORDED[key]
    assert value <= want * 1.01, f"{key}: the per-pixel bound grew to {value:.3f} u from {want} u"
    assert value >= want * 0.99, f"{key}: the per-pixel bound fell to {value:.3f} u from {want} u: re-record it"


def test_every_method_has_recorded_bounds():
    assert {key[0] for key in RECORDED} == set(METHODS)
    assert {key[0] for key in PIXEL_RECORDED} == set(METHODS)


@pytest.mark.parametrize("key", list(RECORDED))
def test_unmeasured_libm_never_gives_a_smaller_bound(key, monkeypatch):
    """The bound is monotone in the library functions' declared errors: the documented worst
    cases (>= every measured one) never give less than the measured errors do."""
    _libm_as(monkeypatch, True)
    measured = _bound_u(key)
    _libm_as(monkeypatch, False)
    assert _bound_u(key) >= measured


def test_terms_are_named_finite_and_sum_to_the_bound():
    theta = np.array([1e-3, 1.0, 3.0])
    for name, m in METHODS.items():
        parts = m.bound.breakdown("float32", 64, theta, backend="jax")
        assert parts and all(np.isfinite(v).all() and (v >= 0).all() for v in parts.values()), name
        np.testing.assert_allclose(sum(parts.values()), m.bound("float32", 64, theta, backend="jax"))


def test_closed_form_regimes():
    # the acos regime: c's rounding dc amplified by 1/sin(theta) at moderate theta, sqrt(2 dc)
    # as theta -> 0 (the min(dc / sin theta, sqrt(2 dc))): slerp's bound at theta = 1e-7
    # in float32 is about sqrt(2 * 10 u) (the setup, not k), at theta = 1 a few tens of u
    c = _bound.consts("float32", "numpy")
    dc = _bound.input_terms(c)["delta_dot"]
    s = _bound.setup_terms(c, np.array([1e-7, 1.0]))
    assert np.sqrt(2 * dc) * 0.9 <= s["d_theta"][0] <= np.sqrt(2 * dc) * 1.1
    # (plus acos's own error, 2u D_acos theta: numpy's float32 acos is declared at 5 ulps)
    assert abs(s["d_theta"][1] - dc / np.sin(1.0) - 2 * c.u * c.D["acos"]) <= 0.1 * dc
    # De Moivre's modulus drift grows like k; Chebyshev's bound like k^2 at fixed theta
    d = [METHODS["demoivre"].bound.breakdown("float32", k, np.array([1.0]))["modulus"][0] for k in (256, 1024)]
    assert 3.9 <= d[1] / d[0] <= 4.1
    ch = [METHODS["chebyshev"].bound("float32", k, np.array([1.0])) [0] for k in (16, 64)]
    assert 12 <= ch[1] / ch[0] <= 17
    # and a method past its usable range says so: chebyshev in bfloat16 beyond k = 1
    assert METHODS["chebyshev"].bound.k_max("bfloat16") <= 2


# the methods registered through the public path (accuracy.register: the fast-Phong ones)
# have their growth checked in the default suite by the quick drift sweep
# (tests/test_studies.py::test_quick_sweep_growth_exponents_match_declarations); here, slow
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if m.public else n
                                  for n, m in METHODS.items()])
def test_growth_exponent_matches_declaration(truth_cache, name):
    """Fit log(max error) against log(k) in float64 and compare with the declared law.

    float64 because there the laws hold cleanly over the whole range (16-bit formats
    saturate, and float32's cos(phi) rounds to 1 past k ~ 4000, which changes the law).
    """
    m = METHODS[name]
    ks = [256, 1024, 4096, 16384]
    na, nb, light, _ = DESIGNS["regular"]("float64")
    worst = []
    for k in ks:
        exact = exact_curve(truth_cache, name, "float64", k, "regular")
        errs = [np.abs(shade(name, na, nb, light, k, dtype="float64", backend=be) - exact).max()
                for be in BACKENDS]
        worst.append(max(errs))
    slope = np.polyfit(np.log(ks), np.log(worst), 1)[0]
    assert abs(slope - m.bound.typical) <= 0.35, f"{name}: fitted exponent {slope:.2f}, declared {m.bound.typical}"
    # and the worst-case bound never grows slower than what is measured
    assert m.bound.growth >= m.bound.typical


@pytest.mark.slow
@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_k_65536(truth_cache, dtype):
    # the longest scanline of the issue: two scanlines, every method whose bound reaches it
    na, nb, light, theta = samples.scanlines(2, [1.0, 2.5], seed=31)
    k = 65536
    exact = {}
    for name, m in METHODS.items():
        curve = m.ideal
        if curve not in exact:
            exact[curve] = truth.shade(curve, na, nb, light, k, dtype=dtype)
        got = shade(name, na, nb, light, k, dtype=dtype, backend="jax").astype(np.float64)
        assert got.shape == (2, k + 1)
        err = np.abs(got - exact[curve]).max(axis=-1)
        bound = m.bound(dtype, k, rounded_theta(na, nb, dtype), backend="jax")
        assert (err <= bound).all(), (name, err, bound)


@pytest.mark.parametrize("dtype", ["float16", "bfloat16"])
def test_k_65536_sixteen_bit_is_finite(dtype):
    # far past k_max, but nothing may come back as NaN or infinity
    na, nb, light, _ = samples.scanlines(2, [1.0, 2.5], seed=31)
    for name in METHODS:
        try:
            got = shade(name, na, nb, light, 65536, dtype=dtype, backend="jax")
        except ValueError as exc:       # a diverging recurrence must say so, naming the scanline
            assert "scanline" in str(exc) and "non-finite" in str(exc)
            continue
        assert np.isfinite(got.astype(np.float64)).all()


def test_a_call_past_its_usable_range_warns_once():
    # chebyshev in bfloat16 at k = 64 returned |I| = 1.66 silently (issue 10); its closed
    # form passes 0.05 there, and the call says so once, naming method, format and k
    from accuracy import shading

    shading._WARNED.clear()
    args = ((0, 0, 1), (1, 0, 0), (0, 0.6, 0.8), 64)
    with pytest.warns(shading.UnusableWarning, match=r"chebyshev in bfloat16 \(jax\) at k = 64"):
        shade("chebyshev", *args, dtype="bfloat16")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        shade("chebyshev", *args, dtype="bfloat16")          # once only
        shade("demoivre", *args, dtype="float32")            # within its bound: silent


def test_bounds_study_holds_the_closed_forms_and_the_search_stays_under_them(tmp_path):
    # the study behind paper/bounds.md on part of its quick grid: no case over the closed
    # form or its probabilistic version, and the adversarial search's worst error found
    # stays under the closed form at its inputs (a search above it would be a broken bound)
    from accuracy.studies import bounds
    from accuracy.sweep.runner import run

    table = run("bounds", tmp_path / "out", quick=True, workers=0, progress=False,
                select={"method": {"slerp", "reinsch"}, "dtype": {"float32"}})
    s = bounds.summarize(table)
    assert set(s.method) == {"slerp", "reinsch"}
    assert (s.closed_over == 0).all() and (s.prob_over == 0).all()
    assert (s.median_closed_tightness >= 1).all()
    adv = bounds.adversarial_summary(table)
    assert len(adv) == 4 and (adv.evaluated > 0).all()
    assert ((adv.found_over_closed > 0) & (adv.found_over_closed <= 1)).all()
    assert ((adv.found_over_per_pixel > 0) & (adv.found_over_per_pixel <= 1)).all()
    # the specular block: the Blinn term against its own per-pixel bound, both arithmetics,
    # measured <= derived; its cases kept out of the diffuse summary
    spec = bounds.specular_summary(table)
    assert set(zip(spec.method, spec.arithmetic)) == {(m, a) for m in ("slerp", "reinsch") for a in ("numpy", "jax")}
    assert (spec.over == 0).all() and (spec.cases == 2 * 6).all() and (spec.shininess == "16").all()
    assert (spec.highlights > 0).all() and (spec.visible >= spec.highlights).all() and (spec.infinite < spec.cases).all()
    assert (spec.median_tightness >= 1).all() and (spec.highlight_median_tightness >= 1).all()
    # metrics only the specular rows carry stay out of the diffuse cases
    assert not {"max_value", "highlight"} & set(bounds.per_case(table).columns)
    # the report renders from that table (a selected quick run: its own stamp, nothing committed touched)
    paths = bounds.report(table, results_dir=tmp_path / "results", figures_dir=tmp_path / "figures",
                          paper_dir=tmp_path / "paper", quick=True, select={"method": ["reinsch", "slerp"]})
    md = (tmp_path / "paper" / "bounds.md").read_text()
    assert tmp_path / "paper" / "bounds.md" in paths
    assert "| slerp | float32 |" in md and "| reinsch | float32 |" in md and "The target, median bound" in md
    assert "### The specular term" in md and "bounds_specular_quick" in md and "- The specular term: over 48 cases" in md
    assert all((tmp_path / "figures" / f"{f}.png").exists() for f in bounds.FIGURES)
    # which library-function declarations the bounds used: recorded per row, said in the report
    from accuracy import libm
    for (dt, ar), g in table[table.design != "adversarial"].groupby(["dtype", "arithmetic"]):
        assert set(g.libm) == {libm.in_force(dt, ar)}
    assert ("at their measured errors in every format" in md) == (set(table.libm.dropna()) == {"measured"})
