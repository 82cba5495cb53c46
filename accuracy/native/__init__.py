"""Native CPU kernels for the recurrences, compiled on first use.

XLA on the CPU runs a loop of k steps as k small kernel launches, about 8-13 us a step
(paper/performance.md): for 4096 scanlines x 1025 samples, 8-13 ms against a floor of 0.5 ms
for writing the output. ``recur.cc`` runs a whole recurrence in one XLA custom call
(``jax.ffi``): 32 scanlines a block in SIMD lanes, tiles of 16 steps transposed in
registers and written as whole cache lines of the samples-contiguous output, the blocks
split over XLA's intra-op threads, taken a few at a time where rows are short. A row no
longer than a tile (k + 1 <= 16 in float32: a mesh's spans) runs in one tile, its heads
and steps together, and float32 writes it by one transpose and a masked store a row, the
block's rows contiguous; before, every sample was a scalar store (the kernel alone at
k = 7: 1.47 -> 0.79 ns a pixel against 0.55 at k = 1024, same rounds, a loaded machine).

The arithmetic is not changed: each step is the method's own expression with the fused
multiply-adds XLA puts in the pure-XLA loop (LLVM fuses the first product of a sum or
difference), written out with ``std::fma`` and compiled with ``-ffp-contract=off``.
``tests/test_native.py`` checks every kernel bitwise against the XLA loop, so results
name the arithmetic ``jax`` either way. Float32 and float64 as above. XLA computes
bfloat16 on the CPU one operation at a time in float32, rounding every result back (no
fused multiply-adds), and the kernels do the same - which is also the numpy backend's
arithmetic, bitwise (tested). Float16 XLA computes natively where the CPU has
AVX512-FP16, every operation rounded to float16 and its fused multiply-adds single-rounding
float16 ones; the kernels are built for float16 only there (``dtypes()``), with
``__builtin_fmaf16`` (vfmadd...ph). (An earlier try that fused in float32 and rounded to
float16 - two roundings - differed from XLA by an ulp at the pipeline's last sample.)
Elsewhere XLA's float16 is another arithmetic and the XLA loop runs.

``demoivre-blocked`` is not a loop of k steps but two short recurrences (the powers
Z^1..Z^16 and the anchors Z^(16m)) and one large broadcasting product; its kernel runs
the recurrences in the lanes of 16 rows and then writes each row as one contiguous
stream, 16 samples a vector. XLA's fused multiply-adds in that product depend on the
weights' shape: for (C, S) with C S > 1, the pipeline's but for a lone single-channel
scanline, it fuses the second product of Im(W P) = Re(W) Im(P) + Im(W) Re(P), and the
kernel does the same (bitwise, every k and C tested); for weights of shape (S,) or
(1, 1) it fuses others, so there the two agree within two ulps, not bitwise. The
kernel's values do not depend on the shape (XLA's do: a scanline shaded alone and in a
batch can differ by an ulp).

The kernels are built with the machine's C++ compiler (``$CXX``, else ``c++`` or ``g++``)
against the FFI headers that ship with jaxlib, into ``$ACCURACY_CACHE`` (default
``~/.cache/accuracy``), keyed by the source, flags, compiler, jaxlib and CPU. Where
that fails, a warning says why and the XLA loop runs (same values, slower).
``ACCURACY_NATIVE_MARCH`` sets their target (``-march=``, default ``native``: this CPU),
and is part of the flags and so of the key: ``x86-64-v3`` (AVX2 and FMA) builds them
without float16 on any CPU. With ``XLA_FLAGS=--xla_cpu_max_isa=AVX2`` as well (XLA then
computes float16 through float32, as on a CPU without AVX512-FP16), this stands in for
such a CPU, as the README's test section does to time the suite; a capped XLA with the
default target would leave float16 kernels that are not XLA's arithmetic.
``ACCURACY_NATIVE=0`` turns the kernels off; ``describe()`` says what is in use, for
provenance. They are CPU kernels: with a GPU as JAX's default device the XLA loop runs
there (experiments/gpu_check.py compares it with the CPU).
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

SOURCE = Path(__file__).with_name("recur.cc")
# the parts recur.cc includes: the formats' arithmetic, the methods' steps, writing the output
HEADERS = tuple(SOURCE.with_name(n) for n in ("recur_arith.h", "recur_methods.h", "recur_output.h"))

# name -> number of parameters (the kernel's own check repeats it)
KERNELS = {"demoivre": 4, "singleton": 4, "chebyshev": 3, "reinsch": 4, "prefix": 4, "blocked": 4}
# registered method -> the kernel it calls (accuracy/methods/*.py)
METHODS = {"demoivre": "demoivre", "demoivre-prefix": "prefix", "chebyshev": "chebyshev",
           "reinsch": "reinsch", "singleton": "singleton",
           "demoivre-blocked": "blocked"}
DTYPES = ("float32", "float64", "bfloat16")     # and float16 where the CPU has it (dtypes())

# Where XLA itself fuses differently from the kernel, the two agree within these many
# ulps of 1 (the format's eps), not bitwise (tests/test_native.py): small_k on the
# intensity itself, blocked_shape times the weights' scale |wa| + |wt|.
AGREEMENT_ULPS = {
    # k <= 2: XLA inlines a loop of one step (or none) into its neighbours and picks
    # other fused multiply-adds there; the kernel keeps the same ones at every k. Where XLA
    # targets AVX2 (no AVX-512: XLA_FLAGS=--xla_cpu_max_isa=AVX2 shows it), the prefix
    # scan's short product tree at k <= 4 is fused differently too (1 ulp seen, float32)
    "small_k": 4,
    # demoivre-blocked with weights (S,) or (1, 1): XLA fuses another product of
    # Im(W_m P_j) in the block product (above); one product's rounding, twice
    "blocked_shape": 2,
}

# The kernels' target, read once at import: this CPU unless ``$ACCURACY_NATIVE_MARCH`` names
# another (any ``-march=`` value of the compiler, e.g. ``x86-64-v3``: AVX2 and FMA, no float16).
MARCH = os.environ.get("ACCURACY_NATIVE_MARCH", "").strip() or "native"

FLAGS = ("-O3", f"-march={MARCH}", "-mprefer-vector-width=512", "-ffp-contract=off", "-fopenmp-simd",
         "-std=c++17", "-shared", "-fPIC")


def wanted() -> bool:
    """Whether the environment allows the kernels (``ACCURACY_NATIVE=0`` does not)."""
    return os.environ.get("ACCURACY_NATIVE", "1").strip().lower() not in ("0", "false", "no", "off")


def cache_dir() -> Path:
    root = os.environ.get("ACCURACY_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "accuracy"


def compiler() -> str | None:
    for name in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _cpu_signature() -> str:
    """The CPU's flags line (``accuracy.bench.machine.cpu_signature``, the one machine probe)."""
    from ..bench.machine import cpu_signature

    return cpu_signature()


