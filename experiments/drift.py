"""Recurrence drift (issue 4): error against truth as k grows, growth exponents, the
Z-rounding / per-step decomposition, the remedies, and the largest usable k per method.

A thin script over ``accuracy.studies.drift`` and the sweep runner; the same as
``accuracy sweep drift --out OUT [--quick]``. Tables go to ``results/``, figures to
``figures/drift*.png``, the report section to ``paper/drift.md``.
"""

from __future__ import annotations

from accuracy.sweep.cli import StudyConfig, study_main

CONFIG = StudyConfig(out="results/sweep-drift")


def main(argv=None) -> int:
    return study_main("drift", CONFIG, argv, prog="drift", description=__doc__.split("\n")[0])


if __name__ == "__main__":
    raise SystemExit(main())
