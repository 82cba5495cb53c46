"""``shade``: one entry point for every method, format and arithmetic.

The pipeline for a batch of scanlines (paper/math.md sec. 1), all in the studied format:

1. check and round the inputs to the format (``accuracy.inputs``);
2. normalize Na, Nb, L (and V) in the format, after an exact power-of-two scaling;
   with ``normalize=False`` they are taken as given;
3. per scanline: c, Nt, sin(theta) (``accuracy.setup.geometry``), then the angle setup
   (``acos``, ``atan2``, ``maclaurin:N``), then Ia = L.Na, It = L.Nt;
4. the method's kernel, for the diffuse light and, with ``view``, for the Blinn half
   vector H = (L+V)/|L+V| from the same Z: S(n) = max(0, H.N(n))^shininess;
5. scanlines with theta < eps take the fallback (``constant``: the paper's Z = (1,0);
   ``gouraud``; ``phong``).

Backends: ``jax`` (jit; XLA's fused multiply-adds; the recurrences as native kernels
with the same values, ``accuracy.native``, unless ``ACCURACY_NATIVE=0``) and ``numpy``
(per-operation rounding). Nothing comes back silently as NaN: a non-finite result raises, naming the
scanline. On jax the checks of the rounded inputs, their scaling and the checks of the
values run in the values' own program (``accuracy.checked``); the usability warning is
``accuracy.usability``'s.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import backends, checked, inputs, methods
from . import native as native_mod
from . import setup as setup_mod
from .dtypes import Format, resolve as resolve_dtype
from .ops import ArrayOps, dot3
from .usability import _WARNED, UnusableWarning, prefilter  # noqa: F401  (re-exported)
from .usability import usable_cosines as _usable_cosines  # noqa: F401
from .usability import warn_if_unusable as _warn_if_unusable

FIELDS = ("wa", "wt", "wb", "w", "na", "nb", "k", "theta", "phi", "cos_phi", "sin_phi", "sin_half_phi")


class Terms(NamedTuple):
    diffuse: np.ndarray
    specular: np.ndarray | None


@dataclass(frozen=True)
class Config:
    """Everything static about a computation: it keys the jit cache."""
    method: str
    fallback: str
    setup: str
    dtype: str
    backend: str
    steps: int
    specular: bool
    normalize: bool
    use_fallback: bool
    per_scanline_k: bool
    native: bool = False     # recurrences as native kernels (jax only; same values)


def normalize(v, xp, ops=None):
    """v / |v|, |v| = sqrt(v . v) in the format. ``ops.shared`` marks the norm as one value
    every component shares (the rounding-error analysis carries its error with its sign,
    ``accuracy.analysis.affine``; the identity in the array arithmetics). The norm has no
    other use: under jax XLA takes the quotient as v * rsqrt(v . v) and never forms the
    rounded norm, and the analysis's symbol then stands for the unrounded sqrt(v . v) its
    ball holds (``analysis.rounding.Model.quotient_slack``); a second use of the norm would
    see another value."""
    s = xp.sqrt(dot3(v, v))
    if ops is not None:
        s = ops.shared(s)
    return v / s[..., None]


def half_vector(light, view, xp):
    """Blinn's H = (L + V) / |L + V| in the format (L and V normalized already)."""
    return normalize(light + view, xp)


def run_method(m, fields, steps, bk, fmt, shininess):
    """The method's kernel on the stacked channels (diffuse, then specular)."""
    xp = bk.xp
    if m.interpolates == "intensity" and shininess is not None:
        # Gouraud lights the vertices, then interpolates the lit values
        fields = dict(fields)
        for key in ("wa", "wb"):
            v = fields[key]
            fields[key] = xp.concatenate([v[:1], xp.maximum(v[1:], 0.0) ** shininess])
    out = m.kernel(*[fields[f] for f in m.inputs], steps, bk=bk, fmt=fmt)
    if shininess is not None and m.interpolates != "intensity":
        out = xp.concatenate([out[:1], xp.maximum(out[1:], 0.0) ** shininess])
    return out


