"""The point-light study (issue 14): its grid, its rows (model, rounding and total error
with provenance), the model-error laws of paper/math.md sec. 6.3 as regression tests on a
fresh seed (not the report's), resumption after a kill with the same rows, and the report."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from accuracy import point_light as pl
from accuracy import provenance
from accuracy.studies import point_light as study
from accuracy.sweep import store
from accuracy.sweep.cache import TruthCache
from accuracy.sweep.runner import run

pytestmark = pytest.mark.xdist_group("studies")

# a small part of the quick grid: three light methods with De Moivre normals, float32
SELECT = {"light_method": {"per-pixel", "incremental", "lerp-L"}, "method": {"demoivre"}, "dtype": {"float32"}}
PROVENANCE = {"git_commit", "git_dirty", "versions", "xla_flags", "machine", "native", "sweep_params", "sweep",
              "code_hash"}
# the laws' tolerance on the fitted exponent (its 95% interval widened by this)
SLACK = 0.15


def test_grids_cover_what_the_study_declares():
    full = [c.params for c in study.grid(False).chunks()]
    assert {p["dtype"] for p in full} == {"float16", "bfloat16", "float32", "float64"}
    assert all(p["arithmetic"] == ["numpy", "jax"] for p in full)
    assert {p["projection"] for p in full} == {"affine", "perspective"}
    assert {p["light_method"] for p in full} == set(pl.LIGHT_METHODS)
    assert min(full[0]["lam"]) == 1 / 64 and max(full[0]["lam"]) == 2 and full[0]["k"] == [1, 4, 16, 64, 256, 1024]
    for p in full + [c.params for c in study.grid(True).chunks()]:
        pl.check_pair(p["light_method"], p["method"])            # every pair combines
    # the great-circle methods are never paired with phong; per-pixel takes every normal method
    assert not any(p["method"] == "phong" and pl.LIGHT_METHODS[p["light_method"]].needs == "great-circle"
                   for p in full)
    assert {p["method"] for p in full if p["light_method"] == "per-pixel"} == set(study.NORMALS)


def test_scanlines_share_their_directions_at_every_lambda():
    x = study.inputs([1.0], [0.25, 2.0], 3, 0, "perspective")
    d = x["xb"] - x["xa"]
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0)
    mid = 0.5 * (x["xa"] + x["xb"])
    np.testing.assert_allclose(1 / np.linalg.norm(x["p"] - mid, axis=-1), x["lam"])
    w = (x["p"] - mid) * x["lam"][:, None]
    np.testing.assert_allclose(w[:3], w[3:])                     # only the distance changes
    cos_beta = (w * d).sum(-1)
    assert (np.abs(cos_beta) <= np.cos(study.BETA_RANGE[0]) + 1e-12).all()
    np.testing.assert_allclose(np.arccos((x["na"] * x["nb"]).sum(-1)), 1.0)
    assert study.inputs([1.0], [1.0], 2, 0, "affine")["za"] is None


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("pl")
    return run("point-light", out, quick=True, workers=0, progress=False, select=SELECT)


def test_rows_are_the_errors_with_provenance(small):
    t = small
    for col in ("light_method", "method", "dtype", "arithmetic", "projection", "theta", "lam", "k", "scanline",
                "truth_prec", "seed", "scanlines", "unit_roundoff", "git_commit", "versions", "code_hash",
                "cost_mul", "cost_sqrt"):
        assert col in t.columns and t[col].notna().all(), col
    assert set(t.arithmetic) == {"numpy", "jax", "exact"}
    assert set(t[t.arithmetic == "exact"].metric) == {"model", "affine"}
    assert set(t[t.arithmetic != "exact"].metric) == {"rounding", "total"}
    u = 2.0 ** -24
    np.testing.assert_allclose(t.value_u, t.value / u)
    np.testing.assert_allclose(t.value_grey, t.value * 255)
    keys = ["light_method", "projection", "k", "theta", "lam", "scanline"]
    w = t.pivot_table(index=keys + ["arithmetic"], columns="metric", values="value").reset_index()
    model = t[t.metric == "model"].set_index(keys)["value"]
    for _, r in w[w.arithmetic != "exact"].iterrows():
        m = model.loc[tuple(r[k] for k in keys)]
        # the three errors are max norms of model - exact, computed - model, computed - exact
        assert abs(m - r.rounding) - 1e-15 <= r.total <= m + r.rounding + 1e-15
    # per-pixel and incremental: exact models (per-pixel shading itself), a few u of rounding
    exact = t[(t.metric == "model") & t.light_method.isin(["per-pixel", "incremental"])]
    assert exact.value.max() <= study.MODEL_ZERO
    rnd = t[(t.metric == "rounding") & t.light_method.isin(["per-pixel", "incremental"])]
    assert rnd.value_u.max() < 64
    # lerp-L: a light 64 span lengths away stays under half a grey level, one half a span away
    # breaks it; affine spans are better off than perspective ones (order 2 against 1)
    lerp = t[(t.metric == "model") & (t.light_method == "lerp-L")]
    assert lerp[lerp.lam == 1 / 64].value.max() < study.GREY / 2 < study.GREY < lerp[lerp.lam == 2].value.max()
    far = lerp[lerp.lam == 1 / 64].groupby("projection").value.max()
    assert far["affine"] < far["perspective"] / 10
    # the affine shortcut changes the exact shading, and does so more as the light comes closer
    aff = t[t.metric == "affine"].groupby("lam").value.max()
    assert (aff > 0).all() and aff.iloc[-1] > aff.iloc[0]
    # the costs are the jaxpr's
    c = t[(t.light_method == "incremental") & (t.projection == "affine")].iloc[0]
    assert c.cost_sqrt == pl.cost.per_pixel("incremental", "demoivre", "float32")["sqrt"] == 1


def test_limits_and_report(small, tmp_path):
    summ = study.summarize(small)
    lim = study.limits(summ)
    at_k = lim[(lim.limit == "lambda") & (lim["at"] == summ.k.max())].set_index(["light_method", "arithmetic",
                                                                               "projection"])
    # per-pixel is its own reference (within 2x of itself everywhere); lerp-L breaks before lambda = 2
    assert (at_k.loc["per-pixel"].within_2x_per_pixel == 2).all()
    assert (at_k.loc["per-pixel"].within_grey == 2).all()
    assert (at_k.loc["lerp-L"].within_grey < 2).all()
    paths = study.report(small, results_dir=tmp_path / "r", figures_dir=tmp_path / "f", paper_dir=tmp_path / "p",
                         quick=True, select=SELECT)
    text = (tmp_path / "p" / "point_light.md").read_text()
    assert "Where each method breaks" in text and "Model-error laws" in text and "Cost per pixel" in text
    assert "Affine against perspective" in text
    assert all(p.exists() for p in paths)
    assert (tmp_path / "f" / "point_light_model_error.png").exists()


def _laws(seed, light_methods, *, ks=(16,), lams=(2.0 ** -6, 2.0 ** -5, 2.0 ** -4, 2.0 ** -3), n=4):
    cache = TruthCache(None)
    frames = [study.model_errors(cache, lm, "demoivre", "float64", proj, [1.0, 2.0], list(lams), list(ks), n, seed)
              for lm in light_methods for proj in study.PROJECTIONS]
    return study.exponents(pd.concat(frames, ignore_index=True).assign(metric="model"))


def test_model_error_laws_on_a_fresh_seed():
    # paper/math.md sec. 6.3: on affine spans interpolating L between its end values (lerp-L,
    # slerp-L, and two-rotations, which is slerp-L's model) errs by O(lambda^2); incremental-
    # newton by (3/2) e^2 with e ~ lambda / k: order 2 in lambda at fixed k. Under perspective
    # (study.declared_order) the L-interpolating methods drop to order 1 (a hyperbolic
    # reparametrization of s) and Newton's seed follows the depth, not lambda (order 0).
    # per-pixel and incremental are exact (model error 0). The report's seed is 0: this is 1.
    # 16 scanlines: with 4, the exponent's bootstrap interval (over scanlines) was too narrow
    # for Newton's order 0 under perspective on 2 of 40 fresh seeds (an audit's: seeds 5 and
    # 22); with 16 those and seeds 41-46 hold
    assert all(c.params["seed"] == 0 for c in study.grid(True).chunks())
    methods = ["per-pixel", "incremental", "lerp-L", "slerp-L", "two-rotations", "incremental-newton"]
    ex = _laws(1, methods, n=16)
    ex = ex[ex.against == "lam"]
    assert set(zip(ex.light_method, ex.projection)) == {(m, p) for m in methods for p in study.PROJECTIONS}
    for _, r in ex.iterrows():
        p = study.declared_order(r.light_method, r.projection)
        if p is None:
            assert r.exact and r.max_model_error <= study.MODEL_ZERO, r.to_dict()
            continue
        assert not r.exact and r.points == 4
        assert r.ci_lo - SLACK <= p <= r.ci_hi + SLACK, r.to_dict()
        assert abs(r.exponent - p) < 0.3, r.to_dict()


def test_newton_error_falls_like_k_squared():
    # the seed's error e ~ |dF| / (k |F|): at fixed lambda the model error falls like k^-2,
    # affine and perspective alike
    ex = _laws(1, ["incremental-newton"], ks=(8, 16, 32), lams=(2.0 ** -4,), n=4)
    ex = ex[ex.against == "k"]
    assert len(ex) == 2
    for _, r in ex.iterrows():
        assert study.declared_order(r.light_method, r.projection, "k") == -2
        assert r.ci_lo - SLACK <= -2 <= r.ci_hi + SLACK, r.to_dict()


# -- resumption ------------------------------------------------------------------------

RESUME = {"light_method": {"per-pixel", "lerp-L"}, "method": {"demoivre"}, "dtype": {"float32"}}
RESUME_ARGS = ["--select", "light_method=per-pixel,lerp-L", "--select", "method=demoivre",
               "--select", "dtype=float32"]


def _cli(out):
    return [sys.executable, "-m", "accuracy.cli", "sweep", "point-light", "--quick", "--out", str(out),
            "--no-report", "--no-progress", "--workers", "1", *RESUME_ARGS]


def test_killed_sweep_resumes_to_exactly_the_uninterrupted_table(tmp_path):
    full = run("point-light", tmp_path / "full", quick=True, workers=0, progress=False, select=RESUME)
    code = provenance.code_hash(study)
    out = tmp_path / "killed"
    proc = subprocess.Popen(_cli(out), start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while not store.done_ids(out, code) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)                  # the sweep and its worker, mid-chunk
    proc.wait()
    n_grid = len(full["chunk"].unique())
    assert n_grid == 4
    assert 1 <= len(store.done_ids(out, code)) < n_grid, "the kill should land part way"
    assert not store.results_path(out, "point-light", quick=True).exists()
    rerun = subprocess.run(_cli(out), capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    assert "other code" not in rerun.stderr
    resumed = store.read_results(out, "point-light", quick=True)
    cols = [c for c in full.columns if c not in PROVENANCE]
    pd.testing.assert_frame_equal(full[cols].reset_index(drop=True), resumed[cols].reset_index(drop=True),
                                  check_exact=True)
    keys = ["light_method", "method", "dtype", "projection", "arithmetic", "k", "theta", "lam", "scanline", "metric"]
    assert not resumed.duplicated(keys).any()
    assert set(resumed.code_hash) == {code}


@pytest.mark.slow
def test_full_grid_laws_and_limits(tmp_path):
    # the full grid's lerp-L with De Moivre normals in float32: its law at every k, and its
    # limits in both arithmetics
    t = run("point-light", tmp_path, quick=False, workers=2, progress=False,
            select={"light_method": {"lerp-L", "per-pixel"}, "method": {"demoivre"}, "dtype": {"float32"}})
    ex = study.exponents(t)
    lam = ex[(ex.against == "lam") & (ex.light_method == "lerp-L") & (ex["at"] >= 4)]
    assert len(lam) and (lam.ci_lo - SLACK <= 2).all() and (lam.ci_hi + SLACK >= 2).all()
    lim = study.limits(study.summarize(t))
    assert (lim[lim.light_method == "lerp-L"].within_grey < 2).all()


def test_a_refused_scanline_costs_its_own_rows_not_the_chunk():
    # the full grid's strong perspective zb / za = 1/100: incremental-newton in float32 refuses
    # some scanlines (a non-finite intermediate); the others keep the batch's values
    x = study.inputs([1.0], [1 / 64, 1.0], 2, 5, "perspective", strong_depths=(0.01,))
    k = np.full(len(x["na"]), 16)
    args = ("slerp", x["na"], x["nb"], study.light_of(x), k)
    with pytest.raises(ValueError, match="non-finite|cannot track"):
        pl.shade(*args, light_method="incremental-newton", dtype="float32", backend="numpy")
    got, refused = study.shade_rows(*args, light_method="incremental-newton", dtype="float32", backend="numpy")
    assert refused is not None and refused.any() and not refused.all()
    assert np.isnan(got[refused]).all() and np.isfinite(got[~refused]).all()
    keep = ~refused
    light = pl.PointLight(*(None if v is None else v[keep] for v in (x["p"], x["xa"], x["xb"], x["za"], x["zb"])))
    alone = pl.shade("slerp", x["na"][keep], x["nb"][keep], light, k[keep], light_method="incremental-newton",
                     dtype="float32", backend="numpy")
    np.testing.assert_array_equal(got[keep], alone)
    # nothing refused: one call, the batch's values
    ok, none = study.shade_rows(*args, light_method="per-pixel", dtype="float32", backend="numpy")
    assert none is None and np.isfinite(ok).all()
