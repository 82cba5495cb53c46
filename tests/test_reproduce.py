"""``accuracy reproduce``: the quick form runs, its report agrees with its tables."""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from accuracy import cli, provenance, reproduce, truth
from accuracy.figures import figure1 as fig1, report, torus as fig2

# one worker runs this module under pytest -n (pyproject.toml: --dist loadgroup), so the
# quick reproduction (the module fixture, about half a minute) runs once, not once a worker
pytestmark = pytest.mark.xdist_group("reproduce")

ROOT = Path(__file__).resolve().parent.parent
DETERMINISTIC = ("figure1_curves", "figure1_gaps", "torus_pixels", "torus_stats", "torus_truth")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick")
    res = reproduce.run(out, quiet=True, log=lambda *a: None)
    return out, res


_READ = {}


def _tables(out):
    """Every table under ``out``, read once a directory (the quick form's are read by many
    tests; none of them changes a table)."""
    key = str(out)
    if key not in _READ:
        _READ[key] = {p.stem: provenance.read_table(p) for p in sorted((out / "results").glob("*.parquet"))}
    return _READ[key]


def test_subcommand_is_registered(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["reproduce", "--help"])
    assert e.value.code == 0
    assert "--full" in capsys.readouterr().out


def test_default_out_is_the_checkout_root_wherever_it_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    args = cli.build_parser().parse_args(["reproduce"])
    assert args.func is reproduce.cmd_reproduce
    assert reproduce.out_root(args.out) == ROOT                 # not the working directory
    assert (ROOT / "pyproject.toml").is_file() and (ROOT / "paper" / "README.md").is_file()
    args = cli.build_parser().parse_args(["reproduce", "--out", "elsewhere"])
    assert reproduce.out_root(args.out) == Path("elsewhere")    # --out: the root of results/, figures/, paper/
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["reproduce", "--help"])
    assert "source checkout's root" in " ".join(capsys.readouterr().out.split())


def test_quick_form_writes_tables_figures_and_report(quick):
    out, res = quick
    names = {p.stem for p in (out / "results").glob("*.parquet")}
    assert set(DETERMINISTIC) | {"torus_timing", "reproduce_timing"} <= names
    assert res["report"] == out / "paper" / "README.md" and res["report"].exists()
    for key in (("demoivre", "float32", "jax-jit"), ("phong", "float32", "jax-jit"),
                ("gouraud", "float32", "jax-jit"), ("slerp", "float32", "jax-jit")):
        assert (out / "figures" / f"torus_{fig2.name(*key)}.png").exists()
    assert (out / "figures" / "figure1.png").exists() and (out / "figures" / "figure1.pdf").exists()


def test_every_table_carries_its_provenance(quick):
    out, _ = quick
    for name, df in _tables(out).items():
        info = df.attrs["provenance"]
        for key in ("git_commit", "versions", "xla_flags", "seed", "sizes"):
            assert key in info, (name, key)
        assert (df["git_commit"] == info["git_commit"]).all()
        if name in DETERMINISTIC:
            assert "arithmetic" in df.columns and "dtype" in df.columns
            assert info["truth_prec_by_dtype"]


def _report_figures(text):
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)


def test_report_references_only_figures_that_exist(quick):
    out, _ = quick
    path = out / "paper" / "README.md"
    refs = _report_figures(path.read_text())
    assert len(refs) >= 10
    for ref in refs:
        assert (path.parent / ref).resolve().exists(), ref


def test_committed_report_references_committed_figures():
    path = ROOT / "paper" / "README.md"
    if not path.exists():
        pytest.skip("no committed report yet")
    for ref in _report_figures(path.read_text()):
        assert (path.parent / ref).resolve().exists(), ref


