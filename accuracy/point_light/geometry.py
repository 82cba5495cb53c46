"""A point light over a scanline: its type, its checks, and where each pixel lies on the surface.

A point light at ``P`` lights the surface point X of every pixel from its own direction

    L = (P - X) / |P - X|,    X(t) = (1 - t) Xa + t Xb,   t in [0, 1]

(``Xa``, ``Xb`` the surface positions of the span's ends, paper/math.md sec. 6.3). The
renderer's pinhole camera maps X(t) to the screen non-linearly: the pixel at screen
parameter ``s = n / k`` of the span shows the surface parameter

    t(s) = (s / zb) / ((1 - s) / za + s / zb) = s za / ((1 - s) zb + s za)

with ``za``, ``zb`` the eye-space depths of the span's ends, since 1/z and t/z, not t,
are linear in screen space (hyperbolic interpolation: Heckbert & Moreton, "Interpolation
for polygon texture mapping and shading", 1991; Blinn, "Hyperbolic interpolation", IEEE
CG&A 12(4), 1992). Without depths, t = s (affine interpolation: exact for an orthographic
camera, or za = zb). ``affine_error`` gives what the affine shortcut costs: the distance
|X(t(s)) - X(s)| and the intensity it changes.

The normal is interpolated in screen space as in the directional pipeline (the paper's
recurrence steps a constant angle a pixel); only the surface position is perspective
corrected. Checks (``prepare``) raise ``ValueError`` naming the argument and the scanline.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .. import inputs
from ..dtypes import Format


@dataclass(frozen=True, eq=False)
class PointLight:
    """A point light at ``position`` over spans from ``xa`` to ``xb`` (surface positions).

    position, xa, xb   arrays (..., 3), broadcasting with each other and with the normals
    za, zb             optional eye-space depths (...) of the span's ends, both > 0: the
                       pixels are then perspective-correct (``surface_parameter``); without
                       them t = s (affine)

    Checked on construction (shapes, NaN or infinite values, depths given together and
    positive); the format-dependent checks (overflow, a light on the surface) are made by
    ``prepare`` where the batch and format are known.
    """
    position: object
    xa: object
    xb: object
    za: object = None
    zb: object = None

    def __post_init__(self):
        for name in ("position", "xa", "xb"):
            object.__setattr__(self, name, inputs.as_vectors(f"light.{name}", getattr(self, name)))
        if (self.za is None) != (self.zb is None):
            raise ValueError("light.za, light.zb: perspective needs both depths (or neither)")
        for name in ("za", "zb"):
            v = getattr(self, name)
            if v is None:
                continue
            try:
                arr = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"light.{name}: not an array of numbers ({exc})") from None
            bad = ~np.isfinite(arr) | ~(arr > 0)
            if bad.any():
                flat = int(np.flatnonzero(bad.reshape(-1))[0])
                raise ValueError(f"light.{name}: depths must be finite and > 0 (in front of the eye); "
                                 f"{inputs.where_in_batch(flat, arr.shape)} has {arr.reshape(-1)[flat]}")
            object.__setattr__(self, name, arr)

    @property
    def perspective(self) -> bool:
        return self.za is not None

    @property
    def shape(self) -> tuple:
        """The batch shape of the light's own arrays."""
        shapes = [self.position.shape[:-1], self.xa.shape[:-1], self.xb.shape[:-1]]
        if self.perspective:
            shapes += [self.za.shape, self.zb.shape]
        return np.broadcast_shapes(*shapes)


class Positions(NamedTuple):
    """A light prepared for a batch: flat (S, 3) (depths (S,) or None), in the format."""
    p: np.ndarray
    xa: np.ndarray
    xb: np.ndarray
    za: np.ndarray | None
    zb: np.ndarray | None


def closeness_limit(fmt: Format) -> float:
    """The least distance from the light to the span, as a fraction of the scanline's largest
    coordinate M (scaled into [0.5, 1)): max(16 u, 2^((emin + 4) / 2)). Closer, the computed
    P - X(t) is mostly the rounding of X(t) (a few u M) or its square underflows."""
    emin = int(np.finfo(fmt.np_dtype).minexp)
    return max(16 * fmt.unit_roundoff, 2.0 ** ((emin + 4) / 2))


def _scale_common(arrs, fmt):
    """Scale the arrays of each scanline by one power of two so that their largest
    magnitude lies in [0.5, 1): exact, and it keeps squares from over- or underflowing."""
    wide = [np.asarray(a, np.float64) for a in arrs]
    # each scanline's largest magnitude (0 for an empty batch's no scanline, or a zero row)
    big = np.max(np.stack([np.abs(a).max(axis=tuple(range(1, a.ndim)), initial=0.0) for a in wide]), axis=0)
    _, e = np.frexp(big)
    return [np.ldexp(a, -e.reshape((-1,) + (1,) * (a.ndim - 1))).astype(fmt.np_dtype) for a in wide]


