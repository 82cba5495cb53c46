"""The sweep runner: stable chunk ids, atomic chunk files, the truth cache, the same
table from local processes and from a local Dask cluster, exact resumption after a
kill part way; a run writes only under its --out, never a quick report over a full
one, nor a --select (partial) report over a whole-grid one, and --select never with
--refresh-committed; chunks keyed on the code and the machine that compute them, truth
on the code alone (and, for eps > 0, on the branch taken); the full-grid sections say
where their tables came from; damaged chunk files set aside and recomputed."""

from __future__ import annotations

import contextlib
import fnmatch
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import accuracy
import accuracy.sweep.cli as sweep_cli
from accuracy import cli as accuracy_cli
from accuracy import native, provenance, shading, truth
from accuracy.samples import scanlines
from accuracy.studies import _report, drift, small_angle, trig_free
from accuracy.sweep import cache as cache_mod
from accuracy.sweep import store
from accuracy.sweep.cache import TruthCache
from accuracy.sweep.cli import report_dirs, report_root, run_and_report
from accuracy.sweep.grid import Block, Grid, chunk_id
from accuracy.sweep.runner import STUDIES, load_study, parse_select, run, run_task

REPO = Path(accuracy.__file__).resolve().parents[1]

# A small part of the quick drift grid: three methods in float32, every quick k (a
# recurrence, a direct method, an interpolation of intensities; none of the four whose
# chunks also attribute the derived bound, drift.DECOMPOSED, which cost seconds a chunk)
SELECT = {"variant": {"demoivre-prefix", "slerp", "gouraud"}, "dtype": {"float32"}}
SELECT_ARGS = ["--select", "variant=demoivre-prefix,slerp,gouraud", "--select", "dtype=float32"]
# provenance columns say where a row was made, not what was measured
PROVENANCE = {"git_commit", "git_dirty", "versions", "xla_flags", "machine", "native", "sweep_params", "sweep",
              "code_hash"}
# one chunk of the quick drift grid (gouraud, float32, every quick k, both arithmetics)
ONE = {"variant": {"gouraud"}, "dtype": {"float32"}}


def measured(df: pd.DataFrame) -> pd.DataFrame:
    cols = [c for c in df.columns if c not in PROVENANCE]
    return df[cols].reset_index(drop=True)


def test_chunk_ids_are_stable_and_distinct():
    g = Grid("t", (Block("b", {"x": [1, 2], "y": ["a", "b"], "z": [0.5, 1.5]}, chunk_by=("x", "y")),))
    a, b = g.chunks(), g.chunks()
    assert [c.id for c in a] == [c.id for c in b]
    assert len({c.id for c in a}) == 4
    assert all(c.params["z"] == [0.5, 1.5] for c in a)
    # the id is a function of the parameters alone, not of their order
    assert chunk_id("t", {"x": 1, "y": "a"}) == chunk_id("t", {"y": "a", "x": 1})
    assert chunk_id("t", {"x": 1, "y": "a"}) != chunk_id("t", {"x": 1, "y": "b"})
    assert chunk_id("t", {"x": 1}) != chunk_id("u", {"x": 1})


def test_every_study_grid_is_well_formed():
    for name in STUDIES:
        mod = load_study(name)
        for quick in (True, False):
            chunks = mod.grid(quick).chunks()
            assert len({c.id for c in chunks}) == len(chunks) > 0


def test_a_chunk_without_rows_leaves_the_columns_types(tmp_path):
    # a chunk whose cases were all refused has no rows; read with the others, the table's
    # columns keep their types (an empty frame's object columns made them all object)
    code = "c0de" * 16
    full = pd.DataFrame({"metric": ["max_abs", "over"], "k": [8, 8], "value": [1.0, 0.0]})
    empty = pd.DataFrame([], columns=list(full.columns))          # as a study builds its rows
    assert (empty.dtypes == object).all()
    for i, df in (("t-000", full), ("t-001", empty), ("t-002", full)):
        store.write_chunk(tmp_path, code, "t", i, df, {"a": i})
    back = store.read_chunks(tmp_path, code, ["t-000", "t-001", "t-002"])
    assert len(back) == 4 and back["value"].dtype == np.float64 and back["k"].dtype == np.int64
    alone = store.read_chunks(tmp_path, code, ["t-001"])
    assert len(alone) == 0 and list(alone.columns[:3]) == list(full.columns)


