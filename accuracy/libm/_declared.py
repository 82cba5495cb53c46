"""The functions, their literature and the declared errors an analysis reads (accuracy/data/libm_errors.json)."""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..dtypes import DTYPES, resolve as resolve_dtype
from .literature import every_path, literature

DATA = Path(__file__).resolve().parent.parent / "data" / "libm_errors.json"
BACKENDS = ("numpy", "jax")
# evaluators: (backend, layout); a strided view may take another numpy loop
LAYOUTS = {"numpy": ("contiguous", "strided"), "jax": ("jit",)}
SAMPLES = {"float32": 1 << 20, "float64": 1 << 18}
EXHAUSTIVE = ("float16", "bfloat16")
# functions of two arguments whose domain no grid covers: sampled in every format (pow's
# exponent, the shininess, spans 2^-4..2^12), 2^18 pairs in the 16-bit formats
SAMPLED = ("pow",)
SAMPLES_SAMPLED_16BIT = 1 << 18
# one-argument functions measured over every float32 of their domain (by a float64 screen:
# ``grid._bits_measure``); sqrt is correctly rounded by IEEE 754, so its sample only confirms it
EXHAUSTIVE_FLOAT32 = ("acos", "cos", "sin", "rsqrt")
# jax computes the 16-bit formats in float32 and may keep an argument in float32 rather
# than round it to the format (excess precision): the function's value at a float32 argument
# rounded once to the format errs by 0.5 ulp plus float32's own error, < 2 ulps of float32,
# which is 2^(p - 23) of the format's ulp. That much is added to jax's 16-bit measurements.
# (XLA calls the float32 and float64 functions as opaque library calls, so it cannot fuse
# their last rounding into the next operation: ``tests/test_libm.py`` checks that the
# function inside a fused expression is the function alone.)
def excess_precision_margin(precision: int, backend: str) -> float:
    return 2.0 ** (precision - 23) if backend == "jax" and precision < 24 else 0.0
SCREEN_REL = 2.0 ** -40        # assumed relative accuracy of the float64 screen (atan2 grid)
SCREEN_CHECKS = 4096
# the CPU flags that pick a library function's code (numpy's dispatch, glibc's ifuncs, XLA)
SIMD_FLAGS = ("avx2", "fma", "f16c", "avx512f", "avx512bw", "avx512dq", "avx512vl", "avx512_fp16",
              "avx512_bf16")
DECLARED_STEP = 64             # declared_ulps rounded up to a multiple of 1/64
SAMPLED_MARGIN = 1.0
_CHUNK = 1 << 20


@dataclass(frozen=True)
class Argument:
    name: str
    lo: float
    hi: float
    negative_zero: bool = True

    def describe(self) -> dict:
        return {"name": self.name, "lo": self.lo, "hi": self.hi if math.isfinite(self.hi) else "max finite",
                "negative_zero": self.negative_zero}


@dataclass(frozen=True)
class LibFunction:
    name: str
    ufunc: str                  # the numpy and jax.numpy name
    args: tuple                 # Argument per argument: the measured domain
    abs_hi: float               # max_abs_error is over arguments with |a| <= abs_hi
    called_in: str
    special: tuple = ()         # (one-argument) points with dense windows of samples
    min_norm2: float = 0.0      # (two-argument) the domain keeps pairs with y^2 + x^2 >= min_norm2
    finite_power: bool = False  # (pow) the domain keeps pairs whose x^s is below the format's overflow
    backends: tuple = BACKENDS  # the backends whose arithmetic calls it (rsqrt: XLA's rewrite only)

    @property
    def jax_module(self) -> str:
        """Where jax has the function measured: jax.numpy, or lax where jax.numpy has none (rsqrt)."""
        return "lax" if self.ufunc == "rsqrt" else "numpy"

    @property
    def jax_call(self) -> str:
        return f"jax.{self.jax_module}.{self.ufunc}"

    @property
    def arity(self) -> int:
        return len(self.args)

    def in_domain(self, args, fmt) -> np.ndarray:
        """Which arguments (arrays of the format) lie in the measured domain."""
        cols = [np.asarray(a, fmt.np_dtype).astype(np.float64) for a in args]
        ok = np.ones(cols[0].shape, bool)
        for a, c in zip(self.args, cols):
            ok &= np.isfinite(c) & (c >= a.lo) & (c <= a.hi)
            if not a.negative_zero:
                ok &= ~((c == 0) & np.signbit(c))
        if self.min_norm2:
            ok &= sum(c * c for c in cols) >= self.min_norm2
        if self.finite_power:
            import ml_dtypes

            with np.errstate(divide="ignore", invalid="ignore"):
                ok &= ~(cols[1] * np.log2(cols[0]) >= ml_dtypes.finfo(fmt.np_dtype).maxexp - 1)
        return ok

    def describe_domain(self) -> dict:
        out = {"arguments": [a.describe() for a in self.args]}
        if self.min_norm2:
            out["constraint"] = f"y^2 + x^2 >= {self.min_norm2:g}"
        if self.finite_power:
            out["constraint"] = "s log2(x) < emax - 1 (x^s below the format's top binade)"
        return out


