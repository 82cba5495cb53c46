"""Ground truth under a point light: two exact references from the same rounded inputs.

Both take the inputs as the method saw them: the normals and the light's positions and
depths rounded to ``dtype`` (and scaled by the same powers of two, which change no
intensity), the normals normalized exactly; both run in a private mpmath context
(``accuracy.truth.context``) at ``prec`` bits (default max(4p, 128)).

- ``model``: the method's own model in exact arithmetic - its kernel
  (``accuracy.point_light.kernels``, with the normal method's kernel inside) run on mpmath
  numbers (``accuracy.truth.mp_backend``), every operation exact to ``prec`` bits, the
  setup's exact value included (a truncated series stays part of the method). The
  computed values against it are the method's rounding error.
- ``exact``: exact per-pixel shading, written apart from every kernel: the exact slerp
  normal N(s) = cos(s theta) Na + sin(s theta) Nt (theta = acos(Na . Nb)) and the exact
  light direction L = (P - X(t(s))) / |P - X(t(s))|, I = N . L. ``model`` against it is the
  method's model error (the normal method's and the light method's together).

With ``view`` and ``shininess`` both give the Blinn term instead, max(0, N . H)^shininess:
``model`` the light method's own half vector (``kernels.specular``) exactly, ``exact`` the
exact H = (L + V) / |L + V| at every pixel (V the rounded view, normalized exactly).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import setup as setup_mod
from ..dtypes import resolve as resolve_dtype
from ..ops import ArrayOps
from ..truth import context, default_precision, mp_backend
from . import geometry, kernels, methods, pipeline


class References(NamedTuple):
    model: np.ndarray     # the method's model, exactly: its rounding error is against this
    exact: np.ndarray     # exact per-pixel shading: the model's error is against this


def _precision(fmt, prec):
    prec = default_precision(fmt) if prec is None else int(prec)
    if prec < 4 * fmt.precision:
        raise ValueError(f"prec: {prec} bits is under 4x {fmt.name}'s {fmt.precision}")
    return prec


def _obj(ctx, a):
    a = np.asarray(a, np.float64)
    return np.asarray([ctx.mpf(float(x)) for x in a.reshape(-1)], dtype=object).reshape(a.shape)


def _finish(out, b, as_mpf):
    """(S, steps+1) object -> (..., steps+1), zero past each scanline's k."""
    ks = np.broadcast_to(np.asarray(b.k), (b.size,))
    res = np.zeros((b.size, b.steps + 1), dtype=object if as_mpf else np.float64)
    for i in range(b.size):
        kk = int(ks[i]) + 1
        res[i, :kk] = out[i][:kk] if as_mpf else [float(v) for v in out[i][:kk]]
    return res.reshape(b.shape + (b.steps + 1,))


def _parallel(ctx, a, b):
    """Exactly parallel rounded vectors (their cross product is exact at >= 2p + 2 bits)."""
    return all(x == 0 for x in (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))


def model(method, na, nb, light, k, *, light_method="per-pixel", dtype="float32", setup="acos",
          normalize=True, prec=None, as_mpf=False, view=None, shininess=None) -> np.ndarray:
    """The exact value of ``accuracy.point_light.shade`` with the same arguments (float64, or
    mpf with ``as_mpf``): the light kernel itself on mpmath numbers, one scanline at a time;
    with ``view`` and ``shininess``, of its specular term."""
    lm, m = methods.check_pair(light_method, method)
    fmt = resolve_dtype(dtype)
    ctx = context(_precision(fmt, prec))
    b = pipeline.prepare(na, nb, light, k, fmt)
    shininess = pipeline._check_options(view, shininess, 0.0, "constant", fmt)
    views = None if view is None else pipeline.prepare_view(view, b, fmt, bool(normalize))
    cfg = pipeline.Config(m.name, light_method, setup_mod.parse(setup).label, fmt.name, "numpy", b.steps,
                          bool(normalize), b.light.za is not None)
    bk = mp_backend(ctx)
    ops = ArrayOps(bk.xp)
    _, kernel = methods.resolve(light_method)
    ks = np.broadcast_to(np.asarray(b.k), (b.size,))
    rows = []
    for i in range(b.size):
        a, c = _obj(ctx, b.na[i:i + 1]), _obj(ctx, b.nb[i:i + 1])
        parallel = _parallel(ctx, a[0], c[0])
        if parallel and sum(x * y for x, y in zip(a[0], c[0])) < 0:
            raise ValueError(f"na, nb: opposite normals at scanline {i} (in {fmt.name}): slerp is undefined")
        pos = [None if v is None else _obj(ctx, v[i:i + 1]) for v in b.light]
        kk = np.array([int(ks[i])])
        flags = []
        f = pipeline.fields(cfg, a, c, *pos, kk, bk=bk, ops=ops, flags=flags)
        if parallel:          # theta = 0 exactly: no tangent (an exact-but-rounded c = 1 - 2^-prec would leave noise)
            zero = f["angles"].theta * 0
            f["nt"] = f["nt"] * 0
            f["angles"] = setup_mod.parse(setup).angles(
                setup_mod.Geometry(zero + 1, zero, f["nt"], zero), kk, ops,
                lambda x, y: bk.rounded_ratio(x, y, fmt))
        with np.errstate(all="ignore"):
            if views is None:
                out = kernel(m, f, int(ks[i]), bk=bk, fmt=fmt)
            else:
                v = _obj(ctx, views[i:i + 1])
                f["view"] = f["unit"](v) if normalize else v
                nh = kernels.specular(lm, kernel)(m, f, int(ks[i]), bk=bk, fmt=fmt)
                out = np.asarray([max(x, 0) ** ctx.mpf(shininess) for x in np.asarray(nh, dtype=object).reshape(-1)],
                                 dtype=object)
        rows.append(np.asarray(out, dtype=object).reshape(-1))
    return _finish(rows, b, as_mpf)


