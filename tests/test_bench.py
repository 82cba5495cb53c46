"""The benchmark runs and writes well-formed records; the fast kernel layout keeps every rounding.

No test here asserts a time: the benchmark is a measurement.
"""

import json

import numpy as np
import pytest

from accuracy import backends, bench, cli, methods, native, samples, shading

RECURRENCES = [m for m, v in methods.METHODS.items() if v.recurrence]


def _with_scan_recur(monkeypatch):
    shading._jitted.cache_clear()
    monkeypatch.setattr(backends, "_jax_recur", backends._jax_scan_recur)


@pytest.mark.parametrize("dtype,ks", [("float32", (1, 2, 17)), ("bfloat16", (17,))])
def test_tiled_recurrence_is_bitwise_the_scan(monkeypatch, dtype, ks):
    na, nb, light, _ = samples.scanlines(9, seed=2)
    cases = [(m, k) for m in RECURRENCES for k in ks]
    tiled = [shading.shade(m, na, nb, light, k, dtype=dtype) for m, k in cases]
    _with_scan_recur(monkeypatch)
    try:
        for (m, k), t in zip(cases, tiled):
            np.testing.assert_array_equal(t, shading.shade(m, na, nb, light, k, dtype=dtype),
                                          err_msg=f"{m} k={k}")
    finally:
        shading._jitted.cache_clear()


@pytest.mark.slow
@pytest.mark.parametrize("dtype", ["float16", "bfloat16", "float32", "float64"])
def test_tiled_recurrence_is_bitwise_the_scan_everywhere(monkeypatch, dtype):
    na, nb, light, _ = samples.scanlines(37, seed=3)
    view = samples.sphere(np.random.default_rng(1), 37)
    cases = [((m, k), {}) for m in RECURRENCES for k in (1, 2, 3, 15, 16, 17, 33, 100)]
    cases += [((m, np.arange(1, 38)), {}) for m in RECURRENCES]
    cases += [((m, 33), dict(view=view, shininess=8.0, eps=0.3, fallback="phong")) for m in RECURRENCES]
    tiled = [shading.shade(m, na, nb, light, k, dtype=dtype, **kw) for (m, k), kw in cases]
    _with_scan_recur(monkeypatch)
    try:
        for ((m, k), kw), t in zip(cases, tiled):
            np.testing.assert_array_equal(t, shading.shade(m, na, nb, light, k, dtype=dtype, **kw))
    finally:
        shading._jitted.cache_clear()


def test_pipeline_gives_what_shade_gives():
    na, nb, light, _ = samples.scanlines(5, seed=4)
    for backend in ("jax", "numpy"):
        run, args = shading.pipeline("demoivre", na, nb, light, 12, backend=backend)
        out, _ = run(*args)
        np.testing.assert_array_equal(np.asarray(out)[0],
                                      shading.shade("demoivre", na, nb, light, 12, backend=backend))


def test_fit_exponent_recovers_a_power_law():
    sizes = np.array([64, 128, 256, 512])
    fit = bench.fit_exponent(sizes, 3e-6 * sizes ** 1.25)
    assert fit["exponent"] == pytest.approx(1.25)
    assert fit["exponent_upper_half"] == pytest.approx(1.25)
    assert fit["max_rel_residual"] > 0.05         # not a straight line


def test_fit_exponent_recovers_a_line_with_a_fixed_part():
    # a fixed 0.3 ms (a setup) plus 0.6 us a unit: power-law exponent well below 1
    sizes = np.array([128, 256, 512, 1024, 2048])
    fit = bench.fit_exponent(sizes, 3e-4 + 6e-7 * sizes)
    assert fit["fixed_seconds"] == pytest.approx(3e-4) and fit["seconds_per_unit"] == pytest.approx(6e-7)
    assert fit["max_rel_residual"] < 1e-9 and fit["exponent"] < 0.9