@functools.lru_cache(maxsize=None)
def _compiler_version(cxx: str) -> str:
    try:
        return subprocess.run([cxx, "--version"], capture_output=True, text=True,
                              timeout=30).stdout.splitlines()[0]
    except (OSError, subprocess.SubprocessError, IndexError):
        return "unknown"


def build_key(cxx: str | None = None) -> str:
    """sha256 (hex) of what the built kernels depend on: ``recur.cc`` and its ``HEADERS``, ``FLAGS`` (with
    ``-march=MARCH``: the build target, this CPU by default), the compiler's version, jaxlib's
    and the CPU's flags (``/proc/cpuinfo``). The library is ``recur-<first 16>.so``;
    ``accuracy.provenance.machine_key`` reuses it. Raises RuntimeError without a compiler."""
    import jaxlib

    cxx = cxx or compiler()
    if cxx is None:
        raise RuntimeError("no C++ compiler found (set CXX)")
    key = hashlib.sha256(b"\0".join([SOURCE.read_bytes(), *(h.read_bytes() for h in HEADERS), " ".join(FLAGS).encode(),
                                     _compiler_version(cxx).encode(), jaxlib.__version__.encode(),
                                     _cpu_signature().encode()]))
    return key.hexdigest()


def build(cache: Path | None = None, cxx: str | None = None) -> Path:
    """Compile ``recur.cc`` (once per source, flags, compiler, jaxlib and CPU); the .so path.

    Raises RuntimeError with the compiler's message when it cannot be built. Safe to call
    from several processes at once (each writes a temporary file, then renames it).
    """
    import jax.ffi

    cxx = cxx or compiler()
    if cxx is None:
        raise RuntimeError("no C++ compiler found (set CXX)")
    cache = Path(cache) if cache is not None else cache_dir()
    target = cache / f"recur-{build_key(cxx)[:16]}.so"
    if target.exists():
        return target
    cache.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".recur-", suffix=".so", dir=cache)
    os.close(fd)
    cmd = [cxx, *FLAGS, f"-I{jax.ffi.include_dir()}", str(SOURCE), "-o", tmp]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        if res.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{res.stderr[-2000:]}")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


