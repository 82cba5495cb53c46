"""Results tables with their provenance: where every number came from.

A results table is tidy (one measurement a row: method, dtype, arithmetic, parameters,
metric, value) and carries the facts needed to reproduce it (the FPBench / Herbie
practice of stamping every results file with commit, seed, flags and sample count):

- ``git_commit`` (and ``git_dirty``) of the working tree that ran,
- ``versions``: python and the packages the numbers depend on,
- ``xla_flags``: the ``XLA_FLAGS`` environment variable (XLA's fusion decides FMAs),
- ``native``: whether the jax backend's recurrences ran as native kernels
  (``accuracy.native.describe``; the values are the XLA loop's either way),
- whatever the caller passes: ``seed``, sizes, ``arithmetic``, ``truth_prec`` ...

``write_table(df, path, **provenance)`` stores the provenance twice: as a JSON entry
in the parquet file's key-value metadata, and as constant columns (a column the table
already has is left alone: per-row values win). It writes atomically (temporary file
in the same folder, then ``os.replace``), so a reader never sees half a table.
``read_table(path)`` gives the DataFrame back with the provenance in ``df.attrs``.

Nothing here records the time of day: two runs with the same inputs write the same
table, byte for byte in its values.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

from . import native

METADATA_KEY = b"accuracy.provenance"

PACKAGES = ("accuracy", "numpy", "jax", "jaxlib", "ml_dtypes", "mpmath", "pandas", "pyarrow",
            "matplotlib")


def git_state(cwd=None) -> dict:
    """{'git_commit': sha or 'unknown', 'git_dirty': bool or None} of the tree at ``cwd``."""
    where = Path(cwd) if cwd is not None else Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True,
                             text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=where,
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
        return {"git_commit": sha, "git_dirty": bool(dirty)}
    except (OSError, subprocess.SubprocessError):
        return {"git_commit": "unknown", "git_dirty": None}


def versions(packages=PACKAGES) -> dict:
    """Installed versions of ``packages`` (None where absent), and python's."""
    out = {"python": platform.python_version()}
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def collect(**extra) -> dict:
    """The run's provenance: git state, versions, XLA flags, machine, plus ``extra``."""
    info = dict(git_state())
    info["versions"] = versions()
    info["xla_flags"] = os.environ.get("XLA_FLAGS", "")
    info["native"] = native.describe()
    info["machine"] = f"{platform.system()} {platform.machine()}"
    info.update(extra)
    return info


def _column_value(v):
    """A provenance value as a parquet-friendly scalar (dicts and lists as JSON)."""
    if isinstance(v, (dict, list, tuple)):
        return json.dumps(v, sort_keys=True, default=str)
    if isinstance(v, np.generic):
        return v.item()
    return v


def write_table(df: pd.DataFrame, path, **provenance) -> Path:
    """Write ``df`` to parquet at ``path`` with ``collect(**provenance)`` attached.

    Returns the path. The provenance goes into the file's metadata (JSON under
    ``accuracy.provenance``) and into constant columns the table does not have yet.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    info = collect(**provenance)
    table = df.copy()
    for key, value in info.items():
        if key not in table.columns:
            table[key] = _column_value(value)
    arrow = pa.Table.from_pandas(table, preserve_index=False)
    meta = dict(arrow.schema.metadata or {})
    meta[METADATA_KEY] = json.dumps(info, sort_keys=True, default=str).encode()
    arrow = arrow.replace_schema_metadata(meta)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(arrow, tmp)
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def file_mode() -> int:
    """0o666 less the umask: what ``open`` would give (``mkstemp`` gives 0o600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def read_provenance(path) -> dict:
    """The provenance dict stored in a table written by ``write_table``."""
    import pyarrow.parquet as pq

    meta = pq.read_schema(path).metadata or {}
    if METADATA_KEY not in meta:
        raise ValueError(f"{path}: no accuracy provenance in its metadata (not written by write_table?)")
    return json.loads(meta[METADATA_KEY])


def read_table(path) -> pd.DataFrame:
    """A table written by ``write_table``, with its provenance in ``df.attrs['provenance']``."""
    df = pd.read_parquet(path)
    df.attrs["provenance"] = read_provenance(path)
    return df


__all__ = ["write_table", "read_table", "read_provenance", "collect", "versions", "git_state"]