def test_bench_quick_json_writes_well_formed_records(tmp_path, capsys):
    path = tmp_path / "bench.json"
    md = tmp_path / "performance.md"
    rc = cli.main(["bench", "--quick", "--json", str(path), "--markdown", str(md),
                   "--methods", "demoivre,phong,chebyshev", "--dtypes", "float32",
                   "--scanlines", "64", "--k", "32", "--repeats", "2", "--no-spans",
                   # every section but the point light's and the analysis's, which their own
                   # tests run (tests/test_bench_point_light.py; below, with both engines)
                   "--only", "methods,scaling,truth,memory,door"])
    assert rc == 0
    result = json.loads(path.read_text())
    assert "point_light" not in result and "short_spans" not in result
    recs = result["records"]
    assert {(r["method"], r["backend"]) for r in recs} == {
        (m, b) for m in ("demoivre", "phong", "chebyshev") for b in ("jax", "numpy")}
    floor = result["floors"]["float32"]
    for r in recs:
        for key in bench.RECORD_FIELDS:
            assert key in r, key
        assert (r["dtype"], r["scanlines"], r["k"]) == ("float32", 64, 32)
        assert r["seconds"] > 0 and np.isfinite(r["seconds"])
        assert r["pixels_per_second"] == pytest.approx(64 * 33 / r["seconds"])
        # over the floor timed in the method's own rounds (jax), numpy's fill (numpy)
        fl = r["floor_seconds"]
        assert fl > 0 and r["floor_ratio"] == pytest.approx(r["seconds"] / fl)
        if r["backend"] == "numpy":
            assert fl == floor["numpy"]["seconds"]
        else:
            assert r["floor_ratio_hot"] > 0 and r["page_faults"] >= 0
        if methods.METHODS[r["method"]].recurrence and r["backend"] == "jax":
            assert r["kernel_floor_ratio"] == pytest.approx(r["kernel_seconds"] / fl)
            has = r["method"] in native.METHODS and native.available()
            assert (r.get("xla_loop_seconds", 0) > 0) == has       # timed against XLA's loop
    for regime in ("fresh", "hot", "warm", "cold", "numpy"):
        assert floor[regime]["seconds"] > 0
    env = result["environment"]
    assert env["machine"]["cores"] >= 1 and env["versions"]["jax"]
    assert env["native"] == native.describe() and env["allocator"]["malloc"]
    assert {r["backend"] for r in result["inner_loop"]} == {"jax", "numpy"}
    for s in result["scaling"].values():
        assert len(s["values"]) == len(s["seconds"]) and np.isfinite(s["exponent"])
    assert {r["fast"] for r in result["truth"]} == {True, False}
    for r in result["truth"]:
        rates = r["pixels_per_cpu_second_runs"]
        assert r["pixels_per_second"] > 0 and len(rates) == r["runs"] >= 1
        assert min(rates) <= r["pixels_per_cpu_second"] <= max(rates)
    mem = result["memory"]
    assert [r["scanlines"] for r in mem] == [2 * 64, 8 * 64]
    assert all(r["peak_rss_bytes"] > 0 and r["chunks"] * r["chunk"] == r["scanlines"] for r in mem)
    door = result["door"]          # shade against its pipeline, same rounds, at both sizes
    assert {(r["method"], r["scanlines"], r["k"]) for r in door["records"]} == {
        (m, S, k) for m in ("demoivre", "phong", "chebyshev") for S, k in bench.QUICK["door_sizes"]}
    for r in door["records"]:
        assert r["ratio"] == pytest.approx(r["seconds_shade"] / r["seconds_pipeline"]) and r["runs"] == 3
        # the door's parts alone, in the same rounds: each a positive time
        assert all(r[f"seconds_{p}"] > 0 for p in ("configure", "prologue", "epilogue")), r
    text = md.read_text()
    assert "## Floors" in text and "demoivre" in text and "## The front door" in text
    assert "| configure ms | prologue ms | epilogue ms | rest ms |" in text
    # a results file from before the parts renders without them
    from accuracy.bench import door as door_mod

    legacy = {**door, "records": [{k: v for k, v in r.items() if not k.startswith("seconds_") or k in (
        "seconds_shade", "seconds_pipeline", "seconds_shade_min", "seconds_pipeline_min")} for r in door["records"]]}
    assert "configure ms" not in "\n".join(door_mod.section(legacy))
    # the tables regenerate from the JSON alone
    assert cli.main(["bench", "--report", str(path)]) == 0
    assert "## Methods" in capsys.readouterr().out


def test_bench_merges_one_section_and_keeps_the_others(tmp_path):
    # --only door --merge: the door's records (with their own environment) replace only its
    # section; every other measured number and its provenance stays as it was
    path = tmp_path / "bench.json"
    old = {"environment": {"date": "then"}, "config": {"scanlines": 1}, "records": [{"seconds": 1.0}],
           "floors": {}, "inner_loop": [], "scaling": {}, "truth": [], "memory": [], "short_spans": {"x": 1}}
    path.write_text(json.dumps(old))
    rc = cli.main(["bench", "--quick", "--json", str(path), "--only", "door", "--merge",
                   "--methods", "phong", "--repeats", "2"])
    assert rc == 0
    new = json.loads(path.read_text())
    assert {k: v for k, v in new.items() if k not in ("door", "json_path")} == old
    assert [r["method"] for r in new["door"]["records"]] == ["phong"] * len(bench.QUICK["door_sizes"])
    assert new["door"]["environment"]["machine"]["cores"] >= 1


def test_bench_analysis_section_times_the_bound_against_its_kernel(tmp_path):
    # --only analysis: per method a record with both medians from the same run, their
    # ratio against the target's limit, and the report's section and targets row
    path = tmp_path / "bench.json"
    rc = cli.main(["bench", "--quick", "--json", str(path), "--only", "analysis", "--methods", "demoivre,slerp"])
    assert rc == 0
    res = json.loads(path.read_text())
    recs = res["analysis"]["records"]
    assert [(r["method"], r["engine"]) for r in recs] == [
        ("demoivre", "jit"), ("demoivre", "numpy"), ("slerp", "jit"), ("slerp", "numpy")]
    for r in recs:
        assert r["seconds_analysis"] > 0 and r["seconds_kernel"] > 0
        assert r["ratio"] == pytest.approx(r["seconds_analysis"] / r["seconds_kernel"])
        # the kernel back to back (the ratio's) and in the analysis's rounds, both kept
        assert r["seconds_kernel_interleaved"] > 0
        assert r["ratio_interleaved"] == pytest.approx(r["seconds_analysis"] / r["seconds_kernel_interleaved"])
        assert r["limit"] == bench.TARGETS["analysis_speed"].limit and r["met"] == (r["ratio"] <= r["limit"])
    assert "## The cost of the analysis" in bench.markdown(res)
    from accuracy.bench.analysis import analysis_rows

    rows = analysis_rows(res["analysis"])             # the targets table's row: demoivre's, compiled
    assert len(rows) == 1 and "`analysis.bound` (engine jit) over the jax kernel" in rows[0][0]
    assert rows[0][3] == recs[0]["met"]
    # a results file from before the engines: its (numpy) records still give the row
    legacy = {**res["analysis"], "records": [{k: v for k, v in r.items() if k != "engine"} for r in recs[1::2]]}
    rows = analysis_rows(legacy)
    assert len(rows) == 1 and "(engine numpy)" in rows[0][0] and rows[0][3] == recs[1]["met"]


def test_bench_rejects_unknown_names():
    assert cli.main(["bench", "--quick", "--methods", "nope"]) == 2