PI = math.pi
FUNCTIONS: dict[str, LibFunction] = {
    "acos": LibFunction(
        "acos", "arccos", (Argument("x", -1.0, 1.0),), 1.0,
        "setup.acos_setup: theta = acos(c), c = Na.Nb clamped to [-1, 1]",
        (-1.0, -0.5, 0.0, 0.5, 1.0)),
    "atan2": LibFunction(
        "atan2", "arctan2", (Argument("y", 0.0, 2.0, negative_zero=False), Argument("x", -1.0, 1.0)), 2.0,
        "setup.atan2_setup: theta = atan2(|Na x Nb|, c); y is a square root (never -0), x = c "
        "clamped to [-1, 1], and for unit normals y^2 + x^2 = |Na|^2 |Nb|^2 = 1 up to rounding "
        "(Lagrange's identity), so the domain keeps y^2 + x^2 >= 1/4 (inputs given with "
        "normalize=False and far from unit length are outside it)", min_norm2=0.25),
    "cos": LibFunction(
        "cos", "cos", (Argument("x", -4.0, 4.0),), 4.0,
        "setup._from_theta: cos(phi), phi = theta/k in [0, pi]; methods/slerp.py: cos(t theta) "
        "per pixel; studies/remedies.py; [-4, 4] covers pi rounded up and both signs",
        (-4.0, -PI, -PI / 2, -PI / 4, 0.0, PI / 4, PI / 2, PI, 4.0)),
    "sin": LibFunction(
        "sin", "sin", (Argument("x", -4.0, 4.0),), 4.0,
        "setup._from_theta: sin(phi), sin(phi/2); methods/slerp.py: sin(t theta) per pixel; "
        "studies/remedies.py",
        (-4.0, -PI, -PI / 2, -PI / 4, 0.0, PI / 4, PI / 2, PI, 4.0)),
    "pow": LibFunction(
        "pow", "power", (Argument("x", 0.0, 2.0), Argument("s", 2.0 ** -4, 2.0 ** 12, negative_zero=False)), 2.0,
        "shading.run_method: the Blinn term max(0, H.N) ** shininess (and Gouraud's lit vertices): x in "
        "[0, 2] (H.N of unit vectors, up to rounding and a recurrence's drift of |N|), the "
        "shininess s > 0 as the format holds it (both backends take the Python float in the array's "
        "format); 2^-4 <= s <= 2^12 is the measured range, and the analysis refuses a shininess outside it; "
        "pairs with x^s in the format's top binade or above are left out (s log2 x < emax - 1: the top "
        "binade's values come only with H.N > 1.0001 at s = 4096; overflow is inf, refused by shade)",
        finite_power=True),
    "sqrt": LibFunction(
        "sqrt", "sqrt", (Argument("x", 0.0, math.inf),), 4.0,
        "setup.geometry: |Nu|, |Na x Nb|; halving and maclaurin-half setups; methods/phong.py and "
        "shading.normalize: |v| of any vector, so every finite non-negative argument",
        (0.0, 1.0, 2.0, 4.0)),
    # no line of the code calls it: XLA's algebraic simplifier rewrites x / sqrt(z) as
    # x * rsqrt(z) (and x / broadcast(sqrt(z)) as x * broadcast(rsqrt(z))), so every
    # normalization and Phong's L.N / |N| under jax runs it; on the CPU it is an estimate
    # refined by Newton's iteration, not 1 / sqrt (float32: 1.74 ulps on this machine)
    "rsqrt": LibFunction(
        "rsqrt", "rsqrt", (Argument("x", 5e-324, math.inf, negative_zero=False),), 4.0,
        "jax only: XLA's rewrite of x / sqrt(z) (shading.normalize, setup.geometry's |Nu| where it is "
        "not guarded, methods/phong.py's L.N / |N|, methods/bishop_weimer.py) into x * rsqrt(z); z = v.v "
        "of any vector, so every positive finite argument",
        (1.0, 2.0, 4.0), backends=("jax",)),
}

