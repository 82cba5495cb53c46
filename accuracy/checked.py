"""``shade`` on the jax backend: the values and their checks, compiled.

Around the computation (``shading.compute``) ``shade`` checks that every input vector is
finite and not zero after rounding to the format, scales each by a power of two
(``inputs.scale_pow2``), refuses exactly opposite normals, zeroes the samples past a
scanline's own k, refuses a non-finite value and warns past a method's usable range
(``usability``). Done on the host, these cost several times the compiled computation
(4096 x 1025 float32: 3.8 ms against 0.87 ms for Gouraud; 16,384 spans of k = 7 paid
them per scanline). Here all of it but the rounding runs compiled, in two small
programs around the values' own (``prologue``, the pipeline ``shading._jitted``,
``epilogue``: the arrays stay on the device between them), which give the values, a
byte a scanline (``ISSUES``: the input checks, the opposite normals, the usability
prefilter) and one sum a row of samples, so that the host reads two small arrays and
looks further only where they say so:

- the inputs are checked and scaled on their bits (integer operations, which no
  flushing of subnormals touches): a finite, non-zero vector whose scaling involves no
  subnormal is scaled by subtracting from its exponent fields, which is
  ``inputs.scale_pow2`` exactly; any other vector sends the call back to the host's
  checks (``inputs.prepare``), which raise, or scale it there;
- a row's sum is finite only if every sample is (NaN and infinities propagate through
  a sum); a non-finite sum (or one that overflowed) has its row checked sample by sample.

The values are the pipeline's bitwise: its very program computes them (and
``tests/test_checked.py`` compares them with the host's checks for every method and format).
"""

from __future__ import annotations

import functools

import numpy as np

from . import backends, inputs
from .dtypes import Format, resolve as resolve_dtype

BAD_INPUT, HOST_SCALE, OPPOSITE, SUSPECT, NEAR_OPPOSITE = 1, 2, 4, 8, 16   # ISSUES: bits of a scanline's byte
ISSUES = {"bad_input": BAD_INPUT, "host_scale": HOST_SCALE, "opposite": OPPOSITE, "suspect": SUSPECT,
          "near_opposite": NEAR_OPPOSITE}


def scale_bits(v, fmt: Format, scale: bool):
    """``inputs.scale_pow2`` on the bits of ``v`` (S, 3), in the compiled program: (scaled,
    issue), issue (S,) uint8 with BAD_INPUT where the vector has a non-finite component or
    is zero, HOST_SCALE where a subnormal is involved (left to the host). Exact: the
    largest component's biased exponent E becomes bias - 1 (its magnitude in [0.5, 1)),
    every exponent field moving by d = E - (bias - 1), none leaving the normal range."""
    import jax.numpy as jnp
    from jax import lax

    mant = fmt.precision - 1
    ebits = fmt.bits - 1 - mant
    emax, bias = (1 << ebits) - 1, (1 << (ebits - 1)) - 1
    it = {16: jnp.int16, 32: jnp.int32, 64: jnp.int64}[fmt.bits]
    s = lax.bitcast_convert_type(v, it)
    mag = s & it((1 << (fmt.bits - 1)) - 1)
    ex = mag >> mant
    col = lambda x, f: f(f(x[:, 0], x[:, 1]), x[:, 2])      # noqa: E731  (columns: no reduction)
    e_max = col(ex, jnp.maximum)[:, None]
    nonzero = mag != 0
    bad = (e_max[:, 0] == emax) | ~col(nonzero, jnp.logical_or)
    if not scale:
        return v, jnp.where(bad, BAD_INPUT, 0).astype(jnp.uint8)
    d = e_max - (bias - 1)
    sub = col(nonzero & ((ex == 0) | (ex - d <= 0)), jnp.logical_or)
    issue = (jnp.where(bad, BAD_INPUT, 0) | jnp.where(sub, HOST_SCALE, 0)).astype(jnp.uint8)
    scaled = jnp.where(nonzero, s - (d << mant).astype(it), s)
    return lax.bitcast_convert_type(scaled, v.dtype), issue


