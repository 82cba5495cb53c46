"""The small-angle threshold (issue 4): setup and scanline error for theta from 1e-7
to pi, the best eps for each fallback, and the tangent's conditioning near pi.

A thin script over ``accuracy.studies.small_angle`` and the sweep runner; the same as
``accuracy sweep small-angle --out OUT [--quick]``. Tables go to ``results/``, figures to
``figures/small_angle*.png``, the report section to ``paper/small_angle.md``.
"""

from __future__ import annotations

from accuracy.sweep.cli import StudyConfig, study_main

CONFIG = StudyConfig(out="results/sweep-small_angle")


def main(argv=None) -> int:
    return study_main("small-angle", CONFIG, argv, prog="small_angle", description=__doc__.split("\n")[0])


if __name__ == "__main__":
    raise SystemExit(main())
