"""Trig-free setups (issue 4; the paper's first open problem): cost per scanline
against worst intensity error, a Pareto plot, and how close a setup without acos, sin
and cos comes to the exact setup.

A thin script over ``accuracy.studies.trig_free`` and the sweep runner; the same as
``accuracy sweep trig-free --out OUT [--quick]``. Tables go to ``results/``, figures to
``figures/trig_free*.png``, the report section to ``paper/trig_free.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass

from accuracy.sweep.cli import run_and_report


@dataclass(frozen=True)
class TrigFreeConfig:
    out: str = "results/sweep-trig_free"      # chunk files, truth cache and the study's table
    quick: bool = False                 # the quick grid: about a minute on 2 cores
    scheduler: str | None = None        # Dask ADDRESS or local:N; None: local processes
    workers: int | None = None          # local processes (None: all cores)
    results: str = "results"
    figures: str = "figures"
    paper: str = "paper"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="trig_free", description=__doc__.split("\n")[0])
    defaults = TrigFreeConfig()
    p.add_argument("--out", default=None, help=f"default {defaults.out} (+ '-quick' with --quick)")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--scheduler", default=None)
    p.add_argument("--workers", type=int, default=None)
    args = p.parse_args(argv)
    out = args.out or (defaults.out + ("-quick" if args.quick else ""))
    cfg = dataclasses.replace(defaults, out=out, quick=args.quick, scheduler=args.scheduler, workers=args.workers)
    for path in run_and_report("trig-free", cfg.out, quick=cfg.quick, scheduler=cfg.scheduler, workers=cfg.workers,
                               results=cfg.results, figures=cfg.figures, paper=cfg.paper):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
