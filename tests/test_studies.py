"""The studies: their pipeline matches accuracy.shade, the remedies do what they
claim, and the laws the quick drift sweep finds hold the closed-form bound of every
method and its growth exponent (a change that makes a method less accurate fails)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import accuracy
from accuracy import samples, truth
from accuracy.methods import METHODS
from accuracy.studies import _pipeline, drift, remedies, small_angle, trig_free
from accuracy.sweep.runner import run

# one worker runs this module under pytest -n (pyproject.toml: --dist loadgroup), so the
# quick drift sweep (the module fixture drift_quick) runs once, not once a worker
pytestmark = pytest.mark.xdist_group("studies")

ADAPTED = ("demoivre", "demoivre-prefix", "singleton", "chebyshev", "reinsch", "slerp")
# growth exponents: the measured one may not exceed the bound's by more than this
# (its 95% interval's lower end), nor, in float32, fall short of the declared typical
# growth by more than LOOSE (upper end): a declared law the sweep cannot see at all is as wrong as one it overruns.
# In float16 the law is an upper bound only: cos(phi) rounds to 1 for k >= 256 and the
# error of the Z-methods stops growing (demoivre-prefix: about 30 u from k = 64 to 4096).
SLACK = 0.2
LOOSE = 0.6


@pytest.mark.parametrize("method", ADAPTED)
@pytest.mark.parametrize("dtype", ["float32", "float16"])
@pytest.mark.parametrize("backend", ["numpy", "jax"])
def test_study_pipeline_is_shade_bit_for_bit(method, dtype, backend):
    na, nb, light, _ = samples.scanlines(5, seed=4)
    k = np.array([3, 8, 17, 8, 1])
    ref = accuracy.shade(method, na, nb, light, k, dtype=dtype, backend=backend)
    got, _, _ = _pipeline.shade_kernel(remedies.VARIANTS[method][0], na, nb, light, k, dtype=dtype,
                                       backend=backend)
    for i, ki in enumerate(k):
        np.testing.assert_array_equal(got[i, : ki + 1], ref[i, : ki + 1])


@pytest.mark.parametrize("backend", ["numpy", "jax"])
def test_remedies_remove_what_they_claim(backend):
    na, nb, light, _ = samples.scanlines(6, seed=1, theta_range=drift.THETA_RANGE)
    k, u = 2048, 2.0 ** -24
    exact = truth.shade("demoivre", na, nb, light, k, dtype="float32")
    err = {}
    mod = {}
    for v in ("demoivre", "renorm:16", "compensated-step", "compensated"):
        got, re, im = _pipeline.shade_kernel(remedies.VARIANTS[v][0], na, nb, light, k, dtype="float32",
                                             backend=backend)
        err[v] = np.abs(got.astype(np.float64) - exact).max()
        mod[v] = np.abs(np.hypot(re.astype(np.float64), im.astype(np.float64)) - 1).max()
    assert mod["renorm:16"] < mod["demoivre"] / 10            # renormalizing holds |Z_n| at 1
    # a compensated Z: no drift left, a tenth of De Moivre's error or less (its error itself
    # varies by scanline: 198-442 u on 40 seeds of an audit, where this ratio stayed above 43)
    assert err["compensated"] <= 32 * u and err["compensated"] < err["demoivre"] / 10
    assert err["compensated-step"] > err["compensated"] * 10    # the rounded Z itself is most of it


# the suite's drift sweep: the quick grid without its largest k (4096, three quarters of
# its recurrence steps and of its time); the quick grid itself runs under slow
# (test_the_whole_quick_grid_holds_its_laws) and in `accuracy sweep drift --quick`
SUITE_KS = [16, 64, 256, 1024]
_GRID = drift.grid


def _suite_grid(quick=True):
    """``drift.grid``'s stand-in (the runner asks for the quick grid): the quick grid, trimmed."""
    assert quick
    g = _GRID(quick=True)
    trim = lambda b: dataclasses.replace(b, axes=dict(b.axes, ks=[[k for k in ks if k in SUITE_KS]  # noqa: E731
                                                                  for ks in b.axes["ks"]]))
    return dataclasses.replace(g, blocks=tuple(trim(b) for b in g.blocks))


def _sweep(out, grid=None):
    """The quick drift sweep of every registered method (the remedies are not declared), in
    this process (inside an xdist worker, spawned workers would only re-import); on
    ``grid`` (a drift.grid stand-in) where given."""
    with pytest.MonkeyPatch.context() as mp:
        if grid is not None:
            mp.setattr(drift, "grid", grid)
        return run("drift", out, quick=True, workers=0, progress=False, select={"variant": set(METHODS)})


