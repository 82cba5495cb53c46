"""Chunk results on disk: one parquet file a chunk, written atomically.

Layout under the sweep's ``--out`` directory::

    chunks/<chunk id>.parquet     one finished chunk (rows stamped with provenance)
    truth/..                      the ground-truth cache (``accuracy.sweep.cache``)
    <study>.parquet               the assembled table, rewritten after every run

A chunk is written to a temporary file in the same directory and moved into place with
``os.replace``, which is atomic on POSIX: a reader (or a rerun after a kill) sees either
the whole chunk or nothing, so a chunk is done exactly when its file exists. Stale
temporary files from a killed run are removed at the next start.

Writing goes through ``accuracy.provenance.write_table``: every row carries the git
commit, package versions and XLA flags that made it (and the file's metadata repeats
them with the chunk's parameters); the study's own columns carry method, dtype,
arithmetic, truth precision, seed and sizes.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq

from .. import provenance

TMP_PREFIX = ".tmp-"


def chunk_dir(out) -> Path:
    return Path(out) / "chunks"


def chunk_path(out, chunk_id: str) -> Path:
    return chunk_dir(out) / f"{chunk_id}.parquet"


def git_commit() -> str:
    return provenance.git_state()["git_commit"]


def write_atomic(df: pd.DataFrame, path, metadata: dict | None = None) -> Path:
    """Write ``df`` as parquet at ``path`` atomically, with provenance (write_table)."""
    return provenance.write_table(df.reset_index(drop=True), path, **(metadata or {}))


def write_chunk(out, study: str, chunk_id: str, df: pd.DataFrame, params: dict) -> Path:
    df = df.copy()
    df["study"] = study
    df["chunk"] = chunk_id
    return write_atomic(df, chunk_path(out, chunk_id), {"sweep_params": params})


def done_ids(out) -> set:
    d = chunk_dir(out)
    if not d.is_dir():
        return set()
    return {p.stem for p in d.glob("*.parquet") if not p.name.startswith(".")}


def clean_stale(out) -> int:
    """Remove temporary files a killed run left behind; returns how many."""
    n = 0
    for sub in (chunk_dir(out), Path(out) / "truth"):
        if sub.is_dir():
            for p in sub.rglob(".*"):
                if p.is_file() and (p.name.startswith(TMP_PREFIX) or p.suffix == ".tmp"):
                    p.unlink(missing_ok=True)
                    n += 1
    return n


def read_chunks(out, ids) -> pd.DataFrame:
    """The rows of the given chunks, in the order of ``ids`` (the grid's order)."""
    frames = [pq.read_table(chunk_path(out, i)).to_pandas() for i in ids]
    if not frames:
        return pd.DataFrame()
    return pd.concat(frames, ignore_index=True)


def results_path(out, study: str) -> Path:
    return Path(out) / f"{study}.parquet"


def read_results(out, study: str) -> pd.DataFrame:
    """The assembled table of a finished sweep."""
    return pq.read_table(results_path(out, study)).to_pandas()


def read_metadata(path) -> dict:
    return provenance.read_provenance(path)
