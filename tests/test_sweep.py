"""The sweep runner: stable chunk ids, atomic chunk files, the truth cache, the same
table from local processes and from a local Dask cluster, and exact resumption after a
kill part way."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from accuracy import truth
from accuracy.samples import scanlines
from accuracy.sweep import store
from accuracy.sweep.cache import TruthCache
from accuracy.sweep.grid import Block, Grid, chunk_id
from accuracy.sweep.runner import STUDIES, load_study, parse_select, run

# A small part of the quick drift grid: three methods in float32, every quick k.
SELECT = {"variant": {"demoivre", "reinsch", "gouraud"}, "dtype": {"float32"}}
SELECT_ARGS = ["--select", "variant=demoivre,reinsch,gouraud", "--select", "dtype=float32"]
# provenance columns say where a row was made, not what was measured
PROVENANCE = {"git_commit", "git_dirty", "versions", "xla_flags", "machine", "sweep_params", "sweep"}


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


def test_chunk_files_are_atomic_and_stale_temporaries_removed(tmp_path):
    df = pd.DataFrame({"metric": ["max_abs"], "value": [1.0]})
    store.write_chunk(tmp_path, "t", "t-000", df, {"a": 1})
    assert store.done_ids(tmp_path) == {"t-000"}
    stale = store.chunk_dir(tmp_path) / ".t-001.parquet.abc.tmp"
    stale.write_bytes(b"half a file")
    assert store.done_ids(tmp_path) == {"t-000"}          # a temporary is never a finished chunk
    assert store.clean_stale(tmp_path) == 1 and not stale.exists()
    back = store.read_chunks(tmp_path, ["t-000"])
    assert back.loc[0, "value"] == 1.0 and back.loc[0, "chunk"] == "t-000"
    assert "git_commit" in back.columns and "versions" in back.columns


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


def _cli(out, *extra):
    return [sys.executable, "-m", "accuracy.cli", "sweep", "drift", "--quick", "--out", str(out),
            "--no-report", "--no-progress", "--workers", "1", *SELECT_ARGS, *extra]


def test_killed_sweep_resumes_to_exactly_the_uninterrupted_table(tmp_path):
    full = run("drift", tmp_path / "full", quick=True, workers=0, progress=False, select=SELECT)
    out = tmp_path / "killed"
    proc = subprocess.Popen(_cli(out), start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not store.done_ids(out) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)                   # the sweep and its worker, mid-chunk
    proc.wait()
    n_grid = len(full["chunk"].unique())
    assert 1 <= len(store.done_ids(out)) < n_grid, "the kill should land part way"
    assert not store.results_path(out, "drift").exists()
    rerun = subprocess.run(_cli(out), capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    resumed = store.read_results(out, "drift")
    assert len(store.done_ids(out)) == n_grid
    pd.testing.assert_frame_equal(measured(full), measured(resumed))
    keys = ["variant", "dtype", "arithmetic", "k", "scanline", "metric"]
    assert not resumed.duplicated(keys).any()
