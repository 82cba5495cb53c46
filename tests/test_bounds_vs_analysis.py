"""The closed forms above the per-pixel analysis (issue 10, point 3).

Both bound |shade - truth.shade|: the closed form (``Method.bound``, a function of the
format, the arithmetic, theta and k only) over a whole scanline, the per-pixel analysis
(``accuracy.analysis.bound``, the code run on balls) at each sample. The closed form
knows less of the scanline, so it must lie at or above the analysis's largest value over
n, scanline by scanline. Where it does not, either the analysis is loose there (the
balls miss a dependency the derivation uses) or the derivation misses a term; this test
finds both. Designs: the corners of ``samples.corners`` (random; theta from 4u to
30 sqrt(u); within 64u of pi; the light along Nt) on seeds used nowhere else, both
arithmetics, float16, float32 and float64, k in (1, 8, 64).

Known gaps, each a strict xfail naming its family with what was measured on this
design (``XFAIL``); every one is the analysis being looser than the closed form's
derivation, none a term the closed form misses (the closed forms hold over the measured
error on every case of the bounds sweep):

- the two-term recurrences (chebyshev, reinsch): the analysis carries a recurrence's
  deviation in one norm (``analysis.recur``: cond(S) times the step's growth per step),
  where the closed form sums the exact gains |U_m(cos phi)| <= min(m + 1, 1 / sin phi);
- angular: the table's branches on balls (the reflection about pi, the bin index): an
  undecided branch takes the hull of both, and that share dominates its analysis.

The blocked and prefix orders of De Moivre (complex products on componentwise balls: a
rotated box boxed again) and phong (L.N / |N| with independent balls, N's radial error
counted twice) are looser in the analysis by construction too, but since each operation's
rounding is taken in its sharp form (``radii.binade``: u times the binade, not u |x|) the
analysis lies below their closed forms on this design (smallest: 0.9992x within the
slack for blocked and prefix, float64 at theta = 4e-8; 1.17x for phong); the bounds sweep
counts, on its larger design, where it still does not (``closed_below_analysis``).

float64 runs with the others since the balls' centres are carried in long double for it
(``analysis.ball.Model.centre``; with float64 centres each operation's centre rounding
entered both radii, three times the format's u, and slerp's closed form was 0.21x the
analysis near pi). The centres' own rounding, u_c per operation (2^-64 against float64's
2^-53, on x86-64), is the analysis's and not the code's: the comparison allows the
analysis that much more (``SLACK``), which matters for float64 alone (slerp's family at
theta = 4e-8: closed form 0.9992x the analysis without it).
"""

import numpy as np
import pytest

from accuracy import METHODS, analysis, samples
from accuracy.methods._bound import NoClosedBound
from accuracy.samples import rounded_theta

DTYPES = ("float16", "float32", "float64")
BACKENDS = ("numpy", "jax")
KS = (1, 8, 64)
SEED = 6151           # used nowhere else in the project

XFAIL = {      # measured on this design (closed / analysis, the smallest)
    "chebyshev": "the recurrence's norm-wise propagation (analysis.recur: cond(S) times the step's "
                 "growth) against the closed form's exact gains |U_m| <= min(m+1, 1/sin phi): "
                 "0.70x at theta 4.0e-8, k = 8, float64 (jax)",
    "reinsch": "the recurrence's norm-wise propagation (analysis.recur) against the closed form's "
               "exact gains: 0.59x at theta 0.126, k = 64, float16 (numpy)",
    "angular": "the table's branches on balls (the reflection about pi and the bin index, an "
               "undecided branch takes the hull of both): 96% of the analysis near pi is its "
               "'higher order and branches' share; 0.0031x at theta 1.0e-7, k = 1, float64 (jax)",
}


def slack(dtype) -> float:
    """1 + 16 u_c / u: the analysis's own centre roundings (``ball.Model.uc``) on about 16
    operations of the setup, relative to the format's; ~1 + 2^-25 below float64."""
    from accuracy.analysis import ball as B
    from accuracy.dtypes import resolve

    fmt = resolve(dtype)
    return 1.0 + 16 * B.model(fmt, "numpy").uc / fmt.unit_roundoff


def _design(dtype):
    parts = [samples.corners(dtype, d, 3, seed=SEED + 17 * i) for i, d in enumerate(samples.CORNERS)]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))


def below(name, dtypes=DTYPES):
    """[(dtype, backend, k, scanline, theta, closed / analysis)] where the closed form is
    below the per-pixel analysis's largest value over n."""
    m = METHODS[name]
    out = []
    for dtype in dtypes:
        na, nb, light = _design(dtype)
        theta = rounded_theta(na, nb, dtype)
        for k in KS:
            for backend in BACKENDS:
                b = analysis.bound(name, na, nb, light, k, dtype=dtype, backend=backend).max(axis=-1)
                closed = m.bound(dtype, k, theta, backend=backend)
                with np.errstate(invalid="ignore", divide="ignore"):
                    ratio = closed / b
                bad = ~(closed * slack(dtype) >= b)      # NaN (a bound not finite) counts as below
                out += [(dtype, backend, k, int(i), float(theta[i]), float(ratio[i]))
                        for i in np.flatnonzero(bad)]
    return out


def _param(name):
    if name in XFAIL:
        return pytest.param(name, marks=pytest.mark.xfail(strict=True, reason=f"{name}: {XFAIL[name]}"))
    return name


@pytest.mark.parametrize("name", [_param(n) for n, m in METHODS.items()
                                  if not isinstance(m.bound, NoClosedBound)])
def test_closed_form_at_or_above_the_analysis(name):
    bad = below(name)
    worst = sorted(bad, key=lambda r: r[-1])[:5]
    assert not bad, f"{name}: closed form below the per-pixel analysis in {len(bad)} cases; worst {worst}"