def test_chunk_files_are_atomic_and_stale_temporaries_removed(tmp_path):
    df = pd.DataFrame({"metric": ["max_abs"], "value": [1.0]})
    code = "c0de" * 16
    store.write_chunk(tmp_path, code, "t", "t-000", df, {"a": 1})
    assert store.done_ids(tmp_path, code) == {"t-000"}
    assert store.done_ids(tmp_path, "0" * 64) == set()     # another code has written nothing
    stale = store.chunk_dir(tmp_path, code) / ".t-001.parquet.abc.tmp"
    stale.write_bytes(b"half a file")
    assert store.done_ids(tmp_path, code) == {"t-000"}    # a temporary is never a finished chunk
    assert store.clean_stale(tmp_path) == 1 and not stale.exists()
    back = store.read_chunks(tmp_path, code, ["t-000"])
    assert back.loc[0, "value"] == 1.0 and back.loc[0, "chunk"] == "t-000"
    assert "git_commit" in back.columns and "versions" in back.columns
    assert back.loc[0, "code_hash"] == code


def test_truth_cache_hits_by_rounded_input(tmp_path):
    na, nb, light, _ = scanlines(3, seed=5)
    c1 = TruthCache(tmp_path)
    a = c1.shade("demoivre", na, nb, light, 8, dtype="float32")
    c2 = TruthCache(tmp_path)                               # a fresh process would see the file
    b = c2.shade("demoivre", na, nb, light, 8, dtype="float32")
    assert c1.misses == 1 and c2.hits == 1 and c2.misses == 0
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, truth.shade("demoivre", na, nb, light, 8, dtype="float32"))
    # inputs that round to the same float32 values share the entry; another k does not
    c2.shade("demoivre", na * (1 + 1e-12), nb, light, 8, dtype="float32")
    assert c2.hits == 2
    c2.shade("demoivre", na, nb, light, 9, dtype="float32")
    assert c2.misses == 1
    assert c1.code == provenance.code_hash()


def test_truth_cache_keys_carry_the_code(tmp_path):
    na, nb, light, _ = scanlines(2, seed=6)
    a = TruthCache(tmp_path, code="a" * 64)
    a.shade("gouraud", na, nb, light, 4, dtype="float32")
    b = TruthCache(tmp_path, code="b" * 64)               # other code: the entry is not its truth
    b.shade("gouraud", na, nb, light, 4, dtype="float32")
    again = TruthCache(tmp_path, code="a" * 64)
    again.shade("gouraud", na, nb, light, 4, dtype="float32")
    assert (a.misses, b.misses, b.hits, again.hits) == (1, 1, 0, 1)


def test_truth_cache_with_eps_keys_on_the_branch_each_backend_took(tmp_path):
    # float32 acos setup: at theta ~ 2.5e-4 numpy's computed theta is under eps = 1e-4 and
    # jax's is not, so the two backends take different branches (truth differs by 2e-4)
    th = np.array([2.5e-4, 2.7e-4, 1e-2])
    na = np.tile([0.0, 0.0, 1.0], (3, 1))
    nb = np.stack([np.sin(th), np.zeros(3), np.cos(th)], -1)
    light = np.tile([0.9, 0.1, 0.4], (3, 1))
    args = dict(dtype="float32", eps=1e-4, fallback="constant")
    masks = {b: shading.fallback_taken("demoivre", na, nb, light, 8, backend=b, **args) for b in ("numpy", "jax")}
    assert (masks["numpy"] != masks["jax"]).any()
    c = TruthCache(tmp_path)
    got = {b: c.shade("demoivre", na, nb, light, 8, backend=b, **args) for b in ("numpy", "jax")}
    assert (c.misses, c.hits) == (2, 0)                  # one entry each
    for b in ("numpy", "jax"):
        np.testing.assert_array_equal(got[b], truth.shade("demoivre", na, nb, light, 8, backend=b, **args))
    assert np.abs(got["numpy"] - got["jax"]).max() > 1e-4
    again = TruthCache(tmp_path)                         # from disk, each its own
    for b in ("numpy", "jax"):
        np.testing.assert_array_equal(again.shade("demoivre", na, nb, light, 8, backend=b, **args), got[b])
    assert (again.misses, again.hits) == (0, 2)
    # a mask given as fell_back: keyed by the mask, evaluated with it
    m = again.shade("demoivre", na, nb, light, 8, fell_back=masks["numpy"], **args)
    np.testing.assert_array_equal(m, got["numpy"])
    assert again.shade("demoivre", na, nb, light, 8, fell_back=~masks["numpy"], **args) is not None
    assert again.misses == 2
    with pytest.raises(ValueError, match="backend"):
        again.shade("demoivre", na, nb, light, 8, **args)
    # eps = 0: no branch, the backend does not matter
    z = TruthCache(tmp_path / "z")
    z.shade("demoivre", na, nb, light, 8, dtype="float32", backend="numpy")
    z.shade("demoivre", na, nb, light, 8, dtype="float32", backend="jax")
    assert (z.misses, z.hits) == (1, 1)


def test_select_parses_and_rejects():
    assert parse_select(["variant=a,b", "dtype=float32"]) == {"variant": {"a", "b"}, "dtype": {"float32"}}
    with pytest.raises(ValueError, match="AXIS=VALUE"):
        parse_select(["variant"])


