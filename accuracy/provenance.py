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
  (a sweep's chunks and tables: ``code_hash``, the hash of the code and machine that
  computed their values, see ``code_hash`` and ``machine_key`` below).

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
from .bench import machine as machine_probe     # the one machine probe (/proc/cpuinfo), shared with the bench

METADATA_KEY = b"accuracy.provenance"
ADDED_KEY = b"accuracy.provenance_columns"      # the columns write_table added (JSON list)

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


def commit_date(sha: str, cwd=None) -> str | None:
    """The committer date (ISO 8601) of commit ``sha`` in the repository at ``cwd`` (default:
    this package's), or None where git or the commit is not there."""
    where = Path(cwd) if cwd is not None else Path(__file__).resolve().parent
    if not sha or sha == "unknown":
        return None
    try:
        res = subprocess.run(["git", "show", "-s", "--format=%cI", f"{sha}^{{commit}}"], cwd=where,
                             capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    out = res.stdout.strip()
    return out if res.returncode == 0 and out else None


def versions(packages=PACKAGES) -> dict:
    """Installed versions of ``packages`` (None where absent), and python's."""
    out = {"python": platform.python_version()}
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def cpu_words() -> str:
    """The processor's name and whether it has AVX512-FP16: the rounded values of the
    float16 kernels (and so every table's float16 rows) depend on it (native float16
    arithmetic with single-rounding FMAs there, XLA's float32 emulation elsewhere)."""
    fp16 = "avx512_fp16" in machine_probe.cpu_flags()
    return f"{machine_probe.cpu_model()} ({'with' if fp16 else 'no'} AVX512-FP16)"


# the columns ``write_table`` adds to every row (``collect``'s keys, with the sweeps' extras):
# constant within a file, read back as categories by the sweep store (``sweep.store.read_chunks``)
CONSTANT_COLUMNS = ("git_commit", "git_dirty", "versions", "xla_flags", "native", "machine", "cpu",
                    "sweep_params", "code_hash")


def collect(**extra) -> dict:
    """The run's provenance: git state, versions, XLA flags, machine, plus ``extra``."""
    info = dict(git_state())
    info["versions"] = versions()
    info["xla_flags"] = os.environ.get("XLA_FLAGS", "")
    info["native"] = native.describe()
    info["machine"] = machine_probe.platform_name()
    info["cpu"] = cpu_words()
    info.update(extra)
    return info


def _column_value(v):
    """A provenance value as a parquet-friendly scalar (dicts and lists as JSON)."""
    if isinstance(v, (dict, list, tuple)):
        return json.dumps(v, sort_keys=True, default=str)
    if isinstance(v, np.generic):
        return v.item()
    return v


CONSTANT_BLOCK = 1 << 15      # rows of one block of a constant column (``_constant_column``)


def _constant_column(value, n: int):
    """A column of ``n`` rows all ``value``, as arrow would convert it from pandas (strings
    as large_string), built by arrow and not by pandas: with its arrow-backed strings a
    scalar column costs pandas tens of ms on a large table. One block of rows is made and
    the column is that block repeated, as chunks sharing its buffers: a provenance string
    (the versions' JSON, a few hundred bytes) copied a row would cost 3 s on the quick
    torus's pixel tables. The parquet file is the same bytes either way."""
    import pyarrow as pa

    one = pa.array([value])
    if pa.types.is_string(one.type):
        one = one.cast(pa.large_string())
    block = one.take(pa.array(np.zeros(min(n, CONSTANT_BLOCK), np.int32)))
    full, rest = divmod(n, len(block)) if n else (0, 0)
    return pa.chunked_array([block] * full + ([block.slice(0, rest)] if rest else []), type=one.type)


def write_table(df: pd.DataFrame, path, **provenance) -> Path:
    """Write ``df`` to parquet at ``path`` with ``collect(**provenance)`` attached.

    Returns the path. The provenance goes into the file's metadata (JSON under
    ``accuracy.provenance``) and into constant columns the table does not have yet.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    info = collect(**provenance)
    arrow = pa.Table.from_pandas(df, preserve_index=False)
    added = [key for key in info if key not in df.columns]
    for key in added:
        arrow = arrow.append_column(key, _constant_column(_column_value(info[key]), arrow.num_rows))
    meta = dict(arrow.schema.metadata or {})
    meta[METADATA_KEY] = json.dumps(info, sort_keys=True, default=str).encode()
    meta[ADDED_KEY] = json.dumps(added).encode()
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

    return _provenance_of(pq.read_schema(path), path)


def _provenance_of(schema, path) -> dict:
    meta = schema.metadata or {}
    if METADATA_KEY not in meta:
        raise ValueError(f"{path}: no accuracy provenance in its metadata (not written by write_table?)")
    return json.loads(meta[METADATA_KEY])


class Provenance(dict):
    """A table's provenance as ``read_table`` attaches it (``df.attrs['provenance']``): a
    dict that refuses changes, so that the deep copy pandas makes of a frame's attrs at
    every operation on it can share it (``__deepcopy__``; on the quick reproduction's
    tables those copies had cost about a second). Its nested values are the JSON's: read
    them, do not change them."""

    def __deepcopy__(self, memo):
        return self

    def __reduce__(self):
        return Provenance, (dict(self),)

    def _refuse(self, *args, **kwargs):
        raise TypeError("a table's provenance is read-only (copy it: dict(df.attrs['provenance']))")

    __setitem__ = __delitem__ = __ior__ = clear = pop = popitem = setdefault = update = _refuse


def read_table(path, columns=None) -> pd.DataFrame:
    """A table written by ``write_table``, with its provenance in ``df.attrs['provenance']``
    (a ``Provenance``) and the constant string columns it added as categoricals;
    ``columns``: only those (a large table's constant provenance columns are most of its
    reading time, and all of them are in the provenance)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pq.read_schema(path)
    info = _provenance_of(schema, path)
    # the string columns write_table added (one value a file, written a row) read as
    # categories: as strings, the versions' JSON and its like were most of a large table's
    # reading time and memory (the quick torus's 1.3 million pixels: 4.4 s, as categories
    # 0.25 s). A table's own column of the same name as a provenance key stays as written;
    # a file from before the list was recorded reads as it did, every column as written.
    added = set(json.loads((schema.metadata or {}).get(ADDED_KEY, b"[]")))
    strings = [f.name for f in schema
               if f.name in added and (pa.types.is_string(f.type) or pa.types.is_large_string(f.type))]
    df = pd.read_parquet(path, columns=None if columns is None else list(columns), read_dictionary=strings)
    df.attrs["provenance"] = Provenance(info)
    return df


# -- the code behind the values -------------------------------------------------------
#
# A sweep's chunk files and truth-cache entries are keyed on ``code_hash``: a sweep
# resumed after a change to the code that computes values recomputes what that code
# computed, instead of mixing old values with new ones (``accuracy.sweep``).

PACKAGE = Path(__file__).resolve().parent

# The package sources (relative to accuracy/, globs) whose bytes decide the values any
# study computes: the methods' kernels, closed forms and exact parameters; the angle
# setups; the shading pipeline and its arithmetics (numpy, jax, the native kernels and
# their glue); input preparation (its compiled form, ``checked``, included), operations and formats; ground truth (its closed
# forms, the generic path, the fast evaluator); the seeded scanlines the studies draw;
# the error measures.
VALUE_SOURCES = ("methods/*.py", "setup.py", "shading.py", "backends.py", "native/*.py", "native/*.cc",
                 "native/*.h", "inputs.py", "checked.py", "ops.py", "dtypes.py", "truth.py", "truth_*.py", "samples.py",
                 "metrics.py", "analysis/*.py", "libm/_declared.py", "libm/literature.py",
                 "data/libm_errors.json", "point_light/*.py")
# Sources that never change a value, left out so that a change to them keeps every
# chunk: reports and figures, the command line, benchmarks and operation counts, the
# usability warning (it warns, never changes a value), the
# renderer, the sweep machinery (a chunk's parameters are hashed into its id already),
# this module, the package's re-exports, and the code that measures the library
# functions (``libm`` but ``libm/_declared.py`` and ``libm/literature.py``). The
# rounding-error analysis, the declared library errors it reads (``libm/_declared.py``,
# the documented ones they take where nothing was measured, ``libm/literature.py``,
# ``data/libm_errors.json``) are value code: the bounds study reports them. The study modules (``studies/``) are hashed
# per study, see ``code_hash``; tests/test_sweep.py checks that every source of the
# package is in exactly one of these classes.
NOT_VALUE_SOURCES = ("__init__.py", "__main__.py", "bench/*.py", "cli.py", "demo.py", "libm/__init__.py",
                     "libm/sampling.py", "libm/evaluate.py", "libm/errors.py", "libm/grid.py", "libm/measure.py",
                     "opcount.py", "usability.py",
                     "provenance.py", "reproduce.py", "figures/*.py", "render/*.py", "sweep/*.py",
                     "studies/__init__.py", "studies/_report.py")
# In a study module, this line ends the code that computes values; what follows (the
# summaries, figures and report) reads the table only.
REPORT_MARKER = "# -- report"
# The libraries whose code computes values too (XLA's fusion decides FMAs; mpmath the truth).
NUMERIC_PACKAGES = ("numpy", "jax", "jaxlib", "ml_dtypes", "mpmath")


def _compute_part(text: str) -> str:
    """A study module's source up to its ``REPORT_MARKER`` line (all of it without one)."""
    lines = text.splitlines(keepends=True)
    for i, line in enumerate(lines):
        if line.startswith(REPORT_MARKER):
            return "".join(lines[:i])
    return text


def _study_sources(root: Path, rel: str) -> dict:
    """{path: compute part} of the study module ``rel`` (e.g. 'studies/drift.py') and of
    every module of ``studies/`` its compute part imports, transitively (``_report``,
    the report helper, excepted)."""
    import ast

    out, todo = {}, [rel]
    while todo:
        r = todo.pop()
        if r in out or r == "studies/_report.py":
            continue
        text = _compute_part((root / r).read_text())
        out[r] = text
        try:
            tree = ast.parse(text)
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:    # from .x import / from . import x
                names = [node.module] if node.module else [a.name for a in node.names]
                for name in names:
                    cand = f"studies/{name.split('.')[0]}.py"
                    if (root / cand).is_file():
                        todo.append(cand)
    return out


# Inputs to the computed (not the exact) values that are not code: the environment
# variables that change what XLA compiles or where it runs.
MACHINE_ENV = ("XLA_FLAGS", "JAX_PLATFORMS")


def machine_key() -> dict:
    """The machine-dependent inputs to the values a sweep computes (not to truth).

    The same code gives other rounded values on another machine or under other flags,
    so a chunk computed there is not this machine's result:

    - ``cpu``: the CPU's architecture and feature flags (``/proc/cpuinfo``, read by the one
      machine probe, ``accuracy.bench.machine.cpu_signature``). Whether the
      CPU has AVX512-FP16 decides float16 arithmetic (XLA computes it natively there,
      every operation rounded to float16 with float16 fused multiply-adds, and through
      float32 elsewhere; the native float16 kernels exist only there), whether it has
      FMA decides XLA's fusions, and numpy picks its SIMD kernels by these flags;
    - ``native``: whether the jax backend's recurrences run as native kernels, for which
      formats (``accuracy.native.dtypes``: float16 only with AVX512-FP16), and the
      kernels' build key (``accuracy.native.build_key``: source, ``FLAGS`` with
      ``-march=native``, compiler version, jaxlib, CPU flags);
    - ``env``: ``MACHINE_ENV``: ``XLA_FLAGS`` (XLA's fusion decides fused multiply-adds;
      flags can turn fast-math or other passes on) and ``JAX_PLATFORMS`` (CPU or an
      accelerator).

    JAX's default device is not probed: that would start (on a GPU, reserve) the device
    in the process that starts a sweep; ``JAX_PLATFORMS`` stands for it.
    """
    return {"cpu": f"{platform.machine()} {machine_probe.cpu_signature()}",
            "native": native.key(),
            "env": {name: os.environ.get(name, "") for name in MACHINE_ENV}}


def machine_hash(machine: dict | None = None) -> str:
    """sha256 (hex) of ``machine`` (default ``machine_key()``)."""
    import hashlib

    machine = machine_key() if machine is None else machine
    return hashlib.sha256(json.dumps(machine, sort_keys=True).encode()).hexdigest()


def code_hash(study=None, *, root=None, machine=None) -> str:
    """sha256 (hex) of the code (and, for a study, the machine) that determines a sweep's values.

    Over the bytes of ``VALUE_SOURCES`` (each with its path), the installed versions of
    ``NUMERIC_PACKAGES`` and, with ``study`` (a study module or its dotted name, e.g.
    ``accuracy.studies.drift``), the study's own code: its module up to the
    ``REPORT_MARKER`` line and, the same way, every ``accuracy.studies`` module it
    imports (``_pipeline``, ``_measure``, ``remedies``, ``small_angle`` for
    ``trig_free`` ...). Left out (``NOT_VALUE_SOURCES``): report, figure, command-line
    and benchmark code, so a report-only change invalidates nothing. ``root``: another
    copy of the package's directory (for tests).

    With ``study`` the hash also covers ``machine_key()`` (``machine``: another machine
    key dict, or False to leave it out): the computed values depend on the CPU's float16
    and FMA arithmetic, the native kernels' build and ``XLA_FLAGS``, so a chunk computed
    on another machine or under other flags is recomputed, not mixed in. Without
    ``study``: the hash of the shared code alone, the truth cache's key. Truth depends
    on neither a study nor the machine: it is exact (mpmath and exact integers) on the
    inputs rounded to the format, which numpy rounds correctly everywhere; the one
    computed input it takes, the branch a method took for eps > 0, is keyed by the
    truth cache itself (``accuracy.sweep.cache``).
    """
    root = PACKAGE if root is None else Path(root)
    import hashlib

    h = hashlib.sha256()

    def feed(rel, data: bytes):
        h.update(rel.encode() + b"\0" + str(len(data)).encode() + b"\0" + data)

    files = sorted({p for g in VALUE_SOURCES for p in root.glob(g) if p.is_file()})
    for p in files:
        feed(p.relative_to(root).as_posix(), p.read_bytes())
    if study is not None:
        name = study if isinstance(study, str) else study.__name__
        rel = "/".join(name.split(".")[1:]) + ".py"         # accuracy.studies.drift -> studies/drift.py
        for r, text in sorted(_study_sources(root, rel).items()):
            feed(r, text.encode())
    vers = {k: v for k, v in versions(NUMERIC_PACKAGES).items() if k != "python"}
    feed("versions", json.dumps(vers, sort_keys=True).encode())
    if machine is None:
        machine = machine_key() if study is not None else False
    if machine is not False:
        feed("machine", json.dumps(machine, sort_keys=True).encode())
    return h.hexdigest()


__all__ = ["write_table", "read_table", "read_provenance", "collect", "versions", "git_state", "code_hash",
           "machine_key", "machine_hash", "commit_date"]