def unsupported_cpu() -> str | None:
    """Why this CPU is not one the kernels' rounding is known for, or None.

    The kernels fuse the products XLA fuses; XLA fuses only where the CPU has a fused
    multiply-add, and its choice was checked on x86-64 (tests/test_native.py). Elsewhere
    (no FMA, another architecture) the XLA loop runs.
    """
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return f"checked on x86-64 only, this is {platform.machine()}"
    flags = _cpu_signature().split()
    if "fma" not in flags:
        return "the CPU reports no fused multiply-add (fma), so XLA fuses none"
    return None


@functools.lru_cache(maxsize=1)
def _load():
    """(library, None) once built and registered with XLA, or (None, reason)."""
    why = unsupported_cpu()
    if why is not None:
        return None, why
    try:
        import jax.ffi

        path = build()
        lib = ctypes.CDLL(str(path))
        for name in KERNELS:
            jax.ffi.register_ffi_target(f"accuracy_{name}", jax.ffi.pycapsule(getattr(lib, f"accuracy_{name}")),
                                        platform="cpu")
        return (lib, path), None
    except Exception as e:     # any failure leaves the XLA loop, which gives the same values
        reason = f"{type(e).__name__}: {e}"
        warnings.warn(f"accuracy.native: kernels unavailable, using the XLA loop ({reason})",
                      RuntimeWarning, stacklevel=3)
        return None, reason


def available() -> bool:
    return _load()[0] is not None


def dtypes() -> tuple:
    """The formats with kernels here: DTYPES, and float16 where the kernels were built with
    AVX512-FP16 (this CPU computes float16 natively, and so does XLA); () without kernels."""
    lib = _load()[0]
    if lib is None:
        return ()
    return DTYPES + (("float16",) if lib[0].accuracy_has_float16() else ())


def describe() -> dict:
    """What a computation on the jax backend uses for the recurrences, for provenance."""
    if not wanted():
        return {"native": False, "reason": "ACCURACY_NATIVE=0"}
    lib, reason = _load()
    if lib is None:
        return {"native": False, "reason": reason}
    cxx = compiler()
    return {"native": True, "library": lib[1].name, "compiler": _compiler_version(cxx) if cxx else None,
            "flags": " ".join(FLAGS), "dtypes": list(dtypes())}


def key() -> dict:
    """What the native kernels add to the values' dependence on the machine, for
    ``accuracy.provenance.machine_key``: whether they run, for which formats (float16
    only where built with AVX512-FP16), and the ``build_key`` they were built under."""
    if not wanted():
        return {"native": False}
    if _load()[0] is None:
        return {"native": False}
    return {"native": True, "dtypes": list(dtypes()), "build": build_key()}


def call(name: str, params, steps: int):
    """The kernel ``name`` on ``params`` (arrays broadcasting to (...,)): (..., steps + 1).

    Returns None where it does not apply (a format not in ``dtypes()``, JAX's default
    device not the CPU, or the kernels unavailable); the caller then runs the XLA loop.
    """
    import jax
    import jax.numpy as jnp

    if len(params) != KERNELS[name]:
        raise ValueError(f"{name}: {KERNELS[name]} parameters, got {len(params)}")
    dtype = jnp.result_type(*params)
    if jax.default_backend() != "cpu" or dtype.name not in dtypes():
        return None
    ps = jnp.broadcast_arrays(*[jnp.asarray(p).astype(dtype) for p in params])
    shape = ps[0].shape
    out = jax.ffi.ffi_call(f"accuracy_{name}", jax.ShapeDtypeStruct(shape + (steps + 1,), dtype),
                           vmap_method="broadcast_all")
    return out(*ps)
