"""The short-span study (issue 12) and the bench package's structure: fits, break-even points,
the renderer's spans, well-formed records, the targets as data, the one machine probe.

No test here asserts a time: the benchmark is a measurement.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from accuracy import native, provenance
from accuracy.bench import BenchConfig, fits, frames, machine, run, short_spans, spans, targets
from accuracy.bench.report import markdown


def test_fit_line_recovers_setup_and_pixel_cost():
    n = np.array([2, 3, 5, 8, 9, 17, 33, 65, 257, 1025])
    a, b = 40e-9, 0.7e-9
    fit = fits.fit_line(n, a + b * n)
    assert fit["setup_seconds"] == pytest.approx(a) and fit["pixel_seconds"] == pytest.approx(b)
    assert fit["setup_in_pixels"] == pytest.approx(a / b) and fit["max_rel_residual"] < 1e-9
    # 5 % multiplicative noise: still within 10 % of both
    noisy = (a + b * n) * np.random.default_rng(0).uniform(0.95, 1.05, n.size)
    fit = fits.fit_line(n, noisy)
    assert fit["setup_seconds"] == pytest.approx(a, rel=0.1) and fit["pixel_seconds"] == pytest.approx(b, rel=0.1)
    np.testing.assert_allclose(fits.line_at(fit, n), fit["setup_seconds"] + fit["pixel_seconds"] * n)


def _line(a, b):
    return {"setup_seconds": a, "pixel_seconds": b}


@pytest.mark.parametrize("fit,against,how,samples", [
    (_line(50, 1), _line(10, 3), "above", 20.0),      # 50 + n = 10 + 3 n at n = 20
    (_line(5, 1), _line(10, 3), "always", 1.0),
    (_line(50, 4), _line(10, 3), "never", math.inf),
    (_line(5, 4), _line(10, 3), "below", 5.0),         # cheaper setup, dearer pixels
    (_line(10, 3), _line(10, 3), "always", 1.0),
])
def test_break_even_cases(fit, against, how, samples):
    be = fits.break_even(fit, against)
    assert be["how"] == how and be["samples"] == pytest.approx(samples)
    if math.isfinite(samples):
        assert be["k"] == pytest.approx(samples - 1)
        if how in ("above", "below"):        # the two lines meet there
            assert fits.line_at(fit, samples) == pytest.approx(fits.line_at(against, samples))


def test_fixed_pixels_a_run():
    for k in (1, 2, 7, 1024):
        S = spans.scanlines_for(2 ** 20, k)
        assert abs(S * (k + 1) - 2 ** 20) <= (k + 1) / 2
    assert spans.scanlines_for(10, 1024) == 1


def test_torus_spans_are_the_renderers():
    from accuracy.render import Camera, raster, render, torus

    mesh, camera, sp, visible = frames.torus_spans(12, 6, 64)
    ref = raster.walk(torus(1.0, 0.4, 12, 6), Camera(width=64, height=64))
    np.testing.assert_array_equal(sp.pixels, ref.pixels)
    np.testing.assert_array_equal(sp.row, ref.row)
    assert visible == raster.visible(ref)[0].size
    d = frames.distribution(sp, visible)
    assert sum(d["histogram"].values()) == d["spans"] == sp.pixels.size
    assert sum(px * c for px, c in d["histogram"].items()) == d["span_pixels"] == sp.pixels.sum()
    assert d["percentiles"]["p10"] <= d["median"] <= d["percentiles"]["p90"] <= d["max"]
    # the frame shades exactly the calls the renderer makes
    for method in ("demoivre", "gouraud"):
        frame = render(mesh, camera, method=method)
        calls = frames.frame_calls(method, mesh, camera, sp)
        assert len(calls) == len(frame.calls)
        for a, b in zip(calls, frame.calls):
            np.testing.assert_array_equal(a.na, b.na)
            np.testing.assert_array_equal(a.k, b.k)
        once, computed = frames.frame_program(method, mesh, camera, sp, dtype="float32", setup="acos")
        once()
        channels = 1 if method == "gouraud" else 2
        assert computed >= channels * len(calls) * 0 + channels * sp.pixels.sum()


TINY = dict(span_k=(1, 7, 1024), span_pixels=512, span_repeats=1, span_setups=("acos", "atan2", "halving:3"),
            setup_scanlines=256, torus_meshes=((12, 6), (48, 24)), torus_size=64, frame_repeats=1,
            dtypes=("float32",), backends=("jax", "numpy"), input_sets=2)


# the tests reading the module's short-span run share one xdist worker: it runs once
ON_ONE_WORKER = pytest.mark.xdist_group("short_spans")


@pytest.fixture(scope="module")
def short():
    cfg = BenchConfig(**TINY)
    return run_tiny(cfg)


def run_tiny(cfg):
    return short_spans.run_short_spans(cfg, ("demoivre", "phong"), log=lambda *_: None)


@ON_ONE_WORKER
def test_short_span_records_are_well_formed(short):
    c = short["config"]
    assert c["seed"] == 0 and c["span_k"] == [1, 7, 1024] and c["methods"] == ["demoivre", "phong"]
    assert short["environment"]["machine"]["cpu"] and short["environment"]["versions"]["jax"]
    cases = {("demoivre", s) for s in TINY["span_setups"]} | {("phong", "acos")}
    pipe = [r for r in short["spans"] if r["timed"] == "shading.pipeline"]
    assert {(r["method"], r["setup"]) for r in pipe} == cases
    for r in short["spans"]:
        for key in ("method", "setup", "dtype", "arithmetic", "k", "scanlines", "pixels", "ns_per_pixel", "floor_ratio"):
            assert key in r, key
        assert r["arithmetic"] == "jax-jit" and r["pixels"] == r["scanlines"] * (r["k"] + 1)
        assert r["ns_per_pixel"] == pytest.approx(1e9 * r["seconds"] / r["pixels"])
        assert r["floor_ratio"] == pytest.approx(r["seconds"] / r["floor_seconds"])
        assert {x["k"] for x in short["spans"] if (x["method"], x["setup"]) == (r["method"], r["setup"])} == {1, 7, 1024}
    timed = {r["timed"] for r in short["spans"]}
    assert timed == {"shading.pipeline", "jitted full", "kernel alone", "values alone", "before the kernel"}
    # the pipeline's parts timed with the setup the target is judged on
    ch = short["cheapest_setup"]
    assert {r["parts_setup"] for r in short["spans"] if r["setup"] in ("values", "fields")} == {
        ch["cheapest"]["setup"] if ch else "acos"}
    # a fit per (method, setup, dtype, timed) but the floor, its a and b in ns
    fit_keys = {(f["method"], f["setup"], f["timed"]) for f in short["fits"]}
    assert {(m, s, "shading.pipeline") for m, s in cases} <= fit_keys
    for f in short["fits"]:
        assert f["setup_ns"] == pytest.approx(1e9 * f["setup_seconds"]) and f["k"] == [1, 7, 1024]
    # break-even against Phong for every other case, with the torus share where it is cheaper
    assert {(r["method"], r["setup"]) for r in short["break_even"]} == cases - {("phong", "acos")}
    for r in short["break_even"]:
        assert r["how"] in ("above", "below", "always", "never") and 0 <= r["torus_share_cheaper"] <= 1
    # setups alone: every setup and the geometry, both arithmetics, acos's ratio to itself 1
    got = {(r["setup"], r["arithmetic"]) for r in short["setups"]}
    assert got == {(s, a) for s in ("geometry",) + TINY["span_setups"] for a in ("jax-jit", "numpy")}
    assert all(r["ratio_acos"] == pytest.approx(1.0) for r in short["setups"] if r["setup"] == "acos")
    # frames: every case on every mesh, Phong's ratio to itself 1
    assert {(r["mesh"], r["method"], r["setup"]) for r in short["frames"]} == {
        (m, a, b) for m in ("12x6", "48x24") for a, b in cases}
    assert all(r["ratio_phong"] == pytest.approx(1.0) for r in short["frames"] if r["method"] == "phong")
    assert set(short["distribution"]) == {"12x6", "48x24"}
    json.dumps(short, allow_nan=True)          # the JSON file holds it


@ON_ONE_WORKER
def test_numpy_operation_costs(short):
    """Every format's multiply cost and every setup's operation count; the counts are the
    jaxpr's floating-point primitives of the same code: acos's setup is a few operations
    around one library call, halving:3 is polynomials and halvings, the geometry the
    dot and cross products of two 3-vectors."""
    (rec,) = short["numpy_ops"]
    assert rec["dtype"] == "float32" and rec["arithmetic"] == "numpy" and rec["multiply_ns_per_element"] > 0
    ops = rec["float_ops"]
    assert set(ops) == {"geometry"} | set(TINY["span_setups"])
    assert 1 <= ops["acos"] <= 12 and ops["acos"] == ops["atan2"]
    assert ops["halving:3"] > 8 * ops["acos"]
    assert ops["geometry"] >= 3 + 3 + 9      # c, s: two 3-term dot products; the cross product
    from accuracy.bench.spans import float_ops
    assert float_ops("halving:3", "float32") < float_ops("halving:4", "float32")   # one more halving


@ON_ONE_WORKER
def test_cheapest_setup_and_target_follow_the_data(short):
    t = targets.TARGETS["accurate_setup"]
    acc = short["setup_accuracy"]
    if not acc:
        pytest.skip("no trig-free Pareto table in this checkout")
    # atan2 is within its own tolerance; acos (806 x atan2's error in float32) is not
    assert acc["atan2"]["accurate"] and acc["atan2"]["error_ratio_atan2"] == pytest.approx(1.0)
    assert not acc["acos"]["accurate"]
    for s, a in acc.items():
        assert a["accurate"] == (a["error_ratio_atan2"] <= t.limit)
    ch = short["cheapest_setup"]
    timed = {r["setup"]: r["ns_per_scanline"] for r in short["setups"] if r["arithmetic"] == "jax-jit"}
    assert ch["cheapest"]["setup"] == min(ch["accurate"], key=timed.get)
    assert set(ch["accurate"]) == {s for s, a in acc.items() if a["accurate"]}
    tg = short["target"]
    assert (tg["method"], tg["setup"], tg["k"], tg["k_ref"]) == ("demoivre", ch["cheapest"]["setup"], 7, 1024)


def test_target_is_judged_at_k7_against_1024():
    cfg = BenchConfig(**dict(TINY, span_k=(7, 1024), span_setups=("atan2",), torus_meshes=(), backends=("jax",)))
    res = short_spans.run_short_spans(cfg, ("demoivre",), log=lambda *_: None)
    tg = res["target"]
    by = {(r["setup"], r["k"]): r for r in res["spans"] if r["method"] == "demoivre"}
    assert (tg["k"], tg["k_ref"]) == (targets.TARGETS["short_span"].params["k"], targets.TARGETS["short_span"].params["k_ref"])
    assert tg["ratio"] == pytest.approx(by[(tg["setup"], 7)]["ns_per_pixel"] / by[(tg["setup"], 1024)]["ns_per_pixel"])
    assert tg["met"] == (tg["ratio"] <= targets.TARGETS["short_span"].limit)
    assert tg["budget_ns_per_scanline"] == pytest.approx(2 * by[(tg["setup"], 1024)]["ns_per_pixel"] * 8)
    # the breakdown: the flags are the pipeline less its values alone; the rest the pipeline
    # less what precedes the kernel and less the kernel alone
    pipe = by[(tg["setup"], 7)]["ns_per_scanline"]
    assert tg["flags_ns_per_scanline"] == pytest.approx(pipe - by[("values", 7)]["ns_per_scanline"])
    assert tg["rest_ns_per_scanline"] == pytest.approx(
        pipe - by[("kernel", 7)]["ns_per_scanline"] - by[("fields", 7)]["ns_per_scanline"])


@ON_ONE_WORKER
def test_report_reads_the_targets_and_draws_the_figure(short, tmp_path):
    from accuracy.bench.figure import ns_per_pixel_figure

    text = markdown({"short_spans": short, "records": []})
    for t in ("short_span", "accurate_setup"):
        if t == "accurate_setup" and not short["setup_accuracy"]:
            continue
        assert targets.TARGETS[t].what in text
    for heading in ("### Cost against span length", "### Break-even span length against Phong",
                    "### Angle setups alone", "### The torus, per frame", "jax-jit", "seed 0"):
        assert heading in text, heading
    png = ns_per_pixel_figure(short, tmp_path / "f.png")
    assert png.stat().st_size > 1000


def test_targets_are_data():
    t = targets.TARGETS
    assert t["short_span"].limit == 2.0 and t["short_span"].params["k"] == 7
    assert t["accurate_setup"].limit == 1.2 and t["truth_rate"].at_least
    assert t["demoivre_floor_ratio"].met(1.4) and not t["demoivre_floor_ratio"].met(1.6)
    assert t["truth_rate"].met(2e6) and t["reported_floor_ratio"].met(9.0) is None
    assert t["short_span"].met(None) is None


def test_one_machine_probe():
    text = "processor\t: 0\nmodel name\t: Test CPU\nflags\t\t: fpu fma avx2 avx512f\n\nprocessor\t: 1\nflags\t\t: x\n"
    got = machine.parse_cpuinfo(text)
    assert got["model name"][1] == "Test CPU" and got["flags"][0] == "flags\t\t: fpu fma avx2 avx512f"
    # the bench, the provenance and the native kernels read the one probe
    assert native._cpu_signature() == machine.cpu_signature()
    assert provenance.machine_key()["cpu"].endswith(machine.cpu_signature())
    assert provenance.collect()["machine"] == machine.platform_name()
    assert machine.environment()["machine"]["simd"] == machine.simd_flags()
    pkg = Path(provenance.PACKAGE)
    readers = [p.relative_to(pkg).as_posix() for p in pkg.rglob("*.py") if '"/proc/cpuinfo"' in p.read_text()
               or "'/proc/cpuinfo'" in p.read_text()]
    assert readers == ["bench/machine.py"], readers


def test_merge_keeps_the_other_sections():
    old = {"environment": {"a": 1}, "config": {}, "floors": {"f": 1}, "records": [1], "inner_loop": [],
           "scaling": {"s": 1}, "truth": [1], "memory": [1], "short_spans": {"old": True}}
    new = {"short_spans": {"new": True}}
    got = run.merge(old, new, ["short-spans"])
    assert got["short_spans"] == {"new": True} and got["records"] == [1] and got["scaling"] == {"s": 1}


def test_package_files_stay_small():
    pkg = Path(provenance.PACKAGE) / "bench"
    sizes = {p.name: len(p.read_text().splitlines()) for p in pkg.glob("*.py")}
    assert max(sizes.values()) <= 400, sizes


def test_short_span_verdict_names_the_part_over_the_budget():
    from accuracy.bench.spans_report import _what_bounds_it

    t = {"met": False, "setup": "halving:3", "budget_ns_per_scanline": 10.0, "floor_ns_per_scanline": 4.0}
    before = _what_bounds_it({**t, "fields_ns_per_scanline": 20.0, "kernel_ns_per_scanline": 7.0})[0]
    assert "before the kernel 20.0 ns (2.00 x)" in before and "alone exceeds the whole budget" in before
    assert "exceeds it too" not in before
    both = _what_bounds_it({**t, "fields_ns_per_scanline": 20.0, "kernel_ns_per_scanline": 12.0})[0]
    assert "exceeds it too" in both
    kernel = _what_bounds_it({**t, "fields_ns_per_scanline": 5.0, "kernel_ns_per_scanline": 12.0})[0]
    assert "The kernel alone exceeds" in kernel
    neither = _what_bounds_it({**t, "fields_ns_per_scanline": 6.0, "kernel_ns_per_scanline": 6.0})[0]
    assert "their sum does" in neither
    assert _what_bounds_it({**t, "met": True, "fields_ns_per_scanline": 1.0}) == []


def test_frame_verdicts_name_the_fastest_cosine_and_accurate_methods():
    from accuracy.bench.frames_report import _fastest_accurate, _fastest_cosine

    acc = {"maclaurin:8": {"accurate": False, "error_ratio_atan2": 4.7e5},
           "halving:3": {"accurate": True, "error_ratio_atan2": 1.18}}
    ranked = [{"method": "gouraud", "setup": "acos", "seconds": 1e-3, "ratio_phong": 0.3},
              {"method": "demoivre", "setup": "maclaurin:8", "seconds": 2e-3, "ratio_phong": 0.6},
              {"method": "demoivre", "setup": "halving:3", "seconds": 3e-3, "ratio_phong": 0.9}]
    cos = _fastest_cosine(ranked, acc)
    assert "demoivre (maclaurin:8, its float32 setup error 4.7e+05 x atan2's), 2.00 ms, 0.60 x" in cos
    good = _fastest_accurate(ranked, acc)
    assert "demoivre (halving:3, its float32 setup error 1.18 x atan2's), 3.00 ms, 0.90 x" in good
    assert _fastest_cosine(ranked[1:], acc) == ""          # the fastest already interpolates the cosine
    assert _fastest_accurate(ranked[:2], acc) == ""        # no accurate setup among them