# -- the formats ------------------------------------------------------------------------


def _round_up(x: float, step: int = DECLARED_STEP) -> float:
    return math.ceil(x * step) / step            # x * step is exact (step a power of two)


def implementation(function: str, dtype, backend: str) -> dict | None:
    """What decides which code computes ``function`` in ``dtype`` on ``backend`` here, or None
    where it cannot be told. numpy: its version, the loop its CPU dispatch picks for the
    ufunc's signature (``numpy.lib.introspect.opt_func_info``: baseline, X86_V3 = AVX2,
    X86_V4 = AVX-512, ...; "generic" where the ufunc has no dispatched loop for it), ml_dtypes'
    version for bfloat16 (it calls the C library's float function), the C library (glibc
    picks FMA or not by the CPU) and the CPU's SIMD flags; jax: jax's and jaxlib's versions,
    the C library (XLA calls it for float32 and float64 sin, cos, acos), the CPU's SIMD flags,
    XLA_FLAGS and JAX_PLATFORMS. A measurement's tight bound holds for the implementation it
    was made on (``declared_ulps`` compares them)."""
    key = _implementation(function, resolve_dtype(dtype).name, backend)
    return None if key is None else dict(key)


@functools.lru_cache(maxsize=None)
def _implementation(function: str, dtype: str, backend: str) -> tuple | None:
    import os
    import platform

    from ..bench import machine as probe          # the one place /proc/cpuinfo is read

    flags = set(probe.cpu_flags())
    common = (("libc", " ".join(platform.libc_ver())), ("machine", platform.machine()),
              ("simd", " ".join(f for f in SIMD_FLAGS if f in flags)))
    if backend == "jax":
        import jax
        import jaxlib

        env = " ".join(f"{k}={os.environ.get(k, '')}" for k in ("XLA_FLAGS", "JAX_PLATFORMS"))
        # XLA's rsqrt starts from the CPU's reciprocal square root estimate (rsqrtss), which
        # the x86 vendors implement differently (the JAX table: 1.0-2.0 ulps, AMD vs Intel):
        # its measurement holds for the CPU model it was made on
        cpu = (("cpu", probe.cpu_identity()),) if function == "rsqrt" else ()
        return (("jax", jax.__version__), ("jaxlib", jaxlib.__version__), *common, *cpu, ("env", env))
    # float16 is evaluated by its own loop ('e'); bfloat16 by ml_dtypes through float32 ('f')
    sig = {"float16": "e", "bfloat16": "f", "float32": "f", "float64": "d"}[dtype]
    ufunc = FUNCTIONS[function].ufunc
    sig = sig * (FUNCTIONS[function].arity + 1)
    try:
        from numpy.lib.introspect import opt_func_info
    except ImportError:             # numpy < 2.1: no per-loop dispatch report, so no telling
        return None
    loops = opt_func_info(func_name=f"^{ufunc}$").get(ufunc, {})
    dispatch = loops.get(sig, {}).get("current", "generic")
    extra = ()
    if dtype == "bfloat16":
        import ml_dtypes

        extra = (("ml_dtypes", ml_dtypes.__version__),)
    return (("numpy", np.__version__), ("dispatch", dispatch), *extra, *common)