@pytest.fixture(scope="module")
def drift_quick(tmp_path_factory):
    return _sweep(tmp_path_factory.mktemp("drift"), _suite_grid)


def _holds_every_declared_bound(t):
    bnd = drift.bound_check(t)
    assert set(bnd.method) == set(METHODS)
    bad = bnd[bnd.worst_ratio > 1.0]
    assert bad.empty, "measured error over the declared bound:\n" + bad.to_string()


def _growth_exponents_match_declarations(t):
    # every format and arithmetic of the sweep is in the fits: a pair missing from the
    # table would otherwise shrink the set of fits unnoticed
    assert set(t.dtype) == {"float16", "float32"} and set(t.arithmetic) == {"numpy", "jax"}
    rows, fittable = [], set()
    for m, meth in METHODS.items():
        if not getattr(meth.bound, "power_law", True):
            continue                # angular: a table entry flips; no power of k to fit
        for dt in sorted(set(t.dtype)):
            kmax = meth.bound.k_max(dt)
            sub = t[(t.variant == m) & (t.dtype == dt) & (t.k <= kmax)]
            if sub.k.nunique() < 3:
                continue            # too few k to fit below the declared k_max
            fittable.add(m)
            fits = drift.exponents(sub)
            assert set(fits.arithmetic) == {"numpy", "jax"}, (m, dt)
            for _, r in fits.iterrows():
                rows.append(r)
                g, typ = meth.bound.growth, meth.bound.typical
                assert r.ci_lo <= g + SLACK, f"{m} {dt} {r.arithmetic}: grows like k^{r.exponent:.2f}, bound k^{g}"
                if dt == "float32":       # the typical law (a random walk's 1/2 where the worst case is 1)
                    assert r.ci_hi >= typ - LOOSE, f"{m} {dt} {r.arithmetic}: k^{r.exponent:.2f}, typically k^{typ}"
    assert fittable and {r.variant for r in rows} == fittable


def test_quick_sweep_holds_every_declared_bound(drift_quick):
    assert set(drift_quick.k) == set(SUITE_KS)
    _holds_every_declared_bound(drift_quick)


def test_quick_sweep_growth_exponents_match_declarations(drift_quick):
    _growth_exponents_match_declarations(drift_quick)


@pytest.mark.slow
def test_the_whole_quick_grid_holds_its_laws(tmp_path):
    t = _sweep(tmp_path)
    assert 4096 in set(t.k)
    _holds_every_declared_bound(t)
    _growth_exponents_match_declarations(t)


def test_quick_sweep_rows_carry_provenance(drift_quick):
    for col in ("method", "dtype", "arithmetic", "truth_prec", "seed", "scanlines", "k", "git_commit",
                "versions"):
        assert col in drift_quick.columns and drift_quick[col].notna().all()
    assert set(drift_quick.arithmetic) == {"numpy", "jax"}


def test_drift_report_writes_tables_figures_and_paper(drift_quick, tmp_path):
    paths = drift.report(drift_quick, results_dir=tmp_path / "r", figures_dir=tmp_path / "f",
                         paper_dir=tmp_path / "p", quick=True)
    text = (tmp_path / "p" / "drift.md").read_text()
    assert "Growth exponents" in text and "grey level" in text
    assert any(str(p).endswith("drift_error_vs_k.png") for p in paths)


def test_small_angle_and_trig_free_reports_from_small_sweeps(tmp_path):
    sa = run("small-angle", tmp_path / "sa", quick=True, workers=0, progress=False,
             select={"setup": {"acos", "atan2"}, "dtype": {"float32"}, "fallback": {"phong"}})
    assert set(sa.block) == {"fallback"}          # 'fallback' selects the fallback block only
    be = small_angle.best_eps(sa)
    # Phong's model error ~ theta^3 stands in for acos's u / theta near 0: a real eps wins
    r = be[(be.setup == "acos") & (be.arithmetic == "numpy")].iloc[0]
    assert r.best_eps > 0 and r.worst_error < r.worst_error_eps0 / 10
    tf = run("trig-free", tmp_path / "tf", quick=True, workers=0, progress=False,
             select={"dtype": {"float32"}, "k": {"16"}})
    paths = trig_free.report(tf, results_dir=tmp_path / "r", figures_dir=tmp_path / "f",
                             paper_dir=tmp_path / "p", quick=True)
    assert (tmp_path / "p" / "trig_free.md").exists() and len(paths) >= 4
