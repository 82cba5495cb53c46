"""The library functions the pipeline calls, and their errors, measured.

The setups and kernels call five elementary functions from the backend's library, and the
Blinn specular term a sixth, ``pow`` (max(0, H.N) ** shininess; sampled in every format,
its exponent spanning 2^-4..2^12: ``SAMPLED``):
``acos`` (the acos setup), ``atan2`` (the atan2 setup), ``sqrt`` (the geometry's |Nu|
and |Na x Nb|, the halving and maclaurin-half setups, Phong's and the pipeline's
normalizations), ``cos`` and ``sin`` (cos(phi), sin(phi), sin(phi/2) of every
trigonometric setup; direct slerp's per-pixel cos(t theta), sin(t theta)). Under jax a
seventh runs that no line calls: ``rsqrt``, XLA's rewrite of x / sqrt(z) as x * rsqrt(z)
(every normalization, Phong's L.N / |N|), an estimate refined by Newton's iteration on the
CPU, measured for jax only (``LibFunction.backends``). ``asin`` is in
``accuracy.ops`` but no setup calls it on arrays (the trig-free setups use series). A
rounding-error analysis needs, for each (function, format, backend), a number D such that

    |computed - exact| <= D ulp(exact)         every argument and the exact result normal or zero
    |computed - exact| <= D ulp(exact) + F     an argument or the exact result subnormal

on every argument the pipeline can pass, with F an absolute floor that is 0 unless the
backend flushes or mishandles subnormals (``declared_ulps``, ``declared_abs_floor``). Here ``ulp(e) = 2^(max(floor(log2
|e|), emin) - p + 1)``: the error is measured against the *exact* value, so a correctly
rounded function has at most 0.5 (the convention of the JAX accuracy tables; glibc counts
against the correctly rounded result instead, so glibc's k is at most k + 0.5 here).

How it is measured (``measure``):

- each function is called as the pipeline calls it: the numpy ufunc on arrays of the
  format (contiguous, and a strided view, which can take another loop), and ``jax.jit``
  of the ``jax.numpy`` function on arrays of the format (float64 inside
  ``backends.precision_scope``);
- the exact value comes from mpmath in a private context at ``truth.default_precision``
  bits (at least 4p); it is stored as a double-double mantissa and an exponent, so the
  error in ulps is known to a relative 2^-50;
- float16 and bfloat16: every finite value of the format in the function's domain. For
  atan2 every pair in its domain (y in [+0, 2], x in [-1, 1], y^2 + x^2 >= 1/4, as for
  unit normals): about 9.5e7 pairs in float16, 1.3e7 in bfloat16. There the float64
  ``numpy.arctan2`` screens every pair, assuming only that it is within a relative 2^-40
  of the exact value (about 2^12 float64 ulps; its documented error is a few), which
  bounds each pair's error from above and below to within 2^-19 ulp; every pair whose
  upper bound reaches the largest lower bound is then evaluated exactly with mpmath, and
  the assumption itself is checked with mpmath on those pairs and on 4096 random ones
  (``ScreenViolation`` otherwise). The worst pair is therefore found and its error exact;
- float32 acos, cos, sin and rsqrt (``EXHAUSTIVE_FLOAT32``): every float32 of the domain, by
  bit pattern (2^31 arguments for acos, a little more for cos and sin), by the same screen
  (``grid._bits_measure``): minutes a function. Where ties outnumber what is refined (cos
  of the subnormals: all 1, each within 2^-16 ulp of it) the largest upper bound of the
  unrefined ones stands in for the maximum if it is larger (``unrefined_upper``);
- float32 atan2 and sqrt (2^20 arguments) and float64 (2^18): a seeded sample: half uniform over the
  bit patterns in the domain (every binade, subnormals included), a quarter uniform over
  the interval, a quarter in exhaustive windows of consecutive floats around the points
  where the functions are hard or the pipeline lives (acos near +-1, sin and cos near
  0, +-pi/2, +-pi; atan2 near the axes and the diagonals);
- arguments and exact results are split into the normal class (every argument normal
  or zero, the exact result normal or zero) and the subnormal class; ``max_ulps_normal``
  is the worst over the first. The second exposes what XLA does with subnormals: it
  flushes the inputs of sqrt and atan2 to zero, and its float64 atan2 returns -pi for a
  subnormal y > 0 and x < 0.

``declared_ulps`` is what an analysis should use, for the implementation measured
(``implementation``: numpy's version, the loop its CPU dispatch picks for the ufunc and
signature, the C library; jaxlib's version): where every input was measured, the
measured worst of the normal class (jax float32: plus half an ulp, for a last rounding
XLA may fuse into the next operation); where the format was sampled, the measured worst
and the documented worst case of the implementation that ran (``literature``, cited),
whichever is larger, plus 1 ulp (sampling cannot prove a worst case; one ulp covers the
gap between sampled and exhaustive worst cases seen in the JAX tables); rounded up to
1/64; for sqrt, whose result IEEE 754 specifies, the specified 0.5 where the measurement
confirms it. A process that runs another implementation (another CPU dispatch, C
library or jaxlib) gets ``declared_ulps_elsewhere``: the measured worst and every
documented worst case, whichever is larger, plus 1 ulp. ``declared_abs_floor`` is
0 unless the subnormal class exceeds ``max_ulps_normal`` ulp(exact) somewhere; then it is
the largest such excess, rounded up to a power of two (valid for any D >= the measured
worst). Arguments with a non-finite result are counted and named (``not_covered``).
The package: ``_declared`` (the functions and the declared errors an analysis reads),
``literature`` (the documented worst cases, each with its source), ``sampling``, ``evaluate`` (as the pipeline calls them; exactly, in
mpmath), ``errors`` (ulps, classes, summaries), ``grid`` (the exhaustive screens: atan2 over every
16-bit pair, acos, cos, sin and rsqrt over every float32),
``measure`` (the whole measurement). The numbers are in ``accuracy/data/libm_errors.json``, written by
``experiments/measure_libm.py``: one measurement a machine, each with the machine and
versions it was made on. A measurement's tight bounds hold for the implementations it was
made on (the numpy loops dispatch on the CPU's features: numpy's AVX-512 acos errs by 2.1
ulps in float32 where its AVX2 loop errs by 0.9), so ``declared_ulps`` reads the
measurement made on the implementation this process runs, and where none was, the largest
``elsewhere`` bound of any (the documented worst cases + 1 ulp).
"""