def declare(rec: dict) -> dict:
    """Add ``literature``, ``declared_ulps`` (for the implementation measured),
    ``declared_ulps_elsewhere`` (for any other), ``declared_abs_floor`` and the reasons.

    Exhaustive (every input of the domain): the measured worst case is the bound for the
    implementation it was measured on (jax 16-bit: plus ``excess_precision_margin``);
    documented worst cases bound the others. Sampled: max(measured, the documented worst cases that
    apply) + ``SAMPLED_MARGIN``. Elsewhere (another numpy dispatch, C library or jaxlib):
    max(measured, every documented worst case) + ``SAMPLED_MARGIN``."""
    lit = literature(rec["function"], rec["dtype"], rec["backend"], rec.get("numpy_equals_glibc") == 1.0)
    applied = [x["ulps"] for x in lit if x.get("applies", True)]
    lit_max = max(applied) if applied else 0.0
    lit_all = max([x["ulps"] for x in every_path(rec["function"], rec["dtype"], rec["backend"])], default=0.0)
    measured = rec["max_ulps_normal"]
    guaranteed = [x["ulps"] for x in lit if x.get("guarantee") and x["ulps"] >= measured]
    fmt = resolve_dtype(rec["dtype"])
    elsewhere = _round_up(max(measured, lit_all) + SAMPLED_MARGIN)
    if guaranteed:
        # a bound the standard requires (IEEE 754's correctly rounded square root), and the
        # measurement agrees: no sampling margin
        declared = elsewhere = _round_up(min(guaranteed))
        reason = (f"the bound IEEE 754 requires ({min(guaranteed):g}), which the measured worst "
                  f"{measured:.4g} confirms; no margin for sampling, since the result is specified")
    elif rec["exhaustive"]:
        margin = excess_precision_margin(fmt.precision, rec["backend"])
        declared = _round_up(measured + margin)
        reason = (f"measured {measured:.4g} over every input of the domain"
                  + (f" + {margin:g} ulp (XLA may keep a float32 argument unrounded)" if margin else "")
                  + f", rounded up to 1/{DECLARED_STEP}; for this implementation only "
                  f"({rec.get('implementation')}); elsewhere max(measured, documented {lit_all:.4g}) + "
                  f"{SAMPLED_MARGIN:g} = {elsewhere:g}")
    else:
        declared = _round_up(max(measured, lit_max) + SAMPLED_MARGIN)
        reason = (f"max(measured {measured:.4g}, documented {lit_max:.4g}) + {SAMPLED_MARGIN:g} ulp (sampled, "
                  "not exhaustive: the sample cannot prove the worst case; one ulp covers the gap between "
                  "sampled and exhaustive worst cases in the JAX tables)"
                  f", rounded up to 1/{DECLARED_STEP}")
    floor = floor_result = 0.0
    if rec["subnormal_excess"] > 0:
        e = rec["subnormal_excess"]
        floor = 2.0 ** math.ceil(math.log2(e))
        reason += (f"; where an argument or the exact result is subnormal the error reaches "
                   f"{rec['subnormal_max_ulps']:.3g} ulps and exceeds {measured:.4g} ulp(exact) by up to "
                   f"{e:.3g} (subnormals flushed to zero or mishandled), so the absolute floor {floor:.3g} is added there")
        er = rec.get("subnormal_result_excess", e)
        floor_result = 2.0 ** math.ceil(math.log2(er)) if er > 0 else 0.0
        if floor_result < floor:
            reason += (f"; where every argument is normal and only the exact result subnormal, by up to "
                       f"{er:.3g}: the floor {floor_result:.3g} there")
    floor_s1 = None
    if "subnormal_excess_exponent_ge_1" in rec:
        e1 = rec["subnormal_excess_exponent_ge_1"]
        floor_s1 = 2.0 ** math.ceil(math.log2(e1)) if e1 > 0 else 0.0
        if floor_s1 < floor:
            reason += f"; with an exponent >= 1, by up to {e1:.3g}: the floor {floor_s1:.3g} there"
    not_covered = None
    if rec.get("n_nonfinite"):
        ex = rec["at_nonfinite"]["argument"] if rec.get("at_nonfinite") else {}
        not_covered = (f"{rec['n_nonfinite']} arguments ({rec['n_nonfinite_normal']} of them normal) give a "
                       f"non-finite result, e.g. at {ex}: outside the bound")
        reason += "; " + not_covered
    out = dict(rec)
    out["not_covered"] = not_covered
    out["literature"] = lit
    out["declared_ulps"] = declared
    out["declared_ulps_elsewhere"] = max(elsewhere, declared)
    out["declared_abs_floor"] = floor
    out["declared_abs_floor_result"] = floor_result
    if floor_s1 is not None:
        out["declared_abs_floor_exponent_ge_1"] = floor_s1
    out["declared_reason"] = reason
    out["bound"] = ("|computed - exact| <= declared_ulps ulp(exact) where every argument and the exact "
                    "result are normal or zero; + declared_abs_floor where one is subnormal (where only "
                    "the result is, declared_abs_floor_result; pow with s >= 1, "
                    "declared_abs_floor_exponent_ge_1)")
    return out


# -- reading the data -----------------------------------------------------------------------

def measurements(data: dict) -> list:
    """The measurements a data file holds, each a dict with its machine, date, config and
    records: schema 2 keeps one a machine (``"measurements"``), schema 1 was one alone."""
    if data.get("schema", 1) >= 2:
        return list(data["measurements"])
    return [{k: v for k, v in data.items() if k not in ("schema", "unit", "bound")}]


@functools.lru_cache(maxsize=None)
def _load(path: str = str(DATA)) -> dict:
    """(function, dtype, backend) -> the records of every measurement, in the file's order
    (each record knows its ``implementation``: where it was measured)."""
    with open(path) as fh:
        data = json.load(fh)
    out: dict = {}
    for meas in measurements(data):
        for r in meas["records"]:
            out.setdefault((r["function"], r["dtype"], r["backend"]), []).append(r)
    return out