def test_report_is_the_template_filled_from_the_tables(quick):
    out, _ = quick
    text = (out / "paper" / "README.md").read_text()
    assert report.build(out, mode="quick") == text
    t = _tables(out)
    gaps, stats, timing = t["figure1_gaps"], t["torus_stats"], t["torus_timing"]
    rows = {}
    for line in text.splitlines():          # the first table keyed by theta is the gap table
        if line.startswith("| "):
            rows.setdefault(line.split("|")[1].strip(), line)
    # per theta: the all-light maximum and its grey levels, read here independently
    for th in (5.0, 20.0, 45.0, 90.0, 135.0):
        g = gaps[(gaps.theta_deg == th) & (gaps.metric == "max |phong - slerp|")
                 & (gaps.over == "scanline, all lights")].iloc[0]
        line = rows[f"{th:g}"]
        assert report.num(g.value) in line and report.num(g.value * 255) in line
    # per method: the torus statistics against Phong
    for method in ("gouraud", "demoivre", "slerp"):
        sel = stats[(stats.method == method) & (stats.dtype == "float32") & (stats.term == "image")]
        share = sel[sel.metric == "share of 8-bit values != phong"].value.iloc[0]
        mx = sel[sel.metric == "max |x - phong|"].value.iloc[0]
        line = next(l for l in text.splitlines() if l.startswith(f"| {method} | float32 | jax-jit | ")
                    and "%" in l)
        assert report.pct(share) in line and report.num(mx) in line
    warm = timing[(timing.method == "demoivre") & (timing.dtype == "float32") & (timing.phase == "total")
                  & (timing.run == "warm (median)")].seconds.iloc[0]
    assert f"takes {report.num(warm * 1e3)} ms" in text
    assert t["figure1_gaps"].attrs["provenance"]["git_commit"][:12] in text


def test_figure1_numbers_follow_the_analysis(quick):
    out, _ = quick
    g = _tables(out)["figure1_gaps"]
    pick = lambda th, metric, over: g[(g.theta_deg == th) & (g.metric == metric) & (g.over == over)].value.iloc[0]
    lights = [o for o in g.over.unique() if "seeded lights" in o][0]
    for th in (5.0, 20.0, 45.0):
        exact = pick(th, "max |phong - slerp|", "scanline")
        # the small-angle form is good to O(theta^2) relative
        assert abs(pick(th, "max |analytic gap|", "scanline") / exact - 1) < 0.6 * np.radians(th) ** 2 + 1e-3
        # max over all unit lights, max_L |L.(Np - Ns)| = |Np - Ns| (Cauchy-Schwarz), bounds both
        # the sampled lights' and the documented light's gap (to float64 rounding of the norms)
        every = pick(th, "max |phong - slerp|", "scanline, all lights")
        assert every >= pick(th, "max |phong - slerp|", lights) * (1 - 1e-12)
        assert every >= exact * (1 - 1e-12)
    # theta^3: four times the angle, 64 times the gap (small angles)
    ratio = pick(20.0, "max |phong - slerp|", "scanline, all lights") / pick(5.0, "max |phong - slerp|", "scanline, all lights")
    assert 55 < ratio < 70
    # float16 rounding exceeds the model gap at 5 degrees, float32's does not at 45
    rnd = g[(g.metric == "max |demoivre - exact demoivre|") & (g.over == "scanline")]
    assert (rnd[(rnd.theta_deg == 5.0) & (rnd.dtype == "float16")].value > pick(5.0, "max |phong - slerp|", "scanline")).all()
    assert (rnd[(rnd.theta_deg == 45.0) & (rnd.dtype == "float32")].value < pick(45.0, "max |phong - slerp|", "scanline")).all()


def test_torus_statistics_show_the_papers_claims(quick):
    out, _ = quick
    t = _tables(out)
    s = t["torus_stats"]
    val = lambda m, dt, term, metric: s[(s.method == m) & (s.dtype == dt) & (s.arithmetic == "jax-jit")
                                        & (s.term == term) & (s.metric == metric)].value.iloc[0]
    assert val("phong", "float32", "image", "max |x - phong|") == 0
    # Gouraud's highlights: far from Phong; slerp and De Moivre: within a grey level
    assert val("gouraud", "float32", "specular", "max |x - phong|") > 10 * val("demoivre", "float32", "specular", "max |x - phong|")
    assert val("demoivre", "float32", "image", "max 8-bit levels from phong") <= 1
    assert val("gouraud", "float32", "image", "max 8-bit levels from phong") > 3
    tr = t["torus_truth"]
    assert tr.within_bound.all()
    # the rendered pixel values in the truth table are the pixel table's
    px = t["torus_pixels"].set_index(["method", "dtype", "arithmetic", "x", "y"])
    for r in tr.head(20).itertuples():
        assert px.loc[(r.method, r.dtype, r.arithmetic, r.x, r.y), r.term] == r.value