def compute(cfg: Config, na, nb, light, view, k, eps, shininess, *, bk=None, ops=None):
    """The whole pipeline in one backend; arrays (S, 3) in the format.

    ``bk`` and ``ops`` replace the backend and arithmetic ``cfg`` names: the rounding-error
    analysis (``accuracy.analysis``) runs this same code on balls.

    Returns (channels (C, S, steps+1), flags (2, S)): flags[0] marks exactly opposite
    normals (slerp undefined), flags[1] the scanlines that took the fallback (computed
    theta < eps): the branch ``accuracy.truth`` must follow.
    """
    bk = backends.resolve(cfg.backend, native=cfg.native) if bk is None else bk
    fmt = resolve_dtype(cfg.dtype)
    xp = bk.xp
    ops = ArrayOps(xp) if ops is None else ops
    m = methods.resolve(cfg.method)
    if cfg.normalize:
        na, nb, light = normalize(na, xp, ops), normalize(nb, xp, ops), normalize(light, xp, ops)
        if view is not None:
            view = normalize(view, xp, ops)
    dirs = [light]
    if view is not None:
        dirs.append(half_vector(light, view, xp))
    w = xp.stack(dirs)                                    # (C, S, 3)
    geo = setup_mod.geometry(na, nb, ops)
    kf = xp.asarray(k)
    ang = setup_mod.parse(cfg.setup).angles(geo, kf, ops, lambda a, b: bk.rounded_ratio(a, b, fmt))
    fields = dict(wa=dot3(w, na), wt=dot3(w, geo.nt), wb=dot3(w, nb), w=w, na=na, nb=nb,
                  k=kf, **ang._asdict())
    out = run_method(m, fields, cfg.steps, bk, fmt, shininess)
    fell_back = ang.theta < eps
    if cfg.use_fallback:
        fb = run_method(methods.resolve_fallback(cfg.fallback), fields, cfg.steps, bk, fmt, shininess)
        out = xp.where(fell_back[..., None], fb, out)
    else:
        fell_back = xp.zeros_like(fell_back)
    antipodal = (geo.s == 0) & (geo.c < 0)
    return out, xp.stack([antipodal, fell_back])


@functools.lru_cache(maxsize=512)
def _jitted(cfg: Config):
    """``compute`` compiled as one program: (channels, flags).

    The flags (opposite normals, the fallback's mask) are read off the values' own
    geometry and theta in the same program, so they cost a comparison a scanline, not
    the normalization and geometry again, and the mask is that of the very arithmetic
    the values took. (An earlier jax gave the channels a transposed layout when the flags
    shared the result tuple, copying the whole output twice, so the flags ran as a
    second program that repeated the normalization and geometry: 7.9 ns of a 34.7 ns
    scanline at k = 7. With jax 0.10.2 the values' fusions are the same with and without
    the flags beside them, native kernels and XLA loop alike: tests/test_native.py checks
    the values bitwise against the channels compiled alone, and that no whole-output copy
    appears.)
    """
    import jax

    return jax.jit(lambda *a: compute(cfg, *a))


def _arguments(cfg: Config, batch: inputs.Batch, fmt: Format):
    """The compiled computation's array arguments: (na, nb, light, view, k)."""
    na, nb, light, view = batch.na, batch.nb, batch.light, batch.view
    if cfg.normalize:
        na, nb, light = (inputs.scale_pow2(v, fmt) for v in (na, nb, light))
        view = None if view is None else inputs.scale_pow2(view, fmt)
    k = np.full(batch.size, batch.k, np.int64) if np.ndim(batch.k) == 0 else batch.k
    return na, nb, light, view, k


def _run(cfg: Config, batch: inputs.Batch, eps, shininess, fmt: Format, flags_only=False):
    """(channels, flags) as numpy arrays; with ``flags_only``, (None, flags)."""
    na, nb, light, view, k = _arguments(cfg, batch, fmt)
    if cfg.backend == "numpy":
        with np.errstate(all="ignore"):
            out, flags = compute(cfg, na, nb, light, view, k, eps, shininess)
        return (None if flags_only else np.asarray(out)), np.asarray(flags)
    with backends.precision_scope(fmt):
        out, flags = _jitted(cfg)(na, nb, light, view, k, eps, shininess)
        return (None if flags_only else np.asarray(out)), np.asarray(flags)


def _checked_on_host(cfg: Config, batch: inputs.Batch, eps, shininess, fmt: Format, method):
    """The values (C, S, steps+1) with ``checked``'s checks made on the host."""
    out, flags = _run(cfg, batch, eps, shininess, fmt)
    if flags[0].any():         # (the exactly opposite ones were refused with the inputs)
        inputs.check_opposite(batch.na, batch.nb, fmt, batch.shape, computed=flags[0], backend=cfg.backend)
    if np.ndim(batch.k):
        out = np.where(np.arange(batch.steps + 1) <= batch.k[:, None], out, 0).astype(out.dtype)
    bad = ~np.isfinite(out).all(axis=-1)      # isfinite on the format itself (ml_dtypes has it)
    if bad.any():
        checked.refuse_non_finite(bad, method, cfg.backend, batch, fmt)
    return out


