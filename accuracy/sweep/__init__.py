"""Resumable parameter sweeps: a declarative grid, cut into chunks, run on an executor.

- ``grid``: a ``Grid`` of blocks (axes x values), cut into ``Chunk`` s whose ids are
  stable hashes of their parameters;
- ``store``: each finished chunk is one parquet file, written atomically; a chunk is
  done exactly when its file exists;
- ``cache``: ground truth cached on disk by a hash of its rounded inputs;
- ``runner``: ``run(study, out, quick=..., scheduler=...)`` runs what is missing, on
  local processes, a Dask cluster (``ADDRESS``) or a local Dask cluster (``local:N``).

A study is a module with ``NAME``, ``grid(quick) -> Grid`` and
``run_chunk(params, cache) -> pandas.DataFrame``; see ``accuracy.studies``.
"""

from .grid import Block, Chunk, Grid
from .runner import run, executor
from .store import read_results

__all__ = ["Block", "Chunk", "Grid", "run", "executor", "read_results"]
