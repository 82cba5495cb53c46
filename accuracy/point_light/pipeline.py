"""``shade`` under a point light: the pipeline of ``accuracy.shading`` with L varying per pixel.

For a batch of scanlines, all in the studied format:

1. check and round the normals to the format (``accuracy.inputs``), the light's positions
   and depths (``geometry.prepare``: a light on or too close to the span is refused);
2. normalize Na, Nb in the format (after an exact power-of-two scaling), the geometry and
   angle setup of the normals (``accuracy.setup``), exactly as for a directional light;
3. the light method's kernel (``accuracy.point_light.kernels``) with the normal method's.

Diffuse values are not clamped (paper/math.md sec. 1.4): a pixel whose light lies behind
its surface (N . L < 0) gets its negative N . L, as a directional light behind the
surface does; images clamp. Nothing comes back as NaN: a non-finite value raises,
naming the scanline.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from .. import backends, inputs
from .. import native as native_mod
from .. import setup as setup_mod
from ..dtypes import resolve as resolve_dtype
from ..ops import ArrayOps
from ..shading import Terms, normalize as _normalize
from . import geometry, kernels, methods


@dataclass(frozen=True)
class Config:
    """Everything static about a point-light computation: it keys the jit cache."""
    method: str
    light_method: str
    setup: str
    dtype: str
    backend: str
    steps: int
    normalize: bool
    perspective: bool
    native: bool = False
    specular: bool = False          # with a view direction: the Blinn term too


def fields(cfg: Config, na, nb, p, xa, xb, za, zb, k, *, bk, ops, flags):
    """The prepared scanlines a light kernel takes (``kernels``), in ``bk``'s arithmetic;
    opposite pairs (normals, or the light's end directions) are appended to ``flags``."""
    fmt = resolve_dtype(cfg.dtype)
    xp = bk.xp
    choice = setup_mod.parse(cfg.setup)
    ratio = lambda a, b: bk.rounded_ratio(a, b, fmt)          # noqa: E731
    unit = (lambda v: _normalize(v, xp))
    if cfg.normalize:
        na, nb = unit(na), unit(nb)
    kf = xp.asarray(k)

    def pair(a, b):
        g = setup_mod.geometry(a, b, ops)
        flags.append((g.s == 0) & (g.c < 0))
        return g.nt, choice.angles(g, kf, ops, ratio)

    geo = setup_mod.geometry(na, nb, ops)
    flags.append((geo.s == 0) & (geo.c < 0))
    ang = choice.angles(geo, kf, ops, ratio)
    newton = getattr(ops, "newton_rsqrt", kernels.newton_rsqrt)
    return dict(na=na, nb=nb, nt=geo.nt, angles=ang, k=kf, p=p, xa=xa, xb=xb, za=za, zb=zb,
                unit=unit, pair=pair, newton=newton)


def compute(cfg: Config, na, nb, p, xa, xb, za, zb, k, view=None, shininess=None, *, bk=None, ops=None):
    """The whole pipeline in one backend: (values (S, steps + 1), flags (F, S)); flags[0]
    marks opposite normals, any further row opposite end directions of the light. With
    ``cfg.specular`` (a unit-able ``view`` (S, 3) and ``shininess``) the values are (2, S,
    steps + 1): the diffuse term and max(0, N . H)^shininess, H formed as the light method
    forms it (``kernels.specular``).

    ``bk`` and ``ops`` replace the backend and arithmetic ``cfg`` names: the rounding-error
    analysis (``accuracy.analysis.point_light``) runs this same code on balls."""
    bk = backends.resolve(cfg.backend, native=cfg.native) if bk is None else bk
    fmt = resolve_dtype(cfg.dtype)
    flags = []
    ops = ArrayOps(bk.xp) if ops is None else ops
    f = fields(cfg, na, nb, p, xa, xb, za, zb, k, bk=bk, ops=ops, flags=flags)
    m = methods.resolve_normal(cfg.method)
    lm, kernel = methods.resolve(cfg.light_method)
    out = kernel(m, f, cfg.steps, bk=bk, fmt=fmt)
    if cfg.specular:
        xp = bk.xp
        f["view"] = f["unit"](view) if cfg.normalize else view
        nh = kernels.specular(lm, kernel)(m, f, cfg.steps, bk=bk, fmt=fmt)
        out = xp.stack([out, xp.maximum(nh, 0.0) ** shininess])
    return out, bk.xp.stack(flags)


@functools.lru_cache(maxsize=256)
def _jitted(cfg: Config):
    import jax

    return jax.jit(lambda *a: compute(cfg, *a))


@dataclass(frozen=True)
class Prepared(inputs.BatchShape):
    shape: tuple
    na: np.ndarray
    nb: np.ndarray
    light: geometry.Positions
    k: int | np.ndarray


def prepare(na, nb, light, k, fmt) -> Prepared:
    """Check, broadcast, round and flatten the normals and the light (``geometry.prepare``)."""
    if not isinstance(light, geometry.PointLight):
        raise ValueError(f"light: expected an accuracy.PointLight, got {type(light).__name__}")
    k = inputs.check_k(k)
    arrs = {"na": inputs.as_vectors("na", na), "nb": inputs.as_vectors("nb", nb)}
    shapes = [a.shape[:-1] for a in arrs.values()] + [light.shape] + ([k.shape] if np.ndim(k) else [])
    try:
        batch = np.broadcast_shapes(*shapes)
    except ValueError:
        raise ValueError(f"na, nb, light, k: shapes do not broadcast: na{arrs['na'].shape}, "
                         f"nb{arrs['nb'].shape}, light{light.shape}" + (f", k{k.shape}" if np.ndim(k) else "")) from None
    flat = {n: inputs.round_to(n, np.broadcast_to(a, batch + (3,)), fmt).reshape(-1, 3) for n, a in arrs.items()}
    if np.ndim(k):
        k = np.broadcast_to(k, batch).reshape(-1)
    return Prepared(batch, flat["na"], flat["nb"], geometry.prepare(light, batch, fmt), k)


def _check_options(view, shininess, eps, fallback, fmt=None):
    """The options a point light takes: view and shininess together (the Blinn term), no
    small-angle fallback. Returns shininess as a float (or None): with ``fmt``, the exponent as
    the format holds it (``inputs.exponent_in_format``, rounded once, as for a directional
    light), the one the pipeline raises to and the truth takes."""
    shininess = inputs.check_specular(view, shininess)
    if float(eps) != 0.0:
        raise ValueError(f"eps: a point light takes no small-angle fallback (got eps = {eps}); at "
                         "theta = 0 the tangent is 0 and the methods are exact without one")
    if shininess is not None and fmt is not None:
        shininess = inputs.exponent_in_format(shininess, fmt)
    return shininess


def prepare_view(view, b: Prepared, fmt, normalize: bool):
    """The view direction (..., 3) checked (NaN, infinite, zero: by name), broadcast to the
    batch, rounded to the format and flattened (S, 3), scaled as the normals are."""
    v = inputs.as_vectors("view", view)
    try:
        v = np.broadcast_to(v, b.shape + (3,))
    except ValueError:
        raise ValueError(f"view: shape {v.shape[:-1]} does not broadcast to the batch {b.shape}") from None
    v = inputs.round_to("view", v, fmt).reshape(-1, 3)
    return inputs.scale_pow2(v, fmt) if normalize else v


def _configure(method, na, nb, light, k, light_method, dtype, backend, setup, normalize):
    """(Config, Prepared, format, normal Method, the compiled program's arguments): the checks,
    rounding and scaling ``shade_terms`` and ``pipeline`` share."""
    lm, m = methods.check_pair(light_method, method)
    fmt = resolve_dtype(dtype)
    if backend not in backends.BACKENDS:
        raise ValueError(f"backend: unknown backend {backend!r}; valid: {', '.join(backends.BACKENDS)}")
    setup_mod.parse(setup)
    b = prepare(na, nb, light, k, fmt)
    cfg = Config(m.name, light_method, setup_mod.parse(setup).label, fmt.name, backend, b.steps,
                 bool(normalize), b.light.za is not None, backend == "jax" and native_mod.wanted())
    na_, nb_ = ((inputs.scale_pow2(v, fmt) for v in (b.na, b.nb)) if normalize else (b.na, b.nb))
    kk = np.full(b.size, b.k, np.int64) if np.ndim(b.k) == 0 else b.k
    return cfg, b, fmt, m, (na_, nb_, *b.light, kk)


def pipeline(method, na, nb, light, k, *, light_method="per-pixel", dtype="float32", backend="jax",
             setup="acos", normalize=True, native=None):
    """The computation behind ``shade`` under a point light, compiled, its arguments prepared:
    for timing (as ``accuracy.shading.pipeline`` for a directional light).

    Returns ``(run, args)``: ``run(*args)`` gives the raw (values (S, steps + 1), flags
    (F, S): opposite normals, opposite end directions of the light), for jax device arrays
    that may still be computing (``jax.block_until_ready``). What ``shade`` adds around it
    (checking, rounding and scaling the inputs, ``prepare``; reading the flags, the
    per-scanline-k mask, the non-finite check and the copy to the host) is not in ``run``;
    the values are ``shade``'s, bitwise. ``native`` (jax) True or False runs the normal
    method's recurrence as a native kernel or an XLA loop whatever ``ACCURACY_NATIVE`` says.
    """
    cfg, _, fmt, _, args = _configure(method, na, nb, light, k, light_method, dtype, backend, setup, normalize)
    if native is not None:
        cfg = replace(cfg, native=bool(native) and cfg.backend == "jax")
    if cfg.backend == "numpy":
        def run(*a):
            with np.errstate(all="ignore"):
                return compute(cfg, *a)
        return run, args
    import jax.numpy as jnp

    fn = _jitted(cfg)
    with backends.precision_scope(fmt):
        dev = tuple(None if a is None else jnp.asarray(a) for a in args)

    def run(*a):
        with backends.precision_scope(fmt):
            return fn(*a)
    return run, dev


def shade_terms(method, na, nb, light, k, *, light_method="per-pixel", dtype="float32", backend="jax",
                setup="acos", eps=0.0, fallback="constant", view=None, shininess=None,
                normalize=True) -> Terms:
    """Intensities (..., k + 1) under a point light ``light`` (``accuracy.PointLight``).

    method        the normal method (``accuracy.METHODS``); combined with ``light_method``
                  (``accuracy.point_light.LIGHT_METHODS``: per-pixel, incremental,
                  incremental-newton, lerp-L, slerp-L, two-rotations, kuijk-blake[:N])
    na, nb, k, dtype, backend, setup, normalize   as for a directional light
    view, shininess   the Blinn term max(0, N(n) . H(n))^shininess, H = (L + V)/|L + V| with
                  the viewer in direction ``view`` (..., 3; broadcasting like the normals),
                  H formed per pixel as the light method forms it (``LightMethod.half``)
    eps > 0       refused (no small-angle fallback under a point light)

    Returns ``Terms(diffuse, specular)`` (specular None without ``view``).
    """
    shininess = _check_options(view, shininess, eps, fallback, resolve_dtype(dtype))
    cfg, b, fmt, m, args = _configure(method, na, nb, light, k, light_method, dtype, backend, setup, normalize)
    if methods.resolve(cfg.light_method)[0].newton:
        ratio = kernels.newton_ratio(b.light, b.k)
        bad = ~(ratio < kernels.NEWTON_RATIO)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"light: {cfg.light_method} cannot track 1/|P - X| at {inputs.where_in_batch(i, b.shape)}: "
                             f"|P - X|^2 (homogeneous) grows by {ratio[i]:.3g}x between neighbouring pixels, and "
                             f"Newton's step from the previous pixel's 1/sqrt stays positive only below "
                             f"{kernels.NEWTON_RATIO:g}x (paper/math.md sec. 6.3)" + _depth_note(b.light, i, fmt, newton=True)
                             + "; use more pixels (k), incremental, or per-pixel")
    if view is not None:
        cfg = replace(cfg, specular=True)
        # the exponent as a scalar of the format, on both backends (``accuracy.shade`` does the same)
        args = args + (prepare_view(view, b, fmt, bool(normalize)), fmt.np_dtype.type(shininess))
    if backend == "numpy":
        with np.errstate(all="ignore"):
            out, flags = compute(cfg, *args)
    else:
        with backends.precision_scope(fmt):
            out, flags = _jitted(cfg)(*args)
    out, flags = np.asarray(out), np.asarray(flags)
    spec = None
    if cfg.specular:
        out, spec = out[0], out[1]
    # after every check of the light and the view: exactly opposite normals (as the truth
    # decides them) and those the format made exact negatives
    inputs.check_opposite(b.na, b.nb, fmt, b.shape, computed=flags[0], backend=backend)
    if len(flags) > 1 and flags[1:].any():
        i = int(np.flatnonzero(flags[1:].any(axis=0))[0])
        raise ValueError(f"light.position: the light's directions from the span's ends are opposite at "
                         f"{inputs.where_in_batch(i, b.shape)} (in {fmt.name}): the light is on the span's line "
                         "between its ends, too close to interpolate L")
    if np.ndim(b.k):
        keep = np.arange(b.steps + 1) <= b.k[:, None]
        out = np.where(keep, out, 0).astype(out.dtype)
        spec = None if spec is None else np.where(keep, spec, 0).astype(spec.dtype)
    bad = ~np.isfinite(out).all(axis=-1)
    if spec is not None and not bad.any() and not np.isfinite(spec).all():
        i = int(np.flatnonzero(~np.isfinite(spec).all(axis=-1))[0])
        raise ValueError(f"view: the specular term of {m.name} with {light_method} in {fmt.name} ({backend}) is not "
                         f"finite at {inputs.where_in_batch(i, b.shape)}: the view is opposite to the light's "
                         "direction at a pixel there (the half vector L + V vanishes) or the term overflows")
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{m.name} with {light_method} in {fmt.name} ({backend}) gave a non-finite value at "
                         f"{inputs.where_in_batch(i, b.shape)}; inputs: na={b.na[i]}, nb={b.nb[i]}, "
                         f"light.position={b.light.p[i]}, xa={b.light.xa[i]}, xb={b.light.xb[i]} (scaled)"
                         + _depth_note(b.light, i, fmt))
    shape = b.shape + (b.steps + 1,)
    return Terms(out.reshape(shape), None if spec is None else spec.reshape(shape))


