"""Run a study's missing chunks on an executor and assemble its table.

Executors (all ``concurrent.futures``-style: ``submit`` gives a Future):

- default: local processes (``ProcessPoolExecutor``, spawned, ``workers`` of them);
  ``workers=0`` runs chunks in this process, one after another;
- ``scheduler="local:N"``: a local Dask cluster of N single-threaded workers
  (``dask.distributed.LocalCluster``; ``processes=False`` keeps them as threads);
- ``scheduler=ADDRESS`` (``tcp://host:8786``): an existing Dask cluster; its workers
  must import this same ``accuracy`` code, and should share ``out`` for the truth cache.

Workers compute a chunk and return its rows; this process writes each chunk the moment
it arrives (``accuracy.sweep.store``), so the table never depends on where a chunk ran,
and a rerun with the same arguments only runs chunks whose file is missing.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import importlib
import multiprocessing
import os
from pathlib import Path

from . import store
from .cache import TruthCache

STUDIES = {
    "drift": "accuracy.studies.drift",
    "small-angle": "accuracy.studies.small_angle",
    "trig-free": "accuracy.studies.trig_free",
}


def load_study(name: str):
    try:
        return importlib.import_module(STUDIES[name])
    except KeyError:
        raise ValueError(f"study: unknown study {name!r}; valid: {', '.join(STUDIES)}") from None


def run_task(module: str, params: dict, cache_root):
    """One chunk, wherever it runs: the study's rows as a DataFrame."""
    mod = importlib.import_module(module)
    return mod.run_chunk(params, TruthCache(cache_root))


class InlineExecutor(cf.Executor):
    """Runs each task at submit time, in this process (for debugging and small grids)."""

    def submit(self, fn, /, *args, **kwargs):
        f = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as exc:   # delivered through the future, as a pool would
            f.set_exception(exc)
        return f


def _parse_local(scheduler: str) -> int:
    _, _, n = scheduler.partition(":")
    try:
        n = int(n)
    except ValueError:
        raise ValueError(f"scheduler: expected local:N with N >= 1, got {scheduler!r}") from None
    if n < 1:
        raise ValueError(f"scheduler: expected local:N with N >= 1, got {scheduler!r}")
    return n


@contextlib.contextmanager
def executor(scheduler: str | None = None, workers: int | None = None, processes: bool = True):
    """The executor a sweep runs on; see the module docstring for ``scheduler``."""
    if scheduler in (None, "", "processes"):
        if workers == 0:
            yield InlineExecutor()
            return
        n = workers or os.cpu_count() or 1
        with cf.ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn")) as ex:
            yield ex
        return
    from dask.distributed import Client, LocalCluster

    if scheduler.startswith("local:"):
        n = _parse_local(scheduler)
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            yield client.get_executor(pure=False)
        return
    with Client(scheduler) as client:
        yield client.get_executor(pure=False)


def _progress(total, initial, desc, enabled):
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, unit="chunk", desc=desc, smoothing=0.1)


def parse_select(items) -> dict:
    """['variant=demoivre,reinsch', 'dtype=float32'] -> {'variant': {...}, 'dtype': {...}}."""
    out = {}
    for item in items or ():
        key, sep, vals = item.partition("=")
        if not sep or not key or not vals:
            raise ValueError(f"select: expected AXIS=VALUE[,VALUE...], got {item!r}")
        out.setdefault(key, set()).update(vals.split(","))
    return out


def selected(chunk, select: dict) -> bool:
    """Whether a chunk's parameters match every AXIS=VALUES of ``select`` (as strings)."""
    for key, vals in select.items():
        if key not in chunk.params or str(chunk.params[key]) not in vals:
            return False
    return True


def run(study: str, out, *, quick: bool = False, scheduler: str | None = None, workers: int | None = None,
        processes: bool = True, progress: bool = True, max_chunks: int | None = None, select=None):
    """Run ``study``'s grid under ``out``: only chunks not yet written; returns the table.

    ``select`` ({axis: values}, see ``parse_select``) keeps the chunks whose chunk axes
    match; the table is then that part of the grid. ``max_chunks`` stops after that
    many new chunks (the table is then partial and not assembled: returns None).
    """
    mod = load_study(study)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store.clean_stale(out)
    chunks = mod.grid(quick).chunks()
    if select:
        chunks = [c for c in chunks if selected(c, select)]
        if not chunks:
            raise ValueError(f"select: no chunk of {study} matches {select}")
    done = store.done_ids(out)
    todo = [c for c in chunks if c.id not in done]
    cost = getattr(mod, "chunk_cost", None)
    if cost is not None:
        todo.sort(key=lambda c: -cost(c.params))     # longest first: better packing
    if max_chunks is not None:
        todo = todo[:max_chunks]
    bar = _progress(len(chunks), len(chunks) - len([c for c in chunks if c.id not in done]), study, progress)
    cache_root = str(out / "truth")
    failures = []
    if todo:
        with executor(scheduler, workers, processes) as ex:
            futures = {ex.submit(run_task, mod.__name__, c.params, cache_root): c for c in todo}
            for fut in cf.as_completed(futures):
                c = futures[fut]
                try:
                    df = fut.result()
                except Exception as exc:   # keep the others; report all at the end
                    failures.append((c, exc))
                    continue
                store.write_chunk(out, mod.NAME, c.id, df, c.params)
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    if failures:
        lines = "; ".join(f"{c.id} {c.params.get('block')}: {type(e).__name__}: {e}" for c, e in failures[:5])
        raise RuntimeError(f"sweep {study}: {len(failures)} chunk(s) failed: {lines}")
    if max_chunks is not None and store.done_ids(out) < {c.id for c in chunks}:
        return None
    table = store.read_chunks(out, [c.id for c in chunks])
    meta = {"sweep": {"study": study, "quick": quick, "chunks": len(chunks)}}
    store.write_atomic(table, store.results_path(out, mod.NAME), meta)
    return table