@pytest.mark.slow    # redraws every figure (about 60 s); the figures' inputs are tables only by design
def test_figures_do_not_compute_truth(quick, tmp_path, monkeypatch):
    out, _ = quick

    def forbidden(*a, **k):
        raise AssertionError("a figure computed ground truth")

    for name in ("shade", "shade_terms", "ideal"):
        monkeypatch.setattr(truth, name, forbidden)
    written = fig1.draw(out / "results", tmp_path) + fig2.draw(out / "results", tmp_path)
    assert all(p.exists() and p.stat().st_size > 0 for p in written)


def _small(exp_fig1, exp_torus, seed):
    c1 = dataclasses.replace(exp_fig1.Figure1Config(seed=seed), k=16, lights=8, sweep=4,
                             thetas_deg=(5.0, 45.0), theta_deg=45.0, dtypes=("float16",))
    c2 = dataclasses.replace(exp_torus.TorusConfig(seed=seed), width=48, height=48, n_major=12, n_minor=6,
                             renders=(("demoivre", "float16", "jax"), ("phong", "float32", "jax"),
                                      ("gouraud", "float32", "numpy")),
                             truth_pixels=4, timing_repeats=1)
    return c1, c2


def test_same_seed_same_tables(tmp_path):
    e1, e2 = reproduce.experiment("figure1"), reproduce.experiment("torus")
    for run in ("a", "b"):
        c1, c2 = _small(e1, e2, seed=3)
        e1.run(c1, tmp_path / run)
        e2.run(c2, tmp_path / run)
    c1, c2 = _small(e1, e2, seed=4)
    e2.run(c2, tmp_path / "c")
    for name in ("figure1_curves", "figure1_gaps", "torus_pixels", "torus_stats", "torus_truth"):
        a = provenance.read_table(tmp_path / "a" / "results" / f"{name}.parquet")
        b = provenance.read_table(tmp_path / "b" / "results" / f"{name}.parquet")
        pd.testing.assert_frame_equal(a, b)
        assert a.attrs["provenance"] == b.attrs["provenance"]
    # another seed samples other pixels for the truth check
    a = provenance.read_table(tmp_path / "a" / "results" / "torus_truth.parquet")
    c = provenance.read_table(tmp_path / "c" / "results" / "torus_truth.parquet")
    assert not (a[["x", "y"]].to_numpy().tolist() == c[["x", "y"]].to_numpy().tolist())


def test_report_links_the_study_sections_present(quick):
    out, _ = quick
    (out / "paper" / "drift.md").write_text("# Recurrence drift\n\ntext\n")
    text = report.build(out, mode="quick")
    assert "- [Recurrence drift](drift.md)" in text
    (out / "paper" / "drift.md").unlink()
    assert "- none yet" in report.build(out, mode="quick")


@pytest.mark.slow
def test_full_form_runs_and_agrees(tmp_path):
    res = reproduce.run(tmp_path, full=True, quiet=True, log=lambda *a: None)
    t = _tables(tmp_path)
    assert report.build(tmp_path, mode="full") == res["report"].read_text()
    assert t["figure1_gaps"].attrs["provenance"]["lights"] >= 1024
    assert t["torus_truth"].within_bound.all()
    for ref in _report_figures(res["report"].read_text()):
        assert (res["report"].parent / ref).resolve().exists(), ref


def test_torus_under_a_point_light(quick):
    # every light method rendered, compared with per-pixel shading in 8 bits; incremental is
    # per-pixel's model exactly (a few u apart), the L-interpolating methods are not
    out, _ = quick
    t = _tables(out)
    st = t["torus_point_stats"].set_index(["light_method", "metric"]).value
    prov = t["torus_point_stats"].attrs["provenance"]
    lms = prov["config"]["point_methods"]
    assert set(t["torus_point_pixels"].light_method) == set(lms)
    assert st[("per-pixel", "max 8-bit levels from per-pixel")] == 0
    assert st[("incremental", "max |diffuse - per-pixel|")] < 64 * 2.0 ** -24
    assert st[("lerp-L", "max |diffuse - per-pixel|")] > 100 * st[("incremental", "max |diffuse - per-pixel|")]
    # the Blinn term: incremental's half vector is per-pixel's exactly (rounding apart), the
    # interpolated one is not; the image carries it (a highlight: some pixel's term > 0.5)
    assert st[("incremental", "max |specular - per-pixel|")] < 2 ** 10 * 2.0 ** -24
    assert st[("lerp-L", "max |specular - per-pixel|")] > 10 * st[("incremental", "max |specular - per-pixel|")]
    px = t["torus_point_pixels"]
    assert px[px.light_method == "per-pixel"].specular.max() > 0.5
    for name in ("torus_point_methods", "torus_point_diff"):
        assert (out / "figures" / f"{name}.png").exists()
    assert "The torus under a point light" in (out / "paper" / "README.md").read_text()