def _configure(method, na, nb, light, k, *, dtype, backend, setup, eps, fallback, view, shininess,
               normalize, check_values=True):
    """Check every argument; the static Config, the prepared Batch and the scalars
    (``check_values``: see ``inputs.prepare``)."""
    m = methods.resolve(method)
    methods.resolve_fallback(fallback)
    fmt = resolve_dtype(dtype)
    if backend not in backends.BACKENDS:
        raise ValueError(f"backend: unknown backend {backend!r}; valid: {', '.join(backends.BACKENDS)}")
    choice = setup_mod.parse(setup)
    try:
        eps = float(eps)
    except (TypeError, ValueError):
        raise ValueError(f"eps: must be a number >= 0, got {eps!r}") from None
    if not np.isfinite(eps) or eps < 0:
        raise ValueError(f"eps: must be finite and >= 0, got {eps}")
    shininess = inputs.check_specular(view, shininess)
    if shininess is not None:        # the format's exponent, as a scalar of the format (both backends)
        shininess = fmt.np_dtype.type(inputs.exponent_in_format(shininess, fmt))
    batch = inputs.prepare(na, nb, light, k, view, fmt, check_values)
    cfg = Config(m.name, fallback, choice.label, fmt.name, backend, batch.steps,
                 view is not None, bool(normalize), eps > 0, np.ndim(batch.k) > 0,
                 backend == "jax" and native_mod.wanted())
    return cfg, batch, eps, shininess, fmt


def pipeline(method, na, nb, light, k, *, dtype="float32", backend="jax", setup="acos", eps=0.0,
             fallback="constant", view=None, shininess=None, normalize=True, native=None):
    """The computation behind ``shade``, compiled, with its arguments prepared: for timing.

    Returns ``(run, args)``: ``run(*args)`` gives the raw (channels (C, S, steps+1),
    flags (2, S): opposite normals, fallback taken) in the backend's arrays - for jax, device arrays that may
    still be computing (``jax.block_until_ready``). What ``shade`` adds around it
    (checking and rounding the inputs, the checks compiled beside the values,
    ``accuracy.checked``, the copy to the host) is not in ``run``. Arguments as for ``shade``; ``native`` (jax) True or False runs the
    recurrences as native kernels or as XLA loops whatever ``ACCURACY_NATIVE`` says (the
    values are the same; the bench times both).
    """
    cfg, batch, eps, shininess, fmt = _configure(
        method, na, nb, light, k, dtype=dtype, backend=backend, setup=setup, eps=eps,
        fallback=fallback, view=view, shininess=shininess, normalize=normalize)
    if native is not None:
        cfg = dataclasses.replace(cfg, native=bool(native) and cfg.backend == "jax")
    arrays = _arguments(cfg, batch, fmt)
    if cfg.backend == "numpy":
        def run(*a):
            with np.errstate(all="ignore"):
                return compute(cfg, *a, eps, shininess)
        return run, arrays
    import jax.numpy as jnp

    fn = _jitted(cfg)
    with backends.precision_scope(fmt):
        dev = tuple(None if a is None else jnp.asarray(a) for a in arrays)

    def run(*a):
        with backends.precision_scope(fmt):
            return fn(*a, eps, shininess)
    return run, dev


def shade_terms(method, na, nb, light, k, *, dtype="float32", backend="jax", setup="acos",
                eps=0.0, fallback="constant", view=None, shininess=None, normalize=True,
                light_method=None) -> Terms:
    """Diffuse and (with ``view``) Blinn specular intensities from the same Z.

    Arrays of shape (..., 3) broadcast; each result has shape (..., k+1), n = 0 at ``na``
    and n = k at ``nb``, in the studied ``dtype``. ``k`` may also be an integer array
    (one per scanline): the results then have max(k)+1 samples and are zero past each
    scanline's own k. See ``shade`` for the arguments.
    """
    from .point_light.geometry import PointLight
    if isinstance(light, PointLight) or light_method is not None:
        from . import point_light      # a point light (accuracy.point_light): L varies per pixel
        return point_light.shade_terms(method, na, nb, light, k, light_method=light_method or "per-pixel",
                                       dtype=dtype, backend=backend, setup=setup, eps=eps, fallback=fallback,
                                       view=view, shininess=shininess, normalize=normalize)
    kw = dict(dtype=dtype, backend=backend, setup=setup, eps=eps, fallback=fallback, view=view,
              shininess=shininess, normalize=normalize)
    # jax: the value checks in the compiled program (``checked``); the host's where they fail
    cfg, batch, eps, shininess, fmt = _configure(method, na, nb, light, k, **kw, check_values=backend != "jax")
    done = None
    if cfg.backend == "jax":
        done = checked.run(cfg, batch, eps, shininess, fmt, method,
                           prefilter(cfg.method, fmt, backend, cfg.setup, eps, batch.steps))
    if done is None:
        cfg, batch, eps, shininess, fmt = _configure(method, na, nb, light, k, **kw)
        done = _checked_on_host(cfg, batch, eps, shininess, fmt, method), None
    out, suspects = done
    _warn_if_unusable(cfg.method, batch, fmt, backend, cfg.setup, eps, rows=suspects)
    shape = batch.shape + (batch.steps + 1,)
    diffuse = out[0].reshape(shape)
    specular = out[1].reshape(shape) if view is not None else None
    return Terms(diffuse, specular)