from ._declared import (  # noqa: F401
    FUNCTIONS, Argument, BACKENDS, DATA, DECLARED_STEP, EXHAUSTIVE, EXHAUSTIVE_FLOAT32, SIMD_FLAGS,
    excess_precision_margin, implementation, LAYOUTS, LibFunction, PI, SAMPLED_MARGIN,
    SAMPLED, SAMPLES, SAMPLES_SAMPLED_16BIT, SCREEN_CHECKS, SCREEN_REL, _CHUNK, _load, _round_up,
    declare, measurements,
    declared_abs_floor, declared_abs_floor_exponent_ge_1, declared_abs_floor_result, declared_ulps, in_force, measured_here, record)
from .literature import (  # noqa: F401
    GLIBC_DOC, GLIBC_TABLE, IEEE_SQRT, JAX_DOC, JAX_TABLE, NUMPY_SINCOS_DOC, SVML_DOC, every_path, literature)
from .sampling import (  # noqa: F401
    _bounds_ordinal, _emin, _from_ordinal, _interval_uniform, _ordinal, _ordinal_uniform, _tiny,
    _window, format_values, sample)
from .evaluate import _jitted, _mp_function, _padded_size, _strided, evaluate, exact  # noqa: F401
from .errors import (  # noqa: F401
    _arg_record, _in_abs_domain, _merge_layouts, _normal_class, _num, _point, _summarize,
    _ulp_value, errors, libm_agreement)
from . import grid  # noqa: F401
from .grid import ScreenViolation, _Track, _bits_measure, _grid_measure, _screen, _ulp_exp_of  # noqa: F401
from .measure import _evaluators, measure, measure_backends  # noqa: F401

__all__ = ["FUNCTIONS", "BACKENDS", "DATA", "measure", "measure_backends", "declare", "declared_ulps",
           "declared_abs_floor", "declared_abs_floor_result", "declared_abs_floor_exponent_ge_1", "record", "evaluate", "exact", "errors", "format_values", "sample",
           "literature", "ScreenViolation", "implementation", "in_force", "measured_here"]
