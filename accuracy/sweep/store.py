"""Chunk results on disk: one parquet file a chunk, written atomically.

Layout under the sweep's ``--out`` directory::

    chunks/<chunk id>.parquet     one finished chunk (rows stamped with provenance)
    truth/..                      the ground-truth cache (``accuracy.sweep.cache``)
    <study>.parquet               the assembled table, rewritten after every run

A chunk is written to a temporary file in the same directory and moved into place with
``os.replace``, which is atomic on POSIX: a reader (or a rerun after a kill) sees either
the whole chunk or nothing, so a chunk is done exactly when its file exists. Stale
temporary files from a killed run are removed at the next start.

``accuracy.provenance`` (write_table/read_table) was not there when this was written,
so this module carries its own small writer; the provenance it stamps is the same in
spirit: every row names the git commit and the versions of the packages that made it,
and the file's metadata repeats them with the sweep's arguments.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import tempfile
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

TMP_PREFIX = ".tmp-"


def chunk_dir(out) -> Path:
    return Path(out) / "chunks"


def chunk_path(out, chunk_id: str) -> Path:
    return chunk_dir(out) / f"{chunk_id}.parquet"


@functools.lru_cache(maxsize=1)
def git_commit() -> str:
    """The commit of the checkout holding this package ('unknown' outside git)."""
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (sha or "unknown") + ("+dirty" if dirty else "")


@functools.lru_cache(maxsize=1)
def versions() -> str:
    """'accuracy=.. jax=.. mpmath=.. numpy=..': the packages that decide the numbers."""
    import importlib.metadata as md

    out = []
    for name in ("accuracy", "jax", "jaxlib", "ml_dtypes", "mpmath", "numpy"):
        try:
            out.append(f"{name}={md.version(name)}")
        except md.PackageNotFoundError:
            pass
    return " ".join(out)


def stamp(df: pd.DataFrame, study: str, chunk_id: str) -> pd.DataFrame:
    """Add the provenance columns every results row carries."""
    df = df.copy()
    df["study"] = study
    df["chunk"] = chunk_id
    df["git_commit"] = git_commit()
    df["versions"] = versions()
    return df


def write_atomic(df: pd.DataFrame, path, metadata: dict | None = None) -> Path:
    """Write ``df`` as parquet to ``path`` atomically (temporary file + os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(df.reset_index(drop=True), preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[b"accuracy.provenance"] = json.dumps(metadata or {}, sort_keys=True, default=str).encode()
    table = table.replace_schema_metadata(meta)
    fd, tmp = tempfile.mkstemp(prefix=TMP_PREFIX, suffix=".parquet", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_chunk(out, study: str, chunk_id: str, df: pd.DataFrame, params: dict) -> Path:
    meta = {"study": study, "chunk": chunk_id, "params": params, "git_commit": git_commit(),
            "versions": versions()}
    return write_atomic(stamp(df, study, chunk_id), chunk_path(out, chunk_id), meta)


def done_ids(out) -> set:
    d = chunk_dir(out)
    if not d.is_dir():
        return set()
    return {p.stem for p in d.glob("*.parquet") if not p.name.startswith(TMP_PREFIX)}


def clean_stale(out) -> int:
    """Remove temporary files a killed run left behind; returns how many."""
    n = 0
    for sub in (chunk_dir(out), Path(out) / "truth"):
        if sub.is_dir():
            for p in sub.rglob(TMP_PREFIX + "*"):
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
    meta = pq.read_schema(path).metadata or {}
    raw = meta.get(b"accuracy.provenance")
    return json.loads(raw) if raw else {}