def segment_distance(p, xa, xb):
    """min over t in [0, 1] of |P - X(t)|, float64 (S,)."""
    p, xa, xb = (np.asarray(v, np.float64) for v in (p, xa, xb))
    d, e = xb - xa, p - xa
    dd = (d * d).sum(-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.clip(np.where(dd > 0, (e * d).sum(-1) / dd, 0.0), 0.0, 1.0)
    r = e - t[:, None] * d
    return np.sqrt((r * r).sum(-1))


def prepare(light: PointLight, batch_shape: tuple, fmt: Format) -> Positions:
    """The light broadcast to ``batch_shape``, rounded to the format, scaled, checked.

    Positions are rounded to the format (refused where they overflow), then each
    scanline's P, Xa, Xb are scaled by a common power of two (exact; the intensity does
    not change) and its depths likewise. Refused, naming the scanline: a light on the
    span or closer to it than ``closeness_limit`` times its largest coordinate, depths
    that round to zero or overflow.
    """
    try:
        full = {n: np.broadcast_to(getattr(light, n), batch_shape + (3,)) for n in ("position", "xa", "xb")}
    except ValueError:
        raise ValueError(f"light: the point light's shape {light.shape} does not broadcast to the "
                         f"batch's {batch_shape}") from None
    size = int(np.prod(batch_shape, dtype=np.int64))
    rounded = {}
    for name, arr in full.items():
        with np.errstate(over="ignore"):
            r = arr.astype(fmt.np_dtype)
        inputs._check_finite(f"light.{name}", r, batch_shape, f" after rounding to {fmt.name} (overflow)")
        rounded[name] = r.reshape(size, 3)
    p, xa, xb = _scale_common([rounded["position"], rounded["xa"], rounded["xb"]], fmt)
    dist = segment_distance(p, xa, xb)
    big = np.max(np.abs(np.stack([p, xa, xb]).astype(np.float64)), axis=(0, 2))
    limit = closeness_limit(fmt)
    close = dist <= limit * big
    if close.any():
        i = int(np.flatnonzero(close)[0])
        what = "on the span" if dist[i] == 0 else "too close to the span to represent"
        raise ValueError(f"light.position: the light is {what} at {inputs.where_in_batch(i, batch_shape)} "
                         f"(distance {dist[i]:.3g} of the scaled span, under {limit:.3g} x its largest "
                         f"coordinate in {fmt.name}): L = (P - X)/|P - X| is undefined there")
    za = zb = None
    if light.perspective:
        zs = {}
        for name in ("za", "zb"):
            try:
                z = np.broadcast_to(getattr(light, name), batch_shape)
            except ValueError:
                raise ValueError(f"light.{name}: shape {np.shape(getattr(light, name))} does not "
                                 f"broadcast to the batch's {batch_shape}") from None
            with np.errstate(over="ignore", under="ignore"):
                zr = z.astype(fmt.np_dtype).reshape(size)
            bad = ~np.isfinite(zr.astype(np.float64)) | (zr.astype(np.float64) <= 0)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise ValueError(f"light.{name}: depth {z.reshape(-1)[i]} at "
                                 f"{inputs.where_in_batch(i, batch_shape)} overflows or rounds to 0 in {fmt.name}")
            zs[name] = zr
        za, zb = _scale_common([zs["za"], zs["zb"]], fmt)
    return Positions(p, xa, xb, za, zb)


def surface_parameter(s, za=None, zb=None, xp=np):
    """t(s) = s za / ((1 - s) zb + s za): the surface parameter of screen parameter s
    (hyperbolic interpolation); s itself without depths. Broadcasts; any array module
    (mpmath object arrays included), in the arithmetic of its arguments."""
    if za is None:
        return s
    return s * za / ((1 - s) * zb + s * za)


def positions(light: PointLight, k: int, *, ctx=None):
    """X(t(n / k)), n = 0..k, exactly (mpmath at ``ctx``'s precision, default 200 bits) on
    the light's own float64 values: an object array (..., k + 1, 3)."""
    from ..truth import context

    ctx = context(200) if ctx is None else ctx
    shape = light.shape
    p = {n: np.broadcast_to(getattr(light, n), shape + (3,)).reshape(-1, 3) for n in ("xa", "xb")}
    z = ({n: np.broadcast_to(getattr(light, n), shape).reshape(-1) for n in ("za", "zb")}
         if light.perspective else None)
    out = np.empty((p["xa"].shape[0], k + 1, 3), dtype=object)
    for i in range(out.shape[0]):
        for n in range(k + 1):
            s = ctx.mpf(n) / k
            t = s if z is None else surface_parameter(s, ctx.mpf(float(z["za"][i])), ctx.mpf(float(z["zb"][i])))
            for j in range(3):
                a, b = ctx.mpf(float(p["xa"][i, j])), ctx.mpf(float(p["xb"][i, j]))
                out[i, n, j] = (1 - t) * a + t * b
    return out.reshape(shape + (k + 1, 3))


class AffineError(NamedTuple):
    distance: np.ndarray     # |X(t(s)) - X(s)|, (..., k + 1), in the positions' units
    intensity: np.ndarray    # I_perspective - I_affine of exact per-pixel shading, (..., k + 1)


def affine_error(na, nb, light: PointLight, k: int, *, dtype="float64", prec=None) -> AffineError:
    """What interpolating the surface point affinely (t = s) instead of perspective-correctly
    costs: per pixel the distance |X(t(s)) - X(s)| and the change of the exact per-pixel
    intensity (exact slerp normal, exact L; ``accuracy.point_light.truth``), both exact
    (mpmath) on the inputs rounded to ``dtype``. Zero without depths."""
    from . import truth as pl_truth

    if not light.perspective:
        shape = np.broadcast_shapes(np.shape(na)[:-1], np.shape(nb)[:-1], light.shape)
        z = np.zeros(shape + (k + 1,))
        return AffineError(z, z.copy())
    flat = PointLight(light.position, light.xa, light.xb)
    persp = pl_truth.exact(na, nb, light, k, dtype=dtype, prec=prec)
    affine = pl_truth.exact(na, nb, flat, k, dtype=dtype, prec=prec)
    xt = positions(light, k)
    xs = positions(flat, k)
    d = np.vectorize(float, otypes=[np.float64])(
        np.sqrt(((xt - xs) ** 2).sum(axis=-1).astype(np.float64)))
    d = np.broadcast_to(d, persp.shape) if d.shape != persp.shape else d
    return AffineError(np.asarray(d), persp - affine)
