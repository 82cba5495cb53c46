"""Trig-free setups (issue 4; the paper's first open problem): cost per scanline
against worst intensity error, a Pareto plot, and how close a setup without acos, sin
and cos comes to the exact setup.

A thin script over ``accuracy.studies.trig_free`` and the sweep runner; the same as
``accuracy sweep trig-free --out OUT [--quick]``. Tables go to ``results/``, figures to
``figures/trig_free*.png``, the report section to ``paper/trig_free.md``.
"""

from __future__ import annotations

from accuracy.sweep.cli import StudyConfig, study_main

CONFIG = StudyConfig(out="results/sweep-trig_free")


def main(argv=None) -> int:
    return study_main("trig-free", CONFIG, argv, prog="trig_free", description=__doc__.split("\n")[0])


if __name__ == "__main__":
    raise SystemExit(main())