def _depth_note(light, i, fmt, newton=False) -> str:
    """Under perspective, the scanline's depth ratio and, where it is far from 1, its part in a
    non-finite value: F = F0 + s F1 with F0 = zb E (paper/math.md sec. 6.3) grows with zb / za
    and cancels, so |F|^2 overflows or loses its digits in a narrow format."""
    if light.za is None:
        return ""
    za, zb = (np.broadcast_to(np.asarray(z, np.float64), np.shape(light.p)[:-1]).reshape(-1)[i]
              for z in (light.za, light.zb))
    r = float(zb / za)
    note = f"; depths za={za:.6g}, zb={zb:.6g} (scaled; zb/za = {r:.3g})"
    if newton:
        return note
    if max(r, 1 / r) > 10:
        note += (f": a strong perspective, whose F0 + s F1 cancels and |F|^2 leaves {fmt.name}'s range or digits "
                 "(paper/math.md sec. 6.3); bring zb/za nearer 1 (split the span) or use a wider format")
    return note


def shade(method, na, nb, light, k, **kw) -> np.ndarray:
    """The diffuse intensities of ``shade_terms`` (same arguments); with ``view`` and
    ``shininess`` the specular term, as ``accuracy.shade``."""
    t = shade_terms(method, na, nb, light, k, **kw)
    return t.specular if kw.get("view") is not None else t.diffuse
