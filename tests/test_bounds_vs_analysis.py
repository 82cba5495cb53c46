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

Known gaps, each a strict xfail naming its family and format with what was measured on
this design (``XFAIL``); every one is the analysis being looser than the closed form's
derivation, none a term the closed form misses (the closed forms hold over the measured
error on every case of the bounds sweep):

- the two-term recurrences (chebyshev, reinsch): the analysis carries a recurrence's
  deviation in one norm (``analysis.recur``: cond(S) times the step's growth per step),
  where the closed form sums the exact gains |U_m(cos phi)| <= min(m + 1, 1 / sin phi);

(angular was the third until 2026-12-25: 0.0031x at theta 1e-7, k = 1, float64 jax. Its
analysis added jax's float64 atan2 floor, 8, everywhere, where it belongs only to a
subnormal argument; ``ball_libm._libm_round`` adds it there alone now.)

- the blocked and prefix orders of De Moivre in bfloat16 (complex products on
  componentwise balls: a rotated box boxed again, which the sharp rounding - u times the
  binade, ``radii.binade`` - hides in the other formats on this design; smallest there:
  0.9992x within the slack, float64 at theta = 4e-8).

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
SEED = 6151           # used nowhere else in the project

XFAIL = {      # (method, format): measured on this design (closed / analysis, the smallest)
    ("chebyshev", "float32"): "the recurrence's norm-wise propagation (analysis.recur: cond(S) times the "
                              "step's growth) against the closed form's exact gains |U_m| <= min(m+1, "
                              "1/sin phi): 0.89x",
    ("chebyshev", "float64"): "the same: 0.70x at theta 4.0e-8, k = 8 (jax)",
    ("reinsch", "float16"): "the recurrence's norm-wise propagation (analysis.recur) against the closed "
                            "form's exact gains: 0.63x at theta 0.126, k = 64",
    ("demoivre-prefix", "bfloat16"): "complex products on componentwise balls (a rotated box boxed again): "
                                     "0.93x at theta 2.38, k = 64",
    ("demoivre-blocked", "bfloat16"): "the same: 0.95x at theta 2.38, k = 64",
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


def _param(name, dtype):
    if (name, dtype) in XFAIL:
        return pytest.param(name, dtype, marks=pytest.mark.xfail(
            strict=True, reason=f"{name} in {dtype}: {XFAIL[name, dtype]}"))
    return pytest.param(name, dtype)


@pytest.mark.parametrize("name, dtype", [_param(n, d) for n, m in METHODS.items()
                                         if not isinstance(m.bound, NoClosedBound) for d in DTYPES])
def test_closed_form_at_or_above_the_analysis(name, dtype):
    bad = below(name, (dtype,))
    worst = sorted(bad, key=lambda r: r[-1])[:5]
    assert not bad, f"{name}: closed form below the per-pixel analysis in {len(bad)} cases; worst {worst}"