def fallback_taken(method, na, nb, light, k, *, dtype="float32", backend="jax", setup="acos",
                   eps=0.0, fallback="constant", view=None, shininess=None,
                   normalize=True) -> np.ndarray:
    """Which scanlines ``shade`` with the same arguments sent to its fallback: bool, batch shape.

    The test is theta < eps on the *computed* theta, which differs between arithmetics
    (jax's fused multiply-adds, numpy's per-operation rounding) and from the exact angle:
    near eps the method and an exact evaluation can take different branches.
    ``accuracy.truth.shade(..., backend=...)`` follows this mask. The flags come from the
    same compiled program as the values (``_jitted``; tests/test_truth_follows.py checks
    the mask against the values taken).
    """
    cfg, batch, eps, shininess, fmt = _configure(
        method, na, nb, light, k, dtype=dtype, backend=backend, setup=setup, eps=eps,
        fallback=fallback, view=view, shininess=shininess, normalize=normalize)
    if not cfg.use_fallback:
        return np.zeros(batch.shape, bool)
    _, flags = _run(cfg, batch, eps, shininess, fmt, flags_only=True)
    return flags[1].reshape(batch.shape)


def shade(method, na, nb, light, k, *, dtype="float32", backend="jax", setup="acos", eps=0.0,
          fallback="constant", view=None, shininess=None, normalize=True, light_method=None) -> np.ndarray:
    """Shade scanlines by ``method``: intensities of shape (..., k+1) in ``dtype``.

    method     a name in ``accuracy.METHODS``
    na, nb     edge normals (..., 3); light (and view) directions (..., 3); all broadcast
    k          steps per scanline (integer >= 1): samples n = 0..k, t = n/k
    dtype      float16 | bfloat16 | float32 | float64: the studied format
    backend    jax (jit, fused multiply-adds) | numpy (every operation rounded)
    setup      acos | atan2 | maclaurin:N  (``accuracy.setup.SETUPS``)
    eps        scanlines with computed theta < eps take ``fallback``
    fallback   constant (the paper's Z = (1, 0)) | gouraud | phong
    view, shininess   if given, return the Blinn specular term max(0, H.N)^shininess
                      computed from the same Z instead of the diffuse one
    normalize  normalize the inputs in ``dtype`` (the paper's requirement); False takes
               them as given

    light_method      with ``light`` an ``accuracy.PointLight`` (a light position over the
                      span's surface points): how each pixel's light direction is found,
                      ``accuracy.LIGHT_METHODS`` (default per-pixel; ``accuracy.point_light``)

    Diffuse values are not clamped at 0 (paper/math.md sec. 1).
    """
    terms = shade_terms(method, na, nb, light, k, dtype=dtype, backend=backend, setup=setup, eps=eps,
                        fallback=fallback, view=view, shininess=shininess, normalize=normalize,
                        light_method=light_method)
    return terms.specular if view is not None else terms.diffuse


def normals(method, na, nb, k, *, dtype="float32", backend="jax", setup="acos", eps=0.0,
            fallback="constant", normalize=True) -> np.ndarray:
    """The interpolated normals N(n), shape (..., k+1, 3), in ``dtype``.

    For the slerp family this is the paper's eq. (24), N(n) = Re(Z_n) Na + Im(Z_n) Nt,
    evaluated in the format; for Phong, N(t)/|N(t)|. Shading is linear in the light, so
    component j is exactly the intensity under the light e_j (e_j . Na = Na_j with no
    rounding): one mechanism for intensities and normals.
    """
    m = methods.resolve(method)
    if m.interpolates == "intensity":
        raise ValueError(f"method: {method!r} interpolates intensities and has no normal")
    axes = np.eye(3)
    batch = np.broadcast_shapes(np.shape(na)[:-1], np.shape(nb)[:-1])
    comps = [shade(method, na, nb, np.broadcast_to(e, batch + (3,)), k, dtype=dtype, backend=backend,
                   setup=setup, eps=eps, fallback=fallback, normalize=normalize) for e in axes]
    return np.stack(comps, axis=-1)