def _records_of(function: str, dtype, backend: str) -> list:
    if function not in FUNCTIONS:
        raise ValueError(f"function: unknown function {function!r}; valid: {', '.join(FUNCTIONS)}")
    try:
        name = resolve_dtype(dtype).name
    except ValueError:
        raise ValueError(f"dtype: unknown format {dtype!r}; valid: {', '.join(DTYPES)}") from None
    if backend not in BACKENDS:
        raise ValueError(f"backend: unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    try:
        return _load()[(function, name, backend)]
    except KeyError:
        raise ValueError(f"function: no measurement of {function!r} in {name} on {backend!r} in {DATA}") from None


def _here(function: str, dtype, backend: str) -> dict | None:
    """The record measured on the implementation this process runs, or None."""
    impl = implementation(function, dtype, backend)
    if impl is None:
        return None
    for r in _records_of(function, dtype, backend):
        if r.get("implementation") is not None and r["implementation"] == impl:
            return r
    return None


def record(function: str, dtype, backend: str) -> dict:
    """The stored measurement of (function, dtype, backend) from ``DATA``: the one made on
    the implementation this process runs where there is one, else the file's first."""
    recs = _records_of(function, dtype, backend)
    return _here(function, dtype, backend) or recs[0]


def declared_ulps(function: str, dtype, backend: str) -> float:
    """The error bound an analysis should use for the library's ``function``, in ulps of
    the exact value (with ``declared_abs_floor``): measured, documented, with margin.

    The bound of the measurement made on the implementation this process runs
    (``implementation``: numpy's dispatch, the C library, jaxlib), where one was; else the
    largest ``declared_ulps_elsewhere`` of the measurements, which the documented worst
    cases bound."""
    return _declared(function, dtype, backend, "declared_ulps", "declared_ulps_elsewhere")


def _declared(function, dtype, backend, key: str, elsewhere: str, older: str | None = None) -> float:
    """``key`` of the measurement made on the implementation this process runs, else the
    largest ``elsewhere`` (or ``key``) of any measurement; ``older``: the key a record made
    before ``key`` existed stands on instead (a larger, coarser value)."""
    def get(r, k):
        return float(r[k] if older is None or k in r else r[older])

    here = _here(function, dtype, backend)
    if here is not None:
        return get(here, key)
    return max(get(r, elsewhere if elsewhere in r else key) for r in _records_of(function, dtype, backend))


def measured_here(function: str, dtype, backend: str) -> bool:
    """Whether ``declared_ulps`` gives a measured bound here: some measurement was made on
    the very implementation this process runs (else the documented worst cases + 1 ulp)."""
    return _here(function, dtype, backend) is not None


def in_force(dtype, backend: str) -> str:
    """Which declarations an analysis in ``dtype`` on ``backend`` uses here, in words: for a
    results table's rows (a bound on a machine whose loops nobody measured is looser)."""
    fns = [f for f, fn in FUNCTIONS.items() if f != "pow" and backend in fn.backends]
    other = [f for f in fns if not measured_here(f, dtype, backend)]
    if not other:
        return "measured"
    return f"documented worst case + 1 ulp for {', '.join(other)} (not the implementation measured)"


def declared_abs_floor(function: str, dtype, backend: str) -> float:
    """The absolute floor beside ``declared_ulps`` (nonzero where subnormals are flushed):
    the measured implementation's where it runs here, else the largest of any."""
    return _declared(function, dtype, backend, "declared_abs_floor", "declared_abs_floor")


def declared_abs_floor_exponent_ge_1(dtype, backend: str) -> float:
    """pow's floor where its exponent is >= 1 (a flushed subnormal base then costs at most
    the smallest normal): ``declared_abs_floor_exponent_ge_1``, else ``declared_abs_floor``."""
    return _declared("pow", dtype, backend, "declared_abs_floor_exponent_ge_1", "declared_abs_floor_exponent_ge_1",
                     older="declared_abs_floor")


def declared_abs_floor_result(function: str, dtype, backend: str) -> float:
    """The floor where every argument is normal (or zero) and only the exact result may be
    subnormal (a flushed result): the record's ``declared_abs_floor_result``, or
    ``declared_abs_floor`` in a record measured before the two were told apart."""
    return _declared(function, dtype, backend, "declared_abs_floor_result", "declared_abs_floor_result",
                     older="declared_abs_floor")