def _cosine(a, b, fmt: Format):
    """cos(theta) in float32 (float64 for float64), as ``usability.warn_if_unusable`` has it."""
    import jax.numpy as jnp

    wide = jnp.float64 if fmt.name == "float64" else jnp.float32
    a, b = a.astype(wide), b.astype(wide)
    a0, a1, a2, b0, b1, b2 = a[:, 0], a[:, 1], a[:, 2], b[:, 0], b[:, 1], b[:, 2]
    return (a0 * b0 + a1 * b1 + a2 * b2) / jnp.sqrt((a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2))


@functools.lru_cache(maxsize=512)
def prologue(dtype: str, normalize: bool):
    """The checks and scaling of the inputs, compiled: (na, nb, light, view, k, issues).

    Arguments: na, nb, light, view (S, 3) rounded to the format, not scaled; k (an
    integer or (S,)), broadcast to (S,); lo, hi, the usability prefilter
    (``usability.prefilter``). Its own program: the values' program (``shading._jitted``,
    the pipeline itself) takes its outputs as arguments, so the values are the
    pipeline's by construction. One program of the three is not: measured on 2026-12-24
    (jax 0.10.2, an AMD EPYC with AVX-512), prologue, pipeline and epilogue compiled
    together, even with ``lax.optimization_barrier`` around the pipeline's arguments and
    results, gave other values in 32 of the 56 float32 and float64 cases tried (14
    methods, two shapes: XLA contracts other multiply-adds), the same in bfloat16 and
    float16; and it compiled no faster (0.2-0.6 s a shape either way). Measured again on
    2026-12-25 (prologue and pipeline merged, the same 56 cases on other random inputs: 31
    differed): the differences are the multiply-adds of the geometry (at 4096 scanlines in
    float32, 7,160 of Nt's 12,288 components and 1,956 of the 4096 sin(theta) differ; c and
    theta do not), so only the methods that use the angle differ.

    What the three programs cost, and what did not help (2026-12-25, the benchmark's
    conditions: a 16 MB output written just before, ``accuracy bench --only door``): a
    program that computes almost nothing costs 0.3-0.5 ms there (one ``scale_bits`` of
    (3 S, 3), with its concatenation: 0.41 ms at S = 4096), and the non-finite pass over
    the values costs 0.7 ms at 4096 x 1025 float32, whether in XLA's reduction (two
    threads) or on the host (C, one thread or two; 0.24 ms when the values are still in
    cache: the pass waits on memory). The same checks on the host (a C pass over the
    inputs' bits and one over the values, called through ctypes; the experiment was not
    kept) made ``shade`` no faster than these programs, beyond the machine's noise, in two
    runs each. The values' checks inside the values' program
    (``epilogue``'s sums beside ``shading.compute``) gave the pipeline's values in the 56
    cases above, but not with a k per scanline, a fallback and the specular term (Gouraud
    with a Phong fallback: 105 values an ulp apart): they are not bitwise by construction.
    """
    import jax
    import jax.numpy as jnp

    fmt = resolve_dtype(dtype)

    def run(na, nb, light, view, k, lo, hi):
        vecs = [na, nb, light] + ([] if view is None else [view])
        done = [scale_bits(v, fmt, normalize) for v in vecs]
        issue = functools.reduce(jnp.bitwise_or, [d[1] for d in done])
        na, nb, light = (d[0] for d in done[:3])
        if normalize:
            sa, sb, unscaled = na, nb, None
        else:       # the cosine of scaled copies: unscaled, a square may overflow or vanish
            (sa, ia), (sb, ib) = scale_bits(vecs[0], fmt, True), scale_bits(vecs[1], fmt, True)
            unscaled = ((ia | ib) & HOST_SCALE) != 0      # a subnormal: the copy is not scaled
        c = _cosine(sa, sb, fmt)
        near = ~(c > inputs.NEAR_OPPOSITE_COSINE["float64" if fmt.name == "float64" else "float32"])
        ok = (c >= lo) & (c <= hi)
        if unscaled is not None:
            near, ok = near | unscaled, ok & ~unscaled
        issue = issue | jnp.where(ok, 0, SUSPECT).astype(jnp.uint8)
        # candidates for exactly opposite normals (NaN too), decided exactly on the host
        issue = issue | jnp.where(near, NEAR_OPPOSITE, 0).astype(jnp.uint8)
        return na, nb, light, None if view is None else done[3][0], jnp.broadcast_to(k, na.shape[:1]), issue

    return jax.jit(run)


