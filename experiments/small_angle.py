"""The small-angle threshold (issue 4): setup and scanline error for theta from 1e-7
to pi, the best eps for each fallback, and the tangent's conditioning near pi.

A thin script over ``accuracy.studies.small_angle`` and the sweep runner; the same as
``accuracy sweep small-angle --out OUT [--quick]``. Tables go to ``results/``, figures to
``figures/small_angle*.png``, the report section to ``paper/small_angle.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass

from accuracy.sweep.cli import run_and_report


@dataclass(frozen=True)
class SmallAngleConfig:
    out: str = "results/sweep-small_angle"      # chunk files, truth cache and the study's table
    quick: bool = False                 # the quick grid: about a minute on 2 cores
    scheduler: str | None = None        # Dask ADDRESS or local:N; None: local processes
    workers: int | None = None          # local processes (None: all cores)
    results: str = "results"
    figures: str = "figures"
    paper: str = "paper"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="small_angle", description=__doc__.split("\n")[0])
    defaults = SmallAngleConfig()
    p.add_argument("--out", default=None, help=f"default {defaults.out} (+ '-quick' with --quick)")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--scheduler", default=None)
    p.add_argument("--workers", type=int, default=None)
    args = p.parse_args(argv)
    out = args.out or (defaults.out + ("-quick" if args.quick else ""))
    cfg = dataclasses.replace(defaults, out=out, quick=args.quick, scheduler=args.scheduler, workers=args.workers)
    for path in run_and_report("small-angle", cfg.out, quick=cfg.quick, scheduler=cfg.scheduler, workers=cfg.workers,
                               results=cfg.results, figures=cfg.figures, paper=cfg.paper):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
