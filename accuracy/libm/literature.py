"""The documented worst cases of the library functions (``accuracy.libm``): the JAX accuracy
table, glibc's libm-test-ulps, numpy's SVML and SIMD pull requests and IEEE 754's sqrt, each
with its source, and which of them apply to the implementation that runs. A declared error
(``_declared.declare``) is at least the documented one that applies; where nothing was
measured on this machine's implementation, the largest of every path (``every_path``)."""

from __future__ import annotations

from ..dtypes import resolve as resolve_dtype

# Documented worst cases, in ulps of the exact value (0.5 = correctly rounded).
JAX_DOC = ("JAX documentation, 'Numerical accuracy' (docs/accuracy.md, jax-ml/jax commit "
           "031068b03451af03f8797eee4c0e0a228fbbd6de), CPU (x86_64) column: ulps against the exact "
           "value; exhaustive for 16-bit types and unary float32, sampled for float32 atan2 and all "
           "float64; subnormal pairs under flush-to-zero counted as 0 ulps")
JAX_TABLE = {
    "bfloat16": {"acos": 1.5, "atan2": 1.0, "cos": 0.5, "sin": 0.5, "sqrt": 0.5, "rsqrt": 0.5},
    "float16": {"acos": 1.5, "atan2": 1.0, "cos": 1.0, "sin": 1.0, "sqrt": 0.5, "rsqrt": 0.5},
    # rsqrt float32: "1.0-2.0, CPU bound depends on AMD vs Intel": the larger
    "float32": {"acos": 1.5, "atan2": 0.5, "cos": 0.5, "sin": 0.5, "sqrt": 0.5, "rsqrt": 2.0},
    "float64": {"acos": 1.5, "atan2": 0.5, "cos": 0.5, "sin": 0.5, "sqrt": 0.5, "rsqrt": 1.5},
}
GLIBC_DOC = ("glibc sysdeps/x86_64/fpu/libm-test-ulps (bminor/glibc commit "
             "0003605a54344a459ff756ae5ffe72416a9b64e3), round-to-nearest entries: the worst error "
             "glibc's test suite has seen, in ulps of the correctly rounded result (k there is at "
             "most k + 0.5 here); a function with no entry (atan2 double) showed none")
GLIBC_TABLE = {"double": {"acos": 1, "atan2": 0, "cos": 1, "sin": 1, "sqrt": 0, "pow": 1},
               "float": {"acos": 1, "atan2": 2, "cos": 1, "sin": 1, "sqrt": 0, "pow": 1}}
SVML_DOC = ("numpy pull request #19478 (Intel SVML for AVX-512 in numpy's umath: sin, cos, acos, "
            "atan2, ... in float32 and float64): 'The maximum ULP error across all the "
            "implementations is 4 ULP'")
NUMPY_SINCOS_DOC = ("numpy pull request #13368 (numpy's own AVX2/AVX512F float32 sin and cos, "
                    "Cody-Waite reduction and polynomials): 'maximum ULP error = 1.49'")
IEEE_SQRT = ("IEEE 754-2019 sec. 5.4.1: squareRoot is correctly rounded (0.5 ulp here), in numpy "
             "(C sqrt) and XLA alike")


def literature(function: str, dtype: str, backend: str, numpy_is_libm: bool | None = None) -> list:
    """The documented worst cases that apply to the implementation that runs.

    ``numpy_is_libm``: whether numpy's results equal glibc's (rounded to the format) on the
    measured arguments (``libm_agreement``); it decides which numpy path ran.
    """
    fmt = resolve_dtype(dtype)
    out = []
    if function == "sqrt":
        return [{"source": IEEE_SQRT, "ulps": 0.5, "guarantee": True}]
    if backend == "jax":
        return _jax_doc(fmt, function)
    if fmt.precision < 24:
        out.append({"source": GLIBC_DOC + "; composed with one rounding to the format: "
                    "0.5 + (k + 0.5) 2^(p - 24)", "ulps": _glibc_ulps(function, fmt),
                    "applies": bool(numpy_is_libm)})
        return out
    libm_bound = _glibc_ulps(function, fmt)
    if numpy_is_libm:
        out.append({"source": GLIBC_DOC, "ulps": libm_bound, "applies": True})
    else:
        if function in ("sin", "cos") and fmt.precision == 24:
            # numpy dispatches float32 sin and cos to its own SIMD code (loops_trigonometric),
            # acos and atan2 to SVML (loops_umath_fp) on AVX512_SKX
            out.append({"source": NUMPY_SINCOS_DOC, "ulps": 1.49, "applies": True})
        else:
            out.append({"source": SVML_DOC, "ulps": 4.0, "applies": True})
    return out


def _jax_doc(fmt, function: str) -> list:
    """The JAX table's entry, or none (pow is not in it: jax's declared error is then the
    measured worst + ``SAMPLED_MARGIN``, on any jaxlib)."""
    ulps = JAX_TABLE[fmt.name].get(function)
    return [] if ulps is None else [{"source": JAX_DOC, "ulps": ulps}]


def _glibc_ulps(function: str, fmt) -> float:
    """glibc's documented worst case in ulps of the exact value (its k + 0.5); below float32,
    where numpy (float16) and ml_dtypes (bfloat16) evaluate the float32 function and round,
    composed with that rounding: 0.5 + (k + 0.5) 2^(p - 24)."""
    if fmt.precision < 24:
        return 0.5 + (GLIBC_TABLE["float"][function] + 0.5) * 2.0 ** (fmt.precision - 24)
    return GLIBC_TABLE["double" if fmt.precision == 53 else "float"][function] + 0.5


def every_path(function: str, dtype: str, backend: str) -> list:
    """The documented worst cases of every implementation numpy or XLA may run for this
    function and format on a CPU: what bounds it where the measured one does not run.
    numpy: the C library's (glibc's table, composed with one rounding below float32), SVML's
    4 ulps (AVX-512 loops, float16 ones included) and, for float32 sin and cos, numpy's own
    SIMD code's 1.49; jax: the JAX accuracy table."""
    fmt = resolve_dtype(dtype)
    if function == "sqrt":
        return [{"source": IEEE_SQRT, "ulps": 0.5}]
    if backend == "jax":
        return _jax_doc(fmt, function)
    out = [{"source": SVML_DOC, "ulps": 4.0}, {"source": GLIBC_DOC, "ulps": _glibc_ulps(function, fmt)}]
    if function in ("sin", "cos") and fmt.precision == 24:
        out.append({"source": NUMPY_SINCOS_DOC, "ulps": 1.49})
    return out
