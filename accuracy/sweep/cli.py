"""``accuracy sweep STUDY --out DIR [--quick] [--scheduler ADDRESS|local:N] [--workers N] [--select AXIS=V]``.

Runs the study's missing chunks (see ``accuracy.sweep.runner``), writes
``DIR/<study>.parquet``, then the study's tables and figures (``--report`` directories,
default ``results/`` and ``figures/``, and its ``paper/`` section) unless ``--no-report``.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass


@dataclass(frozen=True)
class StudyConfig:
    """What a study's experiment script can set; the defaults run the full grid locally."""
    out: str                            # chunk files, truth cache and the study's table
    quick: bool = False                 # the quick grid: about a minute on 2 cores
    scheduler: str | None = None        # Dask ADDRESS or local:N; None: local processes
    workers: int | None = None          # local processes (None: all cores)
    results: str = "results"
    figures: str = "figures"
    paper: str = "paper"


def study_main(study: str, defaults: StudyConfig, argv=None, *, prog=None, description=None) -> int:
    """``main`` of an experiments/ script: parse, run the sweep, write tables, figures, paper."""
    p = argparse.ArgumentParser(prog=prog or study, description=description)
    p.add_argument("--out", default=None, help=f"default {defaults.out} (+ '-quick' with --quick)")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--scheduler", default=None)
    p.add_argument("--workers", type=int, default=None)
    args = p.parse_args(argv)
    out = args.out or (defaults.out + ("-quick" if args.quick else ""))
    cfg = dataclasses.replace(defaults, out=out, quick=args.quick, scheduler=args.scheduler,
                              workers=args.workers)
    for path in run_and_report(study, cfg.out, quick=cfg.quick, scheduler=cfg.scheduler,
                               workers=cfg.workers, results=cfg.results, figures=cfg.figures,
                               paper=cfg.paper):
        print(path)
    return 0


def run_and_report(study, out, *, quick=False, scheduler=None, workers=None, results="results",
                   figures="figures", paper="paper", progress=True, select=None, report=True) -> list:
    """Run a study's sweep (only what is missing) and write its tables, figures and paper
    section; returns the paths written (the study's table first)."""
    from . import store
    from .runner import load_study, run

    table = run(study, out, quick=quick, scheduler=scheduler, workers=workers, progress=progress, select=select)
    mod = load_study(study)
    paths = [store.results_path(out, mod.NAME)]
    if report:
        paths += mod.report(table, results_dir=results, figures_dir=figures, paper_dir=paper, quick=quick)
    return paths


def cmd_sweep(args):
    from .runner import load_study, parse_select, run

    table = run(args.study, args.out, quick=args.quick, scheduler=args.scheduler, workers=args.workers,
                progress=not args.no_progress, max_chunks=args.max_chunks, select=parse_select(args.select))
    if table is None:
        print(f"accuracy sweep {args.study}: stopped after {args.max_chunks} chunk(s); rerun to finish")
        return 0
    print(f"{len(table)} rows -> {args.out}")
    if not args.no_report:
        mod = load_study(args.study)
        paths = mod.report(table, results_dir=args.results, figures_dir=args.figures, paper_dir=args.paper,
                           quick=args.quick)
        for p in paths:
            print(f"wrote {p}")
    return 0


def register(subparsers):
    from .runner import STUDIES

    p = subparsers.add_parser("sweep", help="run a study's parameter sweep (resumable; local or Dask)")
    p.add_argument("study", choices=list(STUDIES))
    p.add_argument("--out", required=True, help="directory for chunk files, the truth cache and the table")
    p.add_argument("--quick", action="store_true", help="the small grid (about a minute on 2 cores)")
    p.add_argument("--scheduler", default=None,
                   help="Dask scheduler ADDRESS, or local:N for a local Dask cluster of N workers "
                        "(default: local processes)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores; 0: inline)")
    p.add_argument("--select", action="append", metavar="AXIS=V[,V]",
                   help="run only the chunks whose AXIS is one of the values (repeatable), e.g. "
                        "--select variant=demoivre --select dtype=float32")
    p.add_argument("--max-chunks", type=int, default=None, help=argparse_suppress())
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--no-report", action="store_true", help="only the table: no tables, figures, paper")
    p.add_argument("--results", default="results")
    p.add_argument("--figures", default="figures")
    p.add_argument("--paper", default="paper")
    p.set_defaults(func=cmd_sweep)
    return p


def argparse_suppress():
    import argparse

    return argparse.SUPPRESS
