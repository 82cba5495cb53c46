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

A chunk counts as done only when the code that computes values, and the machine it
computes them on, are the same: chunk files live under ``chunks/<code hash>/``
(``accuracy.provenance.code_hash(study)``, which leaves report code out and takes in
``machine_key()``: CPU flags, native kernels and their build, ``XLA_FLAGS``), and the
truth cache keys on ``code_hash()`` (code only: truth is exact). A rerun under changed
code or on another machine recomputes the chunks it finds only under other hashes and
says so ("N chunk(s) were computed by other code or on another machine (hash ...);
recomputing them"); their files are never read into the table. Every task checks that
its worker has this process's machine key (a Dask worker on another kind of machine
would compute other values under this hash) and fails, naming both, where not. A chunk file that exists but cannot be read (truncated
by a full disk or a crash outside the atomic rename) is set aside as
``<id>.parquet.damaged``, recomputed, and reported the same way. The table records the
code hash in its provenance (column and metadata ``code_hash``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import importlib
import multiprocessing
import os
import sys
from pathlib import Path

from .. import provenance
from . import store
from .cache import TruthCache

STUDIES = {
    "drift": "accuracy.studies.drift",
    "small-angle": "accuracy.studies.small_angle",
    "trig-free": "accuracy.studies.trig_free",
    "bounds": "accuracy.studies.bounds",
    "point-light": "accuracy.studies.point_light",
}


def load_study(name: str):
    try:
        return importlib.import_module(STUDIES[name])
    except KeyError:
        raise ValueError(f"study: unknown study {name!r}; valid: {', '.join(STUDIES)}") from None


def run_task(module: str, params: dict, cache_root, truth_code: str | None = None, machine: str | None = None):
    """One chunk, wherever it runs: the study's rows as a DataFrame. ``machine``: the
    ``provenance.machine_hash()`` the sweep was keyed on; a worker with another refuses."""
    if machine is not None and (here := provenance.machine_hash()) != machine:
        raise RuntimeError(f"worker's machine key {here[:16]} is not the sweep's {machine[:16]} (other CPU "
                           "flags, native kernels or XLA_FLAGS: other values); run it on workers like the "
                           "machine that starts the sweep")
    mod = importlib.import_module(module)
    return mod.run_chunk(params, TruthCache(cache_root, code=truth_code))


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


PR_SET_PDEATHSIG = 1       # linux/prctl.h


def _die_with_parent(parent: int):
    """A spawned worker's initializer: the worker ends when the sweep's process does.

    A sweep killed by its pid alone (``kill PID``, not its process group as a terminal's
    Ctrl-C does) left its workers behind, still computing, for as long as the machine
    ran. On Linux the kernel sends the worker SIGKILL when the thread that started it
    ends (``prctl(PR_SET_PDEATHSIG)``: the sweep's own, which submits the chunks); a
    parent already gone by then ends it at once. Elsewhere nothing is set."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:
        os._exit(1)


@contextlib.contextmanager
def executor(scheduler: str | None = None, workers: int | None = None, processes: bool = True):
    """The executor a sweep runs on; see the module docstring for ``scheduler``."""
    if scheduler in (None, "", "processes"):
        if workers == 0:
            yield InlineExecutor()
            return
        n = workers or os.cpu_count() or 1
        with cf.ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                                    initializer=_die_with_parent, initargs=(os.getpid(),)) as ex:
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


def _stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def run(study: str, out, *, quick: bool = False, scheduler: str | None = None, workers: int | None = None,
        processes: bool = True, progress: bool = True, max_chunks: int | None = None, select=None, log=None):
    """Run ``study``'s grid under ``out``: only chunks not yet written by this code; returns the table.

    ``select`` ({axis: values}, see ``parse_select``) keeps the chunks whose chunk axes
    match; the table is then that part of the grid. ``max_chunks`` stops after that
    many new chunks (the table is then partial and not assembled: returns None).
    ``log(message)`` (default: standard error) hears of chunks recomputed because other
    code wrote them or their file was damaged.
    """
    log = _stderr if log is None else log
    mod = load_study(study)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store.clean_stale(out)
    machine = provenance.machine_key()
    code = provenance.code_hash(mod, machine=machine)
    machine_hash = provenance.machine_hash(machine)
    truth_code = provenance.code_hash()
    git = provenance.git_state()        # the code this sweep runs: a chunk written later names it still
    chunks = mod.grid(quick).chunks()
    if select:
        axes = sorted({a for c in chunks for a in c.params})
        unknown = sorted(set(select) - set(axes))
        if unknown:
            raise ValueError(f"select: {study} has no axis {', '.join(map(repr, unknown))}; "
                             f"its axes: {', '.join(axes)}")
        chunks = [c for c in chunks if selected(c, select)]
        if not chunks:
            raise ValueError(f"select: no chunk of {study} matches {select}")
    ids = [c.id for c in chunks]
    done = store.done_ids(out, code) & set(ids)

    def set_aside(bad):
        for cid, path, why in bad:
            new = store.set_aside(path)
            log(f"sweep {study}: chunk {cid} could not be read ({why}); set aside as {new}, recomputing it")
            done.discard(cid)

    set_aside(store.damaged_footers(out, code, done))
    stale = {}
    for h, found in store.other_code(out, code).items():
        for cid in (found & set(ids)) - done:
            stale.setdefault(cid, set()).add(h)
    if stale:
        hashes = sorted({h or "unknown: before chunks were keyed on the code" for hs in stale.values() for h in hs})
        log(f"sweep {study}: {len(stale)} chunk(s) were computed by other code or on another machine "
            f"(hash {', '.join(hashes)}; "
            f"this code {code[:store.CODE_DIGITS]}); recomputing them")
    todo = [c for c in chunks if c.id not in done]
    cost = getattr(mod, "chunk_cost", None)
    if cost is not None:
        todo.sort(key=lambda c: -cost(c.params))     # longest first: better packing
    if max_chunks is not None:
        todo = todo[:max_chunks]
    bar = _progress(len(chunks), len(done), study, progress)
    cache_root = str(out / "truth")

    def compute(todo):
        failures = []
        if todo:
            with executor(scheduler, workers, processes) as ex:
                futures = {ex.submit(run_task, mod.__name__, c.params, cache_root, truth_code, machine_hash): c
                           for c in todo}
                for fut in cf.as_completed(futures):
                    c = futures[fut]
                    try:
                        df = fut.result()
                    except Exception as exc:   # keep the others; report all at the end
                        failures.append((c, exc))
                        continue
                    store.write_chunk(out, code, mod.NAME, c.id, df, c.params, git=git)
                    done.add(c.id)
                    if bar is not None:
                        bar.update(1)
        if failures:
            if bar is not None:
                bar.close()
            lines = "; ".join(f"{c.id} {c.params.get('block')}: {type(e).__name__}: {e}" for c, e in failures[:5])
            raise RuntimeError(f"sweep {study}: {len(failures)} chunk(s) failed: {lines}")

    compute(todo)
    if max_chunks is not None and not done >= set(ids):
        if bar is not None:
            bar.close()
        return None
    try:
        table = store.read_chunks(out, code, ids)
    except store.DamagedChunk as exc:       # a footer that reads over rows that do not
        set_aside(exc.damaged)
        again = {cid for cid, _, _ in exc.damaged}
        compute([c for c in chunks if c.id in again])
        table = store.read_chunks(out, code, ids)
    if bar is not None:
        bar.close()
    meta = {"sweep": {"study": study, "quick": quick, "chunks": len(chunks), "code_hash": code,
                      "machine_hash": machine_hash,
                      "select": {a: sorted(map(str, v)) for a, v in sorted(select.items())} if select else None},
            "code_hash": code}
    store.write_atomic(table, store.results_path(out, mod.NAME, quick), meta)
    return table