def test_point_renderer_surface_points_project_to_their_pixels():
    # each span's end points, unprojected from the pixel centre and its 1/z, lie on the
    # pixel's ray at its depth: the camera projects them back to the pixel centres
    from accuracy.render import Camera, raster, torus
    from accuracy.render.point import span_points

    cam = Camera(width=96, height=96)
    spans = raster.walk(torus(1.0, 0.4, 12, 6), cam)
    xa, xb, za, zb = span_points(cam, spans)
    for x, z, col in ((xa, za, spans.i0), (xb, zb, spans.i1)):
        px, py, iz = cam.project(x)
        np.testing.assert_allclose(px, col + 0.5, atol=1e-9)
        np.testing.assert_allclose(py, spans.row + 0.5, atol=1e-9)
        np.testing.assert_allclose(1 / iz, z, rtol=1e-12)


def test_fast_phong_companion_follows_the_models(quick):
    out, _ = quick
    t = _tables(out)
    fast, ang, curves = t["figure1_fast_phong"], t["figure1_angular"], t["figure1_curves"]
    text = (out / "paper" / "README.md").read_text()
    info = fast.attrs["provenance"]
    assert info["fast_sample"]["seed"] == info["seed"] and info["fast_sample"]["scanlines"] >= 8
    model = fast[(fast.over == "scanline") & (fast.dtype == "float64")
                 & (fast.metric == "model: max |exact method - exact phong|")].set_index("method")
    # Phong's and Duff's models are Phong's: no model gap; the approximations have one
    assert model.value["phong"] == 0 and model.value["duff"] == 0
    assert (model.value.drop(["phong", "duff"]) > 0).all()
    section = text[text.index("### The fast-Phong methods against exact Phong"):].splitlines()
    for m, g in model.iterrows():      # the section's first table is the scanline's
        line = next(l for l in section if l.startswith(f"| {m} | "))
        assert report.num(g.value) in line and report.num(g.grey_levels) in line, m
    # the quadratic passes through exact Phong at t = 0, 1/2, 1 (its model, by construction)
    q = curves[(curves.curve == "exact method - exact phong") & (curves.method == "quadratic")].set_index("n")
    k = int(q.index.max())
    assert max(abs(q.value[0]), abs(q.value[k // 2]), abs(q.value[k])) <= 1e-15
    # angular at the terminator: an odd table has cos(pi/2) there, an even one an entry
    # sin(pi / (2 (N - 1))) to one side or the other
    at = ang[(ang.over == "terminator") & (ang.metric == "exact angular at the terminator (t = 1/2)")]
    for r in at.itertuples():
        want = 0.0 if r.parity == "odd" else r.half_step
        assert abs(r.value - want) <= 1e-15, r.table
    # the table alone (against exact slerp): R |cos a - cos a_i| with |a - a_i| <= h/2 and
    # R <= 1 is at most 2 sin(h/4), h = pi / (N - 1)
    tab = ang[ang.metric == "table: max |exact angular - exact slerp|"]
    h = np.pi / (tab.table.to_numpy(float) - 1)
    assert (tab.value.to_numpy() <= 2 * np.sin(h / 4) * (1 + 1e-12)).all()
    # the fast-Phong renders of the torus: images, difference images and 8-bit rows
    for key in (("bishop-weimer-triangle", "float32", "jax-jit"), ("quadratic-triangle", "float32", "jax-jit"),
                ("duff", "float32", "jax-jit"), ("angular", "float32", "jax-jit")):
        assert (out / "figures" / f"torus_{fig2.name(*key)}.png").exists()
        assert (out / "figures" / f"torus_diff_{fig2.name(*key)}.png").exists()
    tt = t["torus_truth"]
    tri = tt[tt.method.str.endswith("-triangle")]
    assert len(tri) and tri.within_bound.all()
