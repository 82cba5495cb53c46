"""Chunk results on disk: one parquet file a chunk, written atomically.

Layout under the sweep's ``--out`` directory (the report's results/, figures/ and
paper/ go beside them, see ``accuracy.sweep.cli``)::

    chunks/<code>/<chunk id>.parquet   one finished chunk (rows stamped with provenance),
                                       <code> the first 16 hex of the code hash
    chunks/<code>/<id>.parquet.damaged a chunk file that could not be read, set aside
    truth/..                           the ground-truth cache (``accuracy.sweep.cache``)
    <study>.parquet                    the assembled table of the full grid,
    <study>_quick.parquet              ... of the quick grid; rewritten after every run

``<code>`` is ``accuracy.provenance.code_hash(study)``: chunks computed by other code
(an older checkout, other library versions) sit in another ``chunks/<code>/`` and are
never read into the table; the runner recomputes them and says so. Files of the flat
layout before the code was hashed (``chunks/<id>.parquet``) count as other code.

A chunk is written to a temporary file in the same directory and moved into place with
``os.replace``, which is atomic on POSIX: a reader (or a rerun after a kill) sees either
the whole chunk or nothing, so a chunk is done exactly when its file exists. Stale
temporary files from a killed run are removed at the next start. A file damaged outside
that rename (a full disk, a crash of the file system) is found when its footer or its
rows cannot be read: ``set_aside`` renames it ``<id>.parquet.damaged`` and the chunk is
computed again.

Writing goes through ``accuracy.provenance.write_table``: every row carries the git
commit, package versions and XLA flags that made it (and the file's metadata repeats
them with the chunk's parameters); the study's own columns carry method, dtype,
arithmetic, truth precision, seed and sizes.
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .. import provenance

TMP_PREFIX = ".tmp-"
CODE_DIGITS = 16            # hex digits of the code hash naming a chunk directory
DAMAGED = ".damaged"


def chunks_root(out) -> Path:
    return Path(out) / "chunks"


def chunk_dir(out, code: str) -> Path:
    """Where the chunks computed by the code of hash ``code`` live."""
    return chunks_root(out) / code[:CODE_DIGITS]


def chunk_path(out, code: str, chunk_id: str) -> Path:
    return chunk_dir(out, code) / f"{chunk_id}.parquet"


def git_commit() -> str:
    return provenance.git_state()["git_commit"]


def write_atomic(df: pd.DataFrame, path, metadata: dict | None = None) -> Path:
    """Write ``df`` as parquet at ``path`` atomically, with provenance (write_table)."""
    return provenance.write_table(df.reset_index(drop=True), path, **(metadata or {}))


def write_chunk(out, code: str, study: str, chunk_id: str, df: pd.DataFrame, params: dict,
                git: dict | None = None) -> Path:
    """A chunk's rows with their provenance; ``git`` (``provenance.git_state()`` taken when
    the sweep started, the code that computes) in place of the state at the time of
    writing, which commits made during a long sweep would move."""
    df = df.copy()
    df["study"] = study
    df["chunk"] = chunk_id
    return write_atomic(df, chunk_path(out, code, chunk_id), {"sweep_params": params, "code_hash": code,
                                                              **(git or {})})


def done_ids(out, code: str) -> set:
    """Ids of the chunks that the code of hash ``code`` has written under ``out``."""
    d = chunk_dir(out, code)
    if not d.is_dir():
        return set()
    return {p.stem for p in d.glob("*.parquet") if not p.name.startswith(".")}


def other_code(out, code: str) -> dict:
    """{code directory name, or None for the flat layout: set of chunk ids} of the chunk
    files under ``out`` written by code other than ``code``."""
    root, mine = chunks_root(out), code[:CODE_DIGITS]
    found = {}
    if not root.is_dir():
        return found
    flat = {p.stem for p in root.glob("*.parquet") if not p.name.startswith(".")}
    if flat:
        found[None] = flat
    for d in sorted(root.iterdir()):
        if d.is_dir() and d.name != mine:
            ids = {p.stem for p in d.glob("*.parquet") if not p.name.startswith(".")}
            if ids:
                found[d.name] = ids
    return found


class DamagedChunk(Exception):
    """Chunk files that exist but cannot be read: ``damaged`` is [(chunk id, path, reason)]."""

    def __init__(self, damaged):
        self.damaged = list(damaged)
        super().__init__("; ".join(f"{p}: {why}" for _, p, why in self.damaged))


READ_ERRORS = (pa.ArrowException, OSError, ValueError, EOFError)


def damaged_footers(out, code: str, ids) -> list:
    """[(chunk id, path, reason)] of the given finished chunks whose parquet footer
    cannot be read (a truncated file: 'Parquet magic bytes not found')."""
    bad = []
    for i in sorted(ids):
        path = chunk_path(out, code, i)
        try:
            pq.read_metadata(path)
        except READ_ERRORS as exc:
            bad.append((i, path, f"{type(exc).__name__}: {exc}"))
    return bad


def set_aside(path) -> Path:
    """Rename a damaged chunk file to ``<name>.damaged`` (``.damaged.N`` if taken), so the
    chunk counts as missing and its bytes stay for inspection; returns the new path."""
    path = Path(path)
    new = path.with_name(path.name + DAMAGED)
    n = 1
    while new.exists():
        new = path.with_name(f"{path.name}{DAMAGED}.{n}")
        n += 1
    os.replace(path, new)
    return new


def clean_stale(out) -> int:
    """Remove temporary files a killed run left behind; returns how many."""
    n = 0
    for sub in (chunks_root(out), Path(out) / "truth"):
        if sub.is_dir():
            for p in sub.rglob(".*"):
                if p.is_file() and (p.name.startswith(TMP_PREFIX) or p.suffix == ".tmp"):
                    p.unlink(missing_ok=True)
                    n += 1
    return n


def _constant_columns(schema) -> list:
    """The string columns ``provenance.write_table`` adds to every row of a chunk (its
    provenance: the machine, versions, sweep parameters, code hash ...) with the chunk's
    id and study, and the studies' own constant descriptions (the bounds study's rounding
    ``model`` and ``libm`` declarations): constant within a chunk, so read as categories,
    not one string a row (the full bounds grid has 15.6 million rows)."""
    import pyarrow as pa

    keep = set(provenance.CONSTANT_COLUMNS) | {"study", "chunk", "model", "libm"}
    return [f.name for f in schema if f.name in keep and (pa.types.is_string(f.type) or pa.types.is_large_string(f.type))]


def read_chunks(out, code: str, ids) -> pd.DataFrame:
    """The rows of the given chunks of code ``code``, in the order of ``ids`` (the grid's
    order). Raises ``DamagedChunk`` naming every file that cannot be read.

    The provenance columns, constant within a chunk, come back as categoricals over the
    union of the chunks' values (``_constant_columns``): as strings they were most of the
    memory (the full bounds grid, 15.6 million rows: 17 GB of them, which ran a 23 GB
    machine out of memory); the study's own columns are read as they were written."""
    from pandas.api.types import union_categoricals

    frames, bad = [], []
    for i in ids:
        path = chunk_path(out, code, i)
        try:
            schema = pq.read_schema(path)
            frames.append(pq.read_table(path, read_dictionary=_constant_columns(schema)).to_pandas())
        except READ_ERRORS as exc:
            bad.append((i, path, f"{type(exc).__name__}: {exc}"))
    if bad:
        raise DamagedChunk(bad)
    if not frames:
        return pd.DataFrame()
    # a chunk may have no rows (the bounds study's cases all refused, e.g. bishop-weimer
    # overflowing float16): its columns read as object, and concatenated with the others
    # they would make every study column object (the report's isfinite then fails)
    frames = [f for f in frames if len(f)] or frames[:1]
    cats = [c for c in frames[0].columns if isinstance(frames[0][c].dtype, pd.CategoricalDtype)
            and all(c in f.columns and isinstance(f[c].dtype, pd.CategoricalDtype) for f in frames)]
    def as_str(col):      # categories of one dtype (a chunk's may read as object, another's as str)
        return pd.Categorical.from_codes(col.cat.codes, col.cat.categories.astype(str))

    joined = {c: union_categoricals([as_str(f[c]) for f in frames], ignore_order=True) for c in cats}
    out_ = pd.concat([f.drop(columns=cats) for f in frames], ignore_index=True)
    for c in cats:
        out_[c] = joined[c]
    return out_[list(frames[0].columns) + [c for c in out_.columns if c not in frames[0].columns]]


def results_path(out, study: str, quick: bool = False) -> Path:
    """The study's assembled table: ``<study>.parquet`` (full grid) or
    ``<study>_quick.parquet``, so a quick run never replaces a full table."""
    return Path(out) / f"{study}{'_quick' if quick else ''}.parquet"


def read_results(out, study: str, quick: bool = False) -> pd.DataFrame:
    """The assembled table of a finished sweep."""
    return pq.read_table(results_path(out, study, quick)).to_pandas()


def read_metadata(path) -> dict:
    return provenance.read_provenance(path)