def test_dask_local_cluster_gives_the_local_process_table(tmp_path):
    pytest.importorskip("dask.distributed")
    procs = run("drift", tmp_path / "p", quick=True, workers=2, progress=False, select=SELECT)
    dask = run("drift", tmp_path / "d", quick=True, scheduler="local:2", processes=False, progress=False,
               select=SELECT)
    assert len(procs) > 0
    pd.testing.assert_frame_equal(measured(procs), measured(dask))


def test_dask_scheduler_address_runs_the_same_chunks(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    sel = {"variant": {"gouraud"}, "dtype": {"float32"}}
    ref = run("drift", tmp_path / "i", quick=True, workers=0, progress=False, select=sel)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = run("drift", tmp_path / "a", quick=True, scheduler=cluster.scheduler_address,
                     progress=False, select=sel)
    pd.testing.assert_frame_equal(measured(ref), measured(remote))


# The resumption test: De Moivre's parallel prefix and Gouraud in float32 and float16
# (float16 runs as a native kernel on a CPU with AVX512-FP16 and through XLA's float32
# elsewhere: the values differ between such machines, but a run and its resumption on one
# machine agree)
RESUME = {"variant": {"demoivre-prefix", "gouraud"}, "dtype": {"float32", "float16"}}
RESUME_ARGS = ["--select", "variant=demoivre-prefix,gouraud", "--select", "dtype=float32,float16"]


def _cli(out, *extra, select=RESUME_ARGS):
    return [sys.executable, "-m", "accuracy.cli", "sweep", "drift", "--quick", "--out", str(out),
            "--no-report", "--no-progress", "--workers", "1", *select, *extra]


def _pool_workers(pid) -> list:
    """The pids of ``pid``'s multiprocessing workers (Linux: from /proc; elsewhere none)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmd = (stat.parent / "cmdline").read_bytes()
        except (OSError, ValueError, IndexError):
            continue
        if ppid == pid and b"spawn_main" in cmd:
            found.append(int(stat.parent.name))
    return found


def _alive(pid) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"                 # a zombie has ended (its parent, init, reaps it)


def test_killed_sweep_resumes_to_exactly_the_uninterrupted_table(tmp_path):
    full = run("drift", tmp_path / "full", quick=True, workers=0, progress=False, select=RESUME)
    code = provenance.code_hash(drift)
    out = tmp_path / "killed"
    proc = subprocess.Popen(_cli(out), start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not store.done_ids(out, code) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = _pool_workers(proc.pid)
    # the sweep alone killed, by its pid: its worker ends with it (mid-chunk), not left computing
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    if sys.platform.startswith("linux"):
        assert workers, "the sweep should have a worker process"
        deadline = time.monotonic() + 20
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(w) for w in workers), "the sweep's worker outlived it"
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)               # whatever is left of its session
    n_grid = len(full["chunk"].unique())
    assert n_grid == 4
    assert 1 <= len(store.done_ids(out, code)) < n_grid, "the kill should land part way"
    assert not store.results_path(out, "drift", quick=True).exists()
    rerun = subprocess.run(_cli(out), capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert "other code" not in rerun.stderr and "could not be read" not in rerun.stderr
    resumed = store.read_results(out, "drift", quick=True)
    assert len(store.done_ids(out, code)) == n_grid
    assert set(full.dtype) == set(resumed.dtype) == {"float32", "float16"}
    pd.testing.assert_frame_equal(measured(full), measured(resumed), check_exact=True)   # value for value
    keys = ["variant", "dtype", "arithmetic", "k", "scanline", "metric"]
    assert not resumed.duplicated(keys).any()
    # every row says which code made it, and the table's provenance says it once
    assert set(resumed.code_hash) == set(full.code_hash) == {code}
    assert store.read_metadata(store.results_path(out, "drift", quick=True))["code_hash"] == code


# -- where a run writes -----------------------------------------------------------------

def _snapshot(*dirs) -> dict:
    """{path: (mtime_ns, sha256)} of every file under ``dirs``."""
    snap = {}
    for d in dirs:
        for p in sorted(Path(d).rglob("*")):
            if p.is_file():
                snap[str(p)] = (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
    return snap


# the tests reading quick_cli_run share one xdist worker, so that its sweep runs once
ON_ONE_WORKER = pytest.mark.xdist_group("quick_cli_run")


@pytest.fixture(scope="module")
def quick_cli_run(tmp_path_factory):
    """``accuracy sweep drift --quick --out OUT`` (two chunks, with the report; methods whose chunks
    do not attribute the derived bound, as SELECT), run from an
    unrelated working directory; the repository's results/, figures/, paper/ snapshotted
    around it."""
    base = tmp_path_factory.mktemp("where")
    cwd, out = base / "cwd", base / "out"
    cwd.mkdir()
    committed = [REPO / d for d in ("results", "figures", "paper")]
    before = _snapshot(*committed)
    res = subprocess.run([sys.executable, "-m", "accuracy.cli", "sweep", "drift", "--quick", "--out", str(out),
                          "--workers", "0", "--no-progress", "--select", "variant=demoivre-prefix,gouraud",
                          "--select", "dtype=float32"], cwd=cwd, capture_output=True, text=True, timeout=300)
    return {"res": res, "cwd": cwd, "out": out, "before": before, "after": _snapshot(*committed)}


@ON_ONE_WORKER
def test_quick_sweep_writes_only_under_its_out(quick_cli_run):
    r = quick_cli_run
    assert r["res"].returncode == 0, r["res"].stderr
    assert r["after"] == r["before"], "the sweep changed the repository's results/, figures/ or paper/"
    assert list(r["cwd"].iterdir()) == [], "the sweep wrote into its working directory"
    out = r["out"]
    assert sorted(p.name for p in out.iterdir()) == ["chunks", "drift_quick.parquet", "figures", "paper",
                                                     "results", "truth"]
    assert (out / "paper" / "drift.md").is_file()
    assert (out / "results" / "drift_summary_quick_selected.parquet").is_file()   # --select: part of the grid
    assert {p.stem for p in (out / "figures").glob("*.png")} == set(drift.FIGURES)
    for p in [out / "paper" / "drift.md", *(out / "figures").glob("*.png")]:
        assert _report.written_grid(p) == "quick", p


@ON_ONE_WORKER
def test_selected_run_says_it_covers_part_of_the_grid(quick_cli_run):
    out, sel = quick_cli_run["out"], "dtype=float32;variant=demoivre-prefix,gouraud"
    for p in [out / "paper" / "drift.md", *(out / "figures").glob("*.png")]:
        assert _report.written_stamp(p) == {"grid": "quick", "select": sel}, p
    text = (out / "paper" / "drift.md").read_text()
    assert text.startswith(f"<!-- accuracy-report: study=drift grid=quick select={sel} -->")
    assert "Part of the quick grid only (`--select dtype=float32 --select variant=demoivre-prefix,gouraud`)" in text
    assert "`accuracy sweep drift --quick --select dtype=float32 --select variant=demoivre-prefix,gouraud`" in text
    # the summary tables are named apart and their provenance says which part
    assert not list((out / "results").glob("drift_*_quick.parquet"))
    for p in (out / "results").glob("drift_*_quick_selected.parquet"):
        prov = provenance.read_provenance(p)
        assert prov["select"] == {"dtype": ["float32"], "variant": ["demoivre-prefix", "gouraud"]}, p
        assert prov["grid"] == "quick" and prov["code_hash"] == provenance.code_hash(drift)
    meta = store.read_metadata(store.results_path(out, "drift", quick=True))
    assert meta["sweep"]["select"] == {"dtype": ["float32"], "variant": ["demoivre-prefix", "gouraud"]}


def test_select_with_refresh_committed_is_refused(tmp_path, monkeypatch, capsys):
    repo = tmp_path / "repo"                   # stands in for the checkout: nothing may land there
    (repo / "paper").mkdir(parents=True)
    monkeypatch.setattr(sweep_cli, "repository_root", lambda *a, **k: repo)
    out = tmp_path / "out"
    rc = accuracy_cli.main(["sweep", "drift", "--quick", "--out", str(out), "--workers", "0", "--no-progress",
                            "--select", "variant=gouraud", "--select", "dtype=float32", "--refresh-committed"])
    err = capsys.readouterr().err
    assert rc == 2 and "--select" in err and "--refresh-committed" in err, err
    assert not out.exists() and sorted(p.name for p in repo.rglob("*")) == ["paper"]
    with pytest.raises(ValueError, match="--select and --refresh-committed"):
        run_and_report("drift", out, quick=False, select=ONE, refresh_committed=True)


def test_selected_report_never_overwrites_a_whole_grid_one(tmp_path):
    figs, paper = tmp_path / "figures", tmp_path / "paper"
    paper.mkdir()
    md = paper / "drift.md"
    for grid_quick in (True, False):          # a whole grid, quick or full: protected from a part
        md.write_text(_report.stamp_line("drift", quick=grid_quick) + "\n# Drift\n")
        for quick in (True, False):
            if quick and not grid_quick:
                continue                       # (a quick over a full one: refused as such)
            with pytest.raises(ValueError, match="part of the grid .*variant=gouraud.* whole grid.*drift.md"):
                _report.refuse_quick_over_full(drift, figs, paper, quick, select=ONE)
        _report.refuse_quick_over_full(drift, figs, paper, quick=False)       # the whole full grid may
    # a part may replace a part; a quick part never a full part
    md.write_text(_report.stamp_line("drift", quick=False, select={"variant": {"demoivre"}}) + "\n")
    assert _report.written_stamp(md) == {"grid": "full", "select": "variant=demoivre"}
    _report.refuse_quick_over_full(drift, figs, paper, quick=False, select=ONE)
    with pytest.raises(ValueError, match="quick-grid report would overwrite"):
        _report.refuse_quick_over_full(drift, figs, paper, quick=True, select=ONE)
    # figures too, and through run_and_report before anything is computed
    md.unlink()
    plt, path = _report.figure(figs, "drift_remedies")
    _report.save(plt, plt.figure(), path, "quick", _report.stamp("drift", quick=True))
    with pytest.raises(ValueError, match="drift_remedies.png"):
        run_and_report("drift", tmp_path, quick=True, workers=0, progress=False, select=ONE)
    assert not (tmp_path / "chunks").exists()
    # a section written before the stamps, by a --select run, is known by its command line
    md.write_text("# Drift\n\n_Generated by `accuracy sweep drift --quick --select variant=gouraud` from ..._\n")
    assert _report.written_stamp(md) == {"grid": "quick", "select": "variant=gouraud"}


@ON_ONE_WORKER
def test_quick_report_has_the_committed_full_grid_section(quick_cli_run, tmp_path):
    for name in ("drift_summary", "drift_exponents", "drift_k_limits", "small_angle_best_eps",
                 "small_angle_setups", "small_angle_near_pi", "trig_free_pareto"):
        assert (REPO / "results" / f"{name}_full.parquet").is_file(), f"results/{name}_full.parquet not committed"
    text = (quick_cli_run["out"] / "paper" / "drift.md").read_text()
    assert "## The same on the full grid (k to 65536)" in text
    assert "`drift_*_full.parquet` in the committed results/" in text
    _says_where_the_full_tables_come_from(text, "drift", ["drift_summary", "drift_exponents", "drift_k_limits"])
    sa = run("small-angle", tmp_path / "sa", quick=True, workers=0, progress=False,
             select={"setup": {"acos"}, "dtype": {"float32"}})
    small_angle.report(sa, quick=True, results_dir=tmp_path / "r", figures_dir=tmp_path / "f",
                       paper_dir=tmp_path / "p")
    text = (tmp_path / "p" / "small_angle.md").read_text()
    assert "## The same on the full grid" in text and "`small_angle_*_full.parquet` in the committed" in text
    _says_where_the_full_tables_come_from(text, "small_angle", ["small_angle_best_eps", "small_angle_setups",
                                                                "small_angle_near_pi"])
    tf = run("trig-free", tmp_path / "tf", quick=True, workers=0, progress=False,
             select={"dtype": {"float32"}, "k": {"16"}})
    trig_free.report(tf, quick=True, results_dir=tmp_path / "r", figures_dir=tmp_path / "f",
                     paper_dir=tmp_path / "p")
    text = (tmp_path / "p" / "trig_free.md").read_text()
    assert "## The same on the full grid" in text and "`trig_free_pareto_full.parquet` in the committed" in text
    _says_where_the_full_tables_come_from(text, "trig_free", ["trig_free_pareto"])
    # full tables under OUT/results come first
    shutil.copy(REPO / "results" / "trig_free_pareto_full.parquet", tmp_path / "r")
    trig_free.report(tf, quick=True, results_dir=tmp_path / "r", figures_dir=tmp_path / "f",
                     paper_dir=tmp_path / "p")
    assert "`trig_free_pareto_full.parquet` in results/" in (tmp_path / "p" / "trig_free.md").read_text()


def _full_section(text: str) -> str:
    return text.split("## The same on the full grid", 1)[1].split("\n## ", 1)[0]


def _says_where_the_full_tables_come_from(text, study, names, results=REPO / "results"):
    """The quick report's full-grid section prints each full table's commit, its date and
    code hash (or that none was recorded), and says that their ulps columns are not quoted."""
    section = _full_section(text)
    ulps = False
    for n in names:
        path = results / f"{n}_full.parquet"
        prov = provenance.read_provenance(path)
        date = provenance.commit_date(prov["git_commit"])
        assert f"`{n}_full`" in section and f"git {prov['git_commit'][:10]}" in section, section
        assert (f"committed {date[:10]}" if date else "date unknown") in section, section
        code = prov.get("code_hash")
        assert (code[:12] if isinstance(code, str) else "no code hash recorded") in section, section
        ulps |= any("ulps" in c for c in pd.read_parquet(path).columns)
    assert ("use the definition of ulps of that commit; they are not quoted here" in section) == ulps, section


@pytest.mark.filterwarnings("ignore:No artists with labels")
@ON_ONE_WORKER
def test_full_grid_section_never_quotes_the_full_tables_ulps(quick_cli_run, tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    names = ["drift_summary", "drift_exponents", "drift_k_limits"]
    r = tmp_path / "r"
    r.mkdir()
    marked = []
    for n in names:                      # the committed tables, their ulps columns set to a marker
        t = pq.read_table(REPO / "results" / f"{n}_full.parquet")
        meta = t.schema.metadata
        for c in [c for c in t.column_names if "ulps" in c]:
            t = t.set_column(t.column_names.index(c), c, pa.array(np.full(len(t), 123456789.0)))
            marked.append(c)
        pq.write_table(t.replace_schema_metadata(meta), r / f"{n}_full.parquet")
    assert {"max_ulps", "rms_ulps"} <= set(marked)
    table = store.read_results(quick_cli_run["out"], "drift", quick=True)
    drift.report(table, quick=True, results_dir=r, figures_dir=tmp_path / "f", paper_dir=tmp_path / "p")
    text = (tmp_path / "p" / "drift.md").read_text()
    assert "`drift_*_full.parquet` in results/" in text
    assert "1.23e+08" not in text and "123456789" not in text
    _says_where_the_full_tables_come_from(text, "drift", names, results=r)
    assert "`max_ulps`" in _full_section(text) and "`rms_ulps`" in _full_section(text)


@pytest.mark.filterwarnings("ignore:No artists with labels")     # one method: empty panels
def test_quick_report_never_overwrites_a_full_grid_one(tmp_path):
    out = tmp_path / "out"
    (out / "paper").mkdir(parents=True)
    full_md = out / "paper" / "drift.md"
    full_md.write_text(_report.stamp_line("drift", quick=False) + "\n# Drift (full grid)\n")
    with pytest.raises(ValueError, match="quick-grid report would overwrite.*drift.md"):
        run_and_report("drift", out, quick=True, workers=0, progress=False, select=ONE)
    assert not (out / "chunks").exists(), "refused before computing anything"
    assert "full grid" in full_md.read_text()
    # a report written before the stamps is known by its 'Generated by' line
    full_md.write_text("# Drift\n\n_Generated by `accuracy sweep drift` from the results tables._\n")
    assert _report.written_grid(full_md) == "full"
    with pytest.raises(ValueError, match="full grid built"):
        run_and_report("drift", out, quick=True, workers=0, progress=False, select=ONE)
    # a figure stamped full is protected as well; a quick one is replaced
    full_md.unlink()
    plt, path = _report.figure(out / "figures", "drift_modulus")
    _report.save(plt, plt.figure(), path, "full", _report.stamp("drift", quick=False))
    assert _report.written_grid(path) == "full"
    with pytest.raises(ValueError, match="drift_modulus.png"):
        run_and_report("drift", out, quick=True, workers=0, progress=False, select=ONE, report=True)
    _report.save(plt, plt.figure(), path, "quick", _report.stamp("drift", quick=True, select=ONE))
    paths = run_and_report("drift", out, quick=True, workers=0, progress=False, select=ONE)
    assert path in paths and _report.written_grid(path) == "quick"
    # the command line says so and fails, writing nothing
    _report.save(plt, plt.figure(), path, "full", _report.stamp("drift", quick=False))
    figure_bytes = path.read_bytes()
    # --no-report beside that full-grid figure: nothing to protect, so it runs, and leaves it alone
    table = store.results_path(out, "drift", quick=True)
    table.unlink()
    res = subprocess.run(_cli(out, select=["--select", "variant=gouraud", "--select", "dtype=float32"]),
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert table.is_file() and path.read_bytes() == figure_bytes and _report.written_grid(path) == "full"
    cli = [a for a in _cli(out) if a != "--no-report"]
    res = subprocess.run(cli, capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "would overwrite what the full grid built" in res.stderr
    # only --refresh-committed writes the report into the repository (found from the package)
    assert report_dirs(report_root(out))["paper_dir"] == out / "paper"
    assert report_dirs(report_root(out, refresh_committed=True))["paper_dir"] == REPO / "paper"


# -- the code behind the values ---------------------------------------------------------

def test_every_package_source_is_classified_for_the_code_hash():
    root = provenance.PACKAGE
    for p in sorted(root.rglob("*")):
        if p.suffix not in (".py", ".cc", ".h") or "__pycache__" in p.parts:
            continue
        rel = p.relative_to(root).as_posix()
        value = any(fnmatch.fnmatch(rel, g) for g in provenance.VALUE_SOURCES)
        other = any(fnmatch.fnmatch(rel, g) for g in provenance.NOT_VALUE_SOURCES)
        study = rel.startswith("studies/") and not other
        assert value + other + study == 1, f"{rel}: classify it in accuracy.provenance (VALUE_SOURCES or not)"


def test_code_hash_covers_the_value_code_and_not_the_report_code(tmp_path):
    pkg = tmp_path / "accuracy"
    shutil.copytree(provenance.PACKAGE, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    studies = ("accuracy.studies.drift", "accuracy.studies.trig_free", None)

    def hashes():
        return [provenance.code_hash(s, root=pkg) for s in studies]

    assert hashes() == [provenance.code_hash(drift), provenance.code_hash(trig_free), provenance.code_hash()]

    def edit(rel, marker_side=None):
        p = pkg / rel
        text = p.read_text()
        if marker_side == "above":
            i = text.index(provenance.REPORT_MARKER)
            p.write_text(text[:i] + "# an edit\n" + text[i:])
        else:
            p.write_text(text + "\n# an edit\n")

    h0 = hashes()
    for rel, side in (("studies/drift.py", "below"), ("studies/_report.py", None), ("sweep/cli.py", None),
                      ("figures/report.py", None), ("bench/report.py", None), ("studies/small_angle.py", "below")):
        edit(rel, side)
        assert hashes() == h0, f"a report-only change to {rel} moved the code hash"
    edit("studies/drift.py", "above")                       # drift's own computation
    h1 = hashes()
    assert h1[0] != h0[0] and h1[1:] == h0[1:]
    edit("studies/small_angle.py", "above")                 # trig_free computes with small_angle's helpers
    h2 = hashes()
    assert h2[0] == h1[0] and h2[1] != h1[1] and h2[2] == h1[2]
    edit("studies/_pipeline.py")                            # a helper of both
    h3 = hashes()
    assert h3[0] != h2[0] and h3[1] != h2[1] and h3[2] == h2[2]
    for rel in ("truth.py", "methods/demoivre.py", "native/recur.cc", "setup.py"):
        before = hashes()
        edit(rel)
        assert all(a != b for a, b in zip(hashes(), before)), rel   # everything, the truth cache too


def test_machine_is_in_the_chunk_hash_and_not_in_the_truth_key(monkeypatch, tmp_path):
    na, nb, light, _ = scanlines(2, seed=6)
    chunk, truth_code = provenance.code_hash(drift), provenance.code_hash()
    key0 = cache_mod.key("shade", (na, nb, light), "float32", code=TruthCache().code, method="gouraud")
    before = TruthCache(tmp_path)
    before.shade("gouraud", na, nb, light, 4, dtype="float32")
    monkeypatch.setenv("XLA_FLAGS", (os.environ.get("XLA_FLAGS", "") + " --xla_cpu_enable_fast_math=false").strip())
    flagged = provenance.code_hash(drift)
    assert flagged != chunk                                   # other flags: other computed values
    assert provenance.code_hash() == truth_code == TruthCache().code   # truth is exact: no machine part
    assert cache_mod.key("shade", (na, nb, light), "float32", code=TruthCache().code, method="gouraud") == key0
    after = TruthCache(tmp_path)
    after.shade("gouraud", na, nb, light, 4, dtype="float32")
    assert (after.hits, after.misses) == (1, 0)
    # native float16 kernels (a CPU with AVX512-FP16) or not; another build of the kernels
    real = native.key()
    for other in ({**real, "native": True, "dtypes": ["float32", "float64", "bfloat16", "float16"], "build": "x"},
                  {**real, "native": True, "dtypes": ["float32", "float64", "bfloat16"], "build": "y"},
                  {"native": False}):
        if other == real:
            continue
        monkeypatch.setattr(native, "key", lambda other=other: other)
        assert provenance.code_hash(drift) != flagged and provenance.code_hash() == truth_code, other
    monkeypatch.setattr(native, "key", lambda: real)
    assert provenance.code_hash(drift) == flagged
    key = provenance.machine_key()
    assert "avx512_fp16" in key["cpu"] or "avx512_fp16" not in native._cpu_signature()
    assert key["env"]["XLA_FLAGS"].endswith("--xla_cpu_enable_fast_math=false")
    # a worker whose machine is not the sweep's refuses the chunk
    with pytest.raises(RuntimeError, match="machine key"):
        run_task("accuracy.studies.drift", {}, None, truth_code, machine="0" * 64)


def _one_chunk(out):
    return run("drift", out, quick=True, workers=0, progress=False, select=ONE)


def test_chunks_of_another_machine_are_recomputed(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    ref = _one_chunk(out)
    capsys.readouterr()
    monkeypatch.setenv("XLA_FLAGS", (os.environ.get("XLA_FLAGS", "") + " --xla_cpu_enable_fast_math=false").strip())
    again = _one_chunk(out)
    said = capsys.readouterr().err
    assert "1 chunk(s) were computed by other code or on another machine" in said, said
    assert set(again.code_hash) == {provenance.code_hash(drift)} != set(ref.code_hash)


def _chunk_files(out) -> list:
    return sorted(Path(out, "chunks").rglob("*.parquet"))


def test_chunks_of_other_code_are_recomputed_not_mixed_in(tmp_path, capsys):
    out = tmp_path / "out"
    ref = _one_chunk(out)
    (path,) = _chunk_files(out)
    # the same chunk as other code computed it (an older checkout), with other values,
    # in its own directory and in the flat layout of before the code was hashed
    old = pd.read_parquet(path).assign(value=lambda d: d.value + 1.0)
    other = out / "chunks" / "0123456789abcdef" / path.name
    provenance.write_table(old, other)
    provenance.write_table(old, out / "chunks" / path.name)
    if path not in (other, out / "chunks" / path.name):
        path.unlink()
    capsys.readouterr()
    again = _one_chunk(out)
    said = capsys.readouterr().err
    pd.testing.assert_frame_equal(measured(ref), measured(again))   # the old values are not mixed in
    code = provenance.code_hash(drift)
    assert "1 chunk(s) were computed by other code" in said and "recomputing" in said, said
    assert "0123456789abcdef" in said and "unknown" in said and code[:16] in said
    assert set(again.code_hash) == {code}
    _one_chunk(out)                                           # now done by this code: nothing to say
    assert capsys.readouterr().err == ""


def test_damaged_chunk_file_is_set_aside_and_recomputed(tmp_path, capsys):
    out = tmp_path / "out"
    ref = _one_chunk(out)
    (path,) = _chunk_files(out)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])                 # a full disk, outside the atomic rename
    capsys.readouterr()
    again = _one_chunk(out)                                  # before: ArrowInvalid, the sweep stopped
    said = capsys.readouterr().err
    assert path.stem in said and "could not be read" in said and "recomputing" in said, said
    assert "magic bytes" in said.lower()
    aside = path.with_name(path.name + ".damaged")
    assert aside.read_bytes() == data[: len(data) // 2]
    pd.testing.assert_frame_equal(measured(ref), measured(again))
    # damage the footer check cannot see (the rows): found when the table is assembled
    good = path.read_bytes()
    meta_len = int.from_bytes(good[-8:-4], "little")
    body = bytearray(good)
    body[4: len(good) - meta_len - 8] = b"\xff" * (len(good) - meta_len - 12)
    path.write_bytes(bytes(body))
    again = _one_chunk(out)
    said = capsys.readouterr().err
    pd.testing.assert_frame_equal(measured(ref), measured(again))
    assert "could not be read" in said and path.with_name(path.name + ".damaged.1").exists(), said


def test_chunks_read_their_provenance_as_categories_and_keep_the_given_git_state(tmp_path):
    # the provenance columns (the same long strings on every row of a chunk) come back as
    # categoricals over the union of the chunks' values; the study's columns as written; a
    # chunk names the git state the sweep started with, not the one at the time it is written
    a = pd.DataFrame({"method": ["slerp", "phong"], "value": [1.0, 2.0]})
    b = pd.DataFrame({"method": ["gouraud"], "value": [3.0]})
    store.write_chunk(tmp_path, "c0de", "drift", "one", a, {"x": 1}, git={"git_commit": "abc", "git_dirty": False})
    store.write_chunk(tmp_path, "c0de", "drift", "two", b, {"x": 2}, git={"git_commit": "def", "git_dirty": True})
    t = store.read_chunks(tmp_path, "c0de", ["one", "two"])
    assert list(t.method) == ["slerp", "phong", "gouraud"] and list(t.value) == [1.0, 2.0, 3.0]
    assert not isinstance(t.method.dtype, pd.CategoricalDtype)
    for col in ("git_commit", "sweep_params", "code_hash", "chunk", "versions"):
        assert isinstance(t[col].dtype, pd.CategoricalDtype), col
    assert list(t.git_commit.astype(str)) == ["abc", "abc", "def"]
    assert list(t.chunk.astype(str)) == ["one", "one", "two"]
    assert list(t.columns[:2]) == ["method", "value"]


def test_a_summary_names_the_commit_its_rows_ran_not_the_one_it_is_rendered_at():
    # a sweep that ran while commits were made (or a report rendered later) records the
    # git state of the sweep table's rows in its summary tables, not the rendering's
    import pandas as pd

    from accuracy.studies._report import table_provenance

    t = pd.DataFrame({"code_hash": ["abc"] * 3, "git_commit": ["1" * 40] * 3, "git_dirty": [False] * 3})
    p = table_provenance(t, quick=True)
    assert p["code_hash"] == "abc" and p["git_commit"] == "1" * 40 and p["git_dirty"] is False
    t.loc[2, "git_commit"] = "2" * 40
    t.loc[1, "git_dirty"] = True
    p = table_provenance(t, quick=False)
    assert p["git_commit"] == "1" * 40 + "," + "2" * 40 and p["git_dirty"] is True
    empty = table_provenance(t.iloc[:0], quick=True)
    assert empty["code_hash"] is None and "git_commit" not in empty     # the writer's own state