def exact(na, nb, light, k, *, dtype="float32", normalize=True, prec=None, as_mpf=False, view=None,
          shininess=None) -> np.ndarray:
    """Exact per-pixel shading (float64, or mpf): exact slerp N(s) . exact L(t(s)), s = n / k;
    with ``view`` and ``shininess``, max(0, N(s) . H)^shininess, H = (L + V) / |L + V| exactly."""
    fmt = resolve_dtype(dtype)
    ctx = context(_precision(fmt, prec))
    b = pipeline.prepare(na, nb, light, k, fmt)
    shininess = pipeline._check_options(view, shininess, 0.0, "constant", fmt)
    views = None if view is None else pipeline.prepare_view(view, b, fmt, bool(normalize))
    ks = np.broadcast_to(np.asarray(b.k), (b.size,))
    rows = []
    for i in range(b.size):
        a, c = list(_obj(ctx, b.na[i])), list(_obj(ctx, b.nb[i]))
        parallel = _parallel(ctx, a, c)
        if normalize:
            a, c = ([x / ctx.sqrt(sum(y * y for y in v)) for x in v] for v in (a, c))
        dot = sum(x * y for x, y in zip(a, c))
        if parallel and dot < 0:
            raise ValueError(f"na, nb: opposite normals at scanline {i} (in {fmt.name}): slerp is undefined")
        dot = max(min(dot, 1), -1)
        nu = [y - dot * x for x, y in zip(a, c)]
        sn = ctx.sqrt(sum(x * x for x in nu))
        nt = [x / sn for x in nu] if sn > 0 and not parallel else [ctx.zero] * 3
        theta = ctx.zero if parallel else ctx.acos(dot)
        p, xa, xb = (list(_obj(ctx, v[i])) for v in b.light[:3])
        za, zb = (None, None) if b.light.za is None else (ctx.mpf(float(b.light.za[i])), ctx.mpf(float(b.light.zb[i])))
        kk = int(ks[i])
        if views is not None:
            w = list(_obj(ctx, views[i]))
            w = [x / ctx.sqrt(sum(y * y for y in w)) for x in w]
        row = []
        for n in range(kk + 1):
            s = ctx.mpf(n) / kk
            t = geometry.surface_parameter(s, za, zb)
            cs, sn_ = ctx.cos_sin(s * theta)
            v = [pj - ((1 - t) * aj + t * bj) for pj, aj, bj in zip(p, xa, xb)]
            r = ctx.sqrt(sum(x * x for x in v))
            if views is not None:              # the half vector of L = v / r and V
                v = [x / r + y for x, y in zip(v, w)]
                r = ctx.sqrt(sum(x * x for x in v))
            val = sum((cs * x + sn_ * y) * vj for x, y, vj in zip(a, nt, v)) / r
            row.append(val if views is None else max(val, 0) ** ctx.mpf(shininess))
        rows.append(row)
    return _finish(rows, b, as_mpf)


def references(method, na, nb, light, k, *, light_method="per-pixel", dtype="float32", setup="acos",
               normalize=True, prec=None, as_mpf=False, view=None, shininess=None) -> References:
    """Both references: ``References(model, exact)`` (of the specular term with ``view``)."""
    return References(
        model(method, na, nb, light, k, light_method=light_method, dtype=dtype, setup=setup,
              normalize=normalize, prec=prec, as_mpf=as_mpf, view=view, shininess=shininess),
        exact(na, nb, light, k, dtype=dtype, normalize=normalize, prec=prec, as_mpf=as_mpf, view=view,
              shininess=shininess))


REFERENCES = ("model", "exact")


def shade(method, na, nb, light, k, *, light_method="per-pixel", reference="model", dtype="float32",
          setup="acos", eps=0.0, fallback="constant", view=None, shininess=None, normalize=True,
          prec=None, as_mpf=False, fast=True, backend=None, fell_back=None, generic=False) -> np.ndarray:
    """``accuracy.truth.shade`` under a point light: ``reference="model"`` (default; the
    method's exact value, as for a directional light) or ``"exact"`` (per-pixel shading).
    ``fast``, ``backend``, ``fell_back``, ``generic`` are accepted for ``accuracy.truth.shade``'s
    signature and change nothing: the model is always the kernel on mpmath (the generic
    path), and with no fallback there is no branch to follow."""
    pipeline._check_options(view, shininess, eps, fallback)
    if reference == "model":
        return model(method, na, nb, light, k, light_method=light_method, dtype=dtype, setup=setup,
                     normalize=normalize, prec=prec, as_mpf=as_mpf, view=view, shininess=shininess)
    if reference == "exact":
        return exact(na, nb, light, k, dtype=dtype, normalize=normalize, prec=prec, as_mpf=as_mpf, view=view,
                     shininess=shininess)
    raise ValueError(f"reference: {reference!r}; valid: {', '.join(REFERENCES)}")
