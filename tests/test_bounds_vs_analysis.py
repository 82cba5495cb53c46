"""The closed forms above the per-pixel analysis (issue 10, point 3).

Both bound |shade - truth.shade|: the closed form (``Method.bound``, a function of the
format, the arithmetic, theta and k only) over a whole scanline, the per-pixel analysis
(``accuracy.analysis.bound``, the code run on balls) at each sample. The closed form
knows less of the scanline, so it must lie at or above the analysis's largest value over
n, scanline by scanline. Where it does not, either the analysis is loose there (the
balls miss a dependency the derivation uses) or the derivation misses a term; this test
finds both. Designs: the corners of ``samples.corners`` (random; theta from 4u to
30 sqrt(u); within 64u of pi; the light along Nt) on seeds used nowhere else, both
arithmetics, every format, k in (1, 8, 64).

Known gaps (``GAPS``), each a family whose analysis is looser than its closed form's
derivation somewhere, none a term the closed form misses (the closed forms hold over the
measured error on every case of the bounds sweep). There the test holds the ratio closed /
analysis above ``FLOOR`` instead, so that a gap that widens still fails:

- the two-term recurrences (chebyshev, reinsch): the analysis carries a recurrence's
  deviation in one norm (``analysis.recur``: cond(S) times the step's growth per step),
  where the closed form sums the exact gains |U_m(cos phi)| <= min(m + 1, 1 / sin phi);
- the blocked and prefix orders of De Moivre (complex products on componentwise balls: a
  rotated box boxed again; in bfloat16 most, and by a few per cent in the other formats);
- angular (the table's index and its neighbours' interpolation, in every format; most in
  the 16-bit ones).

Until 2026-12-25 these were strict xfails per (method, format) measured on one seed
(6151). An audit on six fresh seeds found angular below its closed form in every format
(0.63-0.91x in the 16-bit ones), the blocked and prefix orders below it in float16,
float32 and float64 too (0.95-0.99x), reinsch in float16 at 0.47x, and chebyshev in
float64 above it everywhere (its strict xfail passed): a per-format list fitted on one
design does not carry to the next. The smallest ratio on eight seeds (6151, 7151 ... 12151,
16151, 17151) was 0.47x (reinsch, float16); the floor, 0.25, was then checked on three
seeds not looked at before (18151, 19151, 20151).

Phong (L.N / |N|, N's radial error carried as one signed symbol) lies below its closed
form everywhere here; the bounds sweep counts, on its larger design, where a method still
does not (``closed_below_analysis``).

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

DTYPES = ("float16", "bfloat16", "float32", "float64")
BACKENDS = ("numpy", "jax")
KS = (1, 8, 64)
SEEDS = (6151, 18151)   # used nowhere else in the project; 18151 one of the seeds the floor was checked on

GAPS = {      # method: why its analysis may lie below its closed form (the module docstring)
    "chebyshev": "the recurrence's norm-wise propagation (analysis.recur: cond(S) times the step's growth) "
                 "against the closed form's exact gains |U_m| <= min(m+1, 1/sin phi)",
    "reinsch": "the same",
    "demoivre-prefix": "complex products on componentwise balls (a rotated box boxed again)",
    "demoivre-blocked": "the same",
    "angular": "the table's index and interpolation on balls",
}
FLOOR = 0.25    # closed / analysis in a gap family: at least this


def slack(dtype) -> float:
    """1 + 16 u_c / u: the analysis's own centre roundings (``ball.Model.uc``) on about 16
    operations of the setup, relative to the format's; ~1 + 2^-25 below float64."""
    from accuracy.analysis import ball as B
    from accuracy.dtypes import resolve

    fmt = resolve(dtype)
    return 1.0 + 16 * B.model(fmt, "numpy").uc / fmt.unit_roundoff


def _design(dtype, seeds=SEEDS):
    parts = [samples.corners(dtype, d, 3, seed=seed + 17 * i) for seed in seeds
             for i, d in enumerate(samples.CORNERS)]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))


def below(name, dtypes=DTYPES, seeds=SEEDS):
    """[(dtype, backend, k, scanline, theta, closed / analysis)] where the closed form is
    below the per-pixel analysis's largest value over n."""
    m = METHODS[name]
    out = []
    for dtype in dtypes:
        na, nb, light = _design(dtype, seeds)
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


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("name", [n for n, m in METHODS.items() if not isinstance(m.bound, NoClosedBound)])
def test_closed_form_at_or_above_the_analysis(name, dtype):
    bad = below(name, (dtype,))
    worst = sorted(bad, key=lambda r: r[-1])[:5]
    if name in GAPS:
        low = [r for r in bad if not r[-1] >= FLOOR]
        assert not low, (f"{name} ({GAPS[name]}): closed form below {FLOOR}x the per-pixel analysis in "
                         f"{len(low)} cases; worst {worst}")
    else:
        assert not bad, f"{name}: closed form below the per-pixel analysis in {len(bad)} cases; worst {worst}"