@functools.lru_cache(maxsize=512)
def epilogue(steps: int, per_scanline_k: bool, bits: int):
    """The checks of the values, compiled: (values, issues, row sums (C S,)) from the
    values' program's (channels, flags), the prologue's issues and k; the values zeroed
    past each scanline's own k (with ``per_scanline_k``; else None: the channels as they are)."""
    import jax
    import jax.numpy as jnp

    def run(out, flags, issue, k):
        if per_scanline_k:
            out = jnp.where(jnp.arange(steps + 1) <= k[:, None], out, 0)
        issue = issue | jnp.where(flags[0], OPPOSITE, 0).astype(jnp.uint8)
        rows = out.reshape(-1, out.shape[-1])
        sums = jnp.dot(rows, jnp.ones(rows.shape[-1], rows.dtype),
                       preferred_element_type=jnp.float32 if bits == 16 else None)
        return out if per_scanline_k else None, issue, sums

    return jax.jit(run)


def refuse_non_finite(bad, method, backend, batch, fmt):
    """Raise for the first True of ``bad`` (C, S): a non-finite value of that channel and scanline."""
    c, i = (int(v[0]) for v in np.nonzero(bad))
    term = "specular" if c else "diffuse"
    raise ValueError(f"{method} in {fmt.name} ({backend}) gave a non-finite {term} value at "
                     f"{inputs.where_in_batch(i, batch.shape)}; inputs: na={batch.na[i]}, "
                     f"nb={batch.nb[i]}, light={batch.light[i]}")


def run_prologue(cfg, batch, fmt: Format, prefilter):
    """``prologue`` on a prepared batch (``shading._configure``'s): (na, nb, light, view, k,
    issues), device arrays that may still be computing."""
    k = batch.k if cfg.per_scanline_k else np.int64(batch.k)
    with backends.precision_scope(fmt):
        return prologue(cfg.dtype, cfg.normalize)(batch.na, batch.nb, batch.light, batch.view, k, *prefilter)


def run_epilogue(cfg, fmt: Format, out, flags, issue, k):
    """``epilogue`` on the pipeline's (channels, flags) and the prologue's issues and k:
    (values zeroed past each k or None, issues, row sums), device arrays."""
    with backends.precision_scope(fmt):
        return epilogue(cfg.steps, cfg.per_scanline_k, fmt.bits)(out, flags, issue, k)


def run(cfg, batch, eps, shininess, fmt, method, prefilter):
    """The values (C, S, steps+1), checked, and the usability suspects (scanline indices);
    None where an input needs the host's checks (``inputs.prepare``) or scaling."""
    from .shading import _jitted

    na, nb, light, view, k, issue = run_prologue(cfg, batch, fmt, prefilter)
    with backends.precision_scope(fmt):
        out, flags = _jitted(cfg)(na, nb, light, view, k, eps, shininess)
    masked, issue, sums = run_epilogue(cfg, fmt, out, flags, issue, k)
    issue = np.asarray(issue)
    out = np.asarray(out if masked is None else masked)
    if issue.any():
        if (issue & (BAD_INPUT | HOST_SCALE)).any():
            return None
        inputs.check_opposite(batch.na, batch.nb, fmt, batch.shape, computed=(issue & OPPOSITE) != 0,
                              candidates=np.flatnonzero(issue & NEAR_OPPOSITE), backend=cfg.backend)
    sums = np.asarray(sums)
    if not np.isfinite(sums).all():       # some row holds a non-finite value, or its sum overflowed
        rows = out.reshape(-1, out.shape[-1])
        bad = np.zeros(rows.shape[0], bool)
        idx = np.flatnonzero(~np.isfinite(sums))
        bad[idx] = ~np.isfinite(rows[idx]).all(axis=-1)
        if bad.any():
            refuse_non_finite(bad.reshape(out.shape[:2]), method, cfg.backend, batch, fmt)
    return out, np.flatnonzero(issue & SUSPECT)
