"""The rounding-error analysis under a point light: per pixel, a bound on |computed - model|.

``bound(method, na, nb, light, k, light_method=...)`` (``accuracy.analysis.bound`` with an
``accuracy.PointLight`` lands here) runs the point-light pipeline's own code
(``accuracy.point_light.pipeline.compute``: normalization, the normals' geometry and angle
setup, the light's end directions and their pair, the light method's kernel with the
normal method's kernel inside, every step of its recurrences) on balls, exactly as
``accuracy.analysis.bound`` runs ``accuracy.shading.compute``: the result B(n) satisfies

    |point_light.shade(...)[n] - point_light.truth.model(...)[n]| <= B(n)

rigorously under ``accuracy.analysis.ASSUMPTIONS`` (the same rounding model; the library
functions sqrt, acos, atan2, cos, sin within their recorded errors - kuijk-blake's atan2
takes its weights anywhere in the plane, where the record covers the half plane y >= 0,
|(y, x)| >= 1/2: the bound assumes atan2's error odd in y and scale-free, as an
implementation by argument reduction is). One piece of the code is replaced by an
equivalent form that ball arithmetic can evaluate tightly: incremental-newton's step
y <- y (3 - q y^2) / 2 (``kernels.newton_rsqrt``) by its centred (mean-value) form,
``newton_rsqrt`` below; everything else is the code as it runs.

``model_error(...)`` bounds the other half, |model - exact per-pixel| (``point_light.truth``),
where the light method interpolates: derived below, rigorous in exact arithmetic, evaluated
in float64 with a relative margin; see its docstring for what each light method's is.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .. import inputs
from ..dtypes import resolve as resolve_dtype
from ..point_light import kernels, methods, pipeline
from . import ball as B
from . import radii
from .arith import BallOps, backend as ball_backend

U64 = 2.0 ** -53


class PointLightOps(BallOps):
    """``BallOps`` with the point-light kernels' Newton step in centred form."""

    def newton_rsqrt(self, y, q):
        """y' = f(y, q) = y (3 - q y^2) / 2 on balls (``kernels.newton_rsqrt``), cut to its
        centred form. The arithmetic's ball sees y twice and doubles y's radius each step;
        by the mean-value theorem over the box Y x Q of the balls,

            |f(y^, q^) - f(m_y, m_q)| <= max |f_y| r_y + max |f_q| r_q,
            f_y = (3/2)(1 - q y^2),   f_q = -y^3 / 2,

        and f_y ~ 3 e for a seed off by a relative e: the step contracts. The code's roundings
        of y (1.5 - (0.5 q)(y y)) at the computed point (Higham eq. 3.5; a fused multiply-add
        or a float32 intermediate is a case): <= gamma_2 (3/2)|y| + gamma_4 |q| |y|^3 / 2, plus
        the underflow terms (each <= tiny, scaled by at most 1 + |y| (1 + |q| + y^2)). The exact
        value likewise with the e radii and no roundings; both plus the float64 centre's own
        rounding (8 u64 of the terms' magnitudes). Where the box admits q <= 0 or y <= 0 the
        plain ball stays."""
        plain = kernels.newton_rsqrt(y, q)
        if not (isinstance(y, B.Ball) and isinstance(q, B.Ball)) or self.model.only is not None:
            return plain
        u, tiny = self.model.u, self.model.tiny
        g2, g4 = 2 * u / (1 - 2 * u), 4 * u / (1 - 4 * u)
        ym, yr, ye = y._full()
        qm, qr, qe = (np.broadcast_to(v, plain.shape) for v in q._full())
        ym, yr, ye = (np.broadcast_to(v, plain.shape) for v in (ym, yr, ye))

        def spread(ry, rq, rounded):
            y_lo, y_hi = ym - ry, ym + ry
            q_lo, q_hi = qm - rq, qm + rq
            with np.errstate(all="ignore"):
                p_lo, p_hi = q_lo * y_lo * y_lo * (1 - 4 * U64), q_hi * y_hi * y_hi * (1 + 4 * U64)
                fy = 1.5 * np.maximum(np.abs(1 - p_lo), np.abs(1 - p_hi))
                fq = 0.5 * y_hi ** 3
                out = fy * ry + fq * rq
                c64 = 8 * U64 * (1.5 * y_hi + 0.5 * q_hi * y_hi ** 3)
                out = out + c64
                if rounded:
                    out = out + g2 * 1.5 * y_hi + g4 * 0.5 * q_hi * y_hi ** 3 \
                        + 8 * tiny * (1 + y_hi * (1 + q_hi + y_hi * y_hi))
            ok = (y_lo > 0) & (q_lo > 0) & np.isfinite(out)
            return np.where(ok, radii._up(out), np.inf)

        r = np.minimum(plain.r, spread(yr, qr, True))
        e = np.minimum(plain.e, spread(ye, qe, False))
        return B.Ball(plain.m, r, e, self.model)


def bound(method, na, nb, light, k, *, light_method="per-pixel", dtype="float32", backend="jax",
          setup="acos", normalize=True):
    """Per-pixel bound on |computed - model| for ``accuracy.point_light.shade`` with these
    arguments (``model``: ``accuracy.point_light.truth.model``, the method's own model in
    exact arithmetic from the same rounded inputs): shape (..., k + 1) as ``shade``'s
    result (zero past a scanline's own k when k is an array), float64. Rigorous under
    ``accuracy.analysis.ASSUMPTIONS`` (module docstring); every light method, both backends,
    every format. The arguments are checked as ``shade`` checks them (same messages)."""
    from . import check_assumptions

    lm, m = methods.check_pair(light_method, method)
    fmt = resolve_dtype(dtype)
    if backend not in ("numpy", "jax"):
        raise ValueError(f"backend: unknown backend {backend!r}; valid: numpy, jax")
    from .. import setup as setup_mod

    label = setup_mod.parse(setup).label
    check_assumptions(backend)
    b = pipeline.prepare(na, nb, light, k, fmt)
    inputs.check_opposite(b.na, b.nb, fmt, b.shape)        # exactly opposite: no exact value to bound
    cfg = pipeline.Config(m.name, light_method, label, fmt.name, backend, b.steps, bool(normalize),
                          b.light.za is not None)
    # no affine symbols (``analysis.bound``: a directional light's analysis carries them)
    model = dataclasses.replace(B.model(fmt, backend), affine=False)
    ops, bk = PointLightOps(model), ball_backend(model)
    na_, nb_ = ((inputs.scale_pow2(v, fmt) for v in (b.na, b.nb)) if normalize else (b.na, b.nb))
    kk = np.full(b.size, b.k, np.int64) if np.ndim(b.k) == 0 else b.k
    args = [None if a is None else B.Ball.exact(np.asarray(a, np.float64), model)
            for a in (na_, nb_, *b.light)]
    with np.errstate(all="ignore"):
        out, _ = pipeline.compute(cfg, *args, kk, bk=bk, ops=ops)
    res = out.bound()
    if np.ndim(b.k):
        res = np.where(np.arange(b.steps + 1) <= b.k[:, None], res, 0.0)
    return res.reshape(b.shape + (b.steps + 1,))


# -- model error: |model - exact per-pixel| --------------------------------------------

EXACT_SETUPS = ("acos", "atan2")
SLERP_FORMS = ("slerp", "power", "two_term")   # exact slerp in exact arithmetic with an exact setup


def _homogeneous64(b):
    """F0, F1 (S, 3) of ``kernels._homogeneous`` in float64 from the prepared light."""
    p, xa, xb = (np.asarray(v, np.float64) for v in b.light[:3])
    e, d = p - xa, xb - xa
    if b.light.za is None:
        return e, -d
    za, zb = (np.asarray(v, np.float64)[:, None] for v in b.light[3:])
    return zb * e, (za - zb) * e - za * d


def _min_quadratic(f0, f1):
    """min over s in [0, 1] of |F0 + s F1|^2, float64 (S,)."""
    q0, q1, q2 = (f0 * f0).sum(-1), 2 * (f0 * f1).sum(-1), (f1 * f1).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip(np.where(q2 > 0, -q1 / (2 * q2), 0.0), 0.0, 1.0)
    g = f0 + s[:, None] * f1
    return np.minimum((g * g).sum(-1), np.minimum(q0, q0 + q1 + q2))


def _angle(a, b):
    """The angle between the rows of a and b, float64 (atan2 of |a x b| and a . b)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), (a * b).sum(-1))


def model_error(method, na, nb, light, k, *, light_method="per-pixel", dtype="float32", setup="acos"):
    """A per-pixel bound on |model - exact per-pixel| (``point_light.truth.model`` against
    ``point_light.truth.exact``) from the light method, (..., k + 1), float64: rigorous in
    exact arithmetic, evaluated in float64 on the rounded inputs with a relative margin of
    2^-40 (first order in float64's own rounding, nothing else). For normal methods whose
    model normal is exact slerp (a great-circle method with an exact setup, acos or atan2);
    phong's normal (nlerp) is exact slerp's too at the end points only, and is refused, as is
    any other normal method: its own model error would add to this.

    Derivation (paper/math.md sec. 6.3). P - X(t(s)) = F(s) / w(s), F = F0 + s F1 (the
    homogeneous form, perspective included), so the exact direction L(s) = F / |F| moves on
    the great circle through L0 = L(0) and L1 = L(1), at the angle psi(s) from L0 with

        psi'(s) = |F0 x F1| / |F(s)|^2,   psi'' = -2 |F0 x F1| (F . F1) / |F|^4,
        |psi''| <= 2 mu^2,  mu = |F1| / min_s |F(s)|      (|F0 x F1| = |F x F1| <= |F| |F1|)

    (affine: mu = |D| / r = lambda, r the distance from the light to the span). With N unit,
    |N . (L~ - L)| <= |L~ - L| <= the angle between them, so per light method:

    - per-pixel, incremental: 0 (their model is exact per-pixel shading);
    - slerp-L, two-rotations (slerp of L at the uniform angle s Psi, Psi = psi(1)): the
      linear interpolation error of psi, |psi(s) - s Psi| <= s (1 - s) max|psi''| / 2
      <= s (1 - s) mu^2: O(lambda^2), at most lambda^2 / 4 at mid-span;
    - lerp-L (nlerp: the angle chi(s) = atan2(s sin Psi, 1 - s + s cos Psi)): that plus
      |s Psi - chi(s)| (evaluated), O(Psi^3);
    - kuijk-blake:N: slerp-L's plus the table: each of its two terms R cos(x) reads the entry
      nearest x within pi / (2 (N - 1)) + 4 |1 - s_f pi / (N - 1)| + 2 |pi - pi_f| (the fold
      and the index use the format's pi_f and s_f; |x| <= 4 after the fold), so
      (R- + R+) times that, R-+ = |(a +- d, c -+ b)| / 2 (``kernels._sum_terms``);
    - incremental-newton: y_n = y*_n (1 + e_n), y*_n = 1 / sqrt(Q(n)); a seed
      y*_n (1 + eps) gives e = -(3/2) eps^2 - eps^3 / 2 in [-(3/2) eps^2 - |eps|^3 / 2, 0],
      and the seed is the previous pixel's: 1 + eps_n = (1 + e_{n-1}) sqrt(Q(n) / Q(n-1)).
      The recursion is run on intervals per pixel (E_n >= |e_n|); the intensity errs by
      |N . F / |F|| |e_n| <= E_n: about (3/2) (dQ / 2Q)^2 ~ (3/2) (lambda / k)^2.
    """
    from .. import setup as setup_mod

    lm, m = methods.check_pair(light_method, method)
    name = light_method.partition(":")[0]
    label = setup_mod.parse(setup).label
    if m.closed_form not in SLERP_FORMS or label not in EXACT_SETUPS:
        raise ValueError(f"method: the model-error bound is derived for exact slerp normals (a "
                         f"slerp-family method with setup acos or atan2); got {method!r} with {label!r}")
    fmt = resolve_dtype(dtype)
    b = pipeline.prepare(na, nb, light, k, fmt)
    ks = np.broadcast_to(np.asarray(b.k), (b.size,)).astype(np.int64)
    n = np.arange(b.steps + 1)
    s = np.minimum(n[None, :] / ks[:, None], 1.0)                   # (S, steps + 1)
    f0, f1 = _homogeneous64(b)
    margin = 1 + 2.0 ** -40
    out = np.zeros_like(s)
    if name in ("slerp-L", "two-rotations", "lerp-L", "kuijk-blake"):
        mu2 = (f1 * f1).sum(-1) / _min_quadratic(f0, f1)
        out = s * (1 - s) * mu2[:, None]
        if name == "lerp-L":
            psi = _angle(f0, f0 + f1)[:, None]
            chi = np.arctan2(s * np.sin(psi), 1 - s + s * np.cos(psi))
            out = out + np.abs(s * psi - chi) + 8 * U64 * psi
        if name == "kuijk-blake":
            from ..methods import angular as _angular

            table_n = int(light_method.partition(":")[2] or _angular.DEFAULT_N)
            pi_f, s_f = _angular.constants(table_n, fmt)
            step = math.pi / (table_n - 1)
            q = step / 2 + 4 * abs(1 - s_f * step) + 2 * abs(math.pi - pi_f)
            r_sum = _kuijk_blake_radii(b, f0, f1)
            out = out + (r_sum * q)[:, None]
    elif name == "incremental-newton":
        out = _newton_model_error(f0, f1, ks, b.steps)
    elif name not in ("per-pixel", "incremental"):
        raise ValueError(f"light_method: no model-error bound for {light_method!r}")
    out = out * margin
    out = np.where(n[None, :] <= ks[:, None], out, 0.0)
    return out.reshape(b.shape + (b.steps + 1,))


def _kuijk_blake_radii(b, f0, f1):
    """R- + R+ of ``kernels._sum_terms``, bounded: with a, b, c, d the dot products of unit
    vectors, R-+ = |(a +- d, c -+ b)| / 2; both within sqrt(2) (Cauchy-Schwarz on unit
    rows), evaluated in float64 where the normals and the light's ends give them."""
    na, nb = (np.asarray(v, np.float64) for v in (b.na, b.nb))
    na = na / np.linalg.norm(na, axis=-1, keepdims=True)
    nb = nb / np.linalg.norm(nb, axis=-1, keepdims=True)
    nt = nb - (na * nb).sum(-1, keepdims=True) * na
    nrm = np.linalg.norm(nt, axis=-1, keepdims=True)
    nt = np.where(nrm > 0, nt / np.where(nrm > 0, nrm, 1), 0.0)
    l0 = f0 / np.linalg.norm(f0, axis=-1, keepdims=True)
    g = f0 + f1
    l1 = g / np.linalg.norm(g, axis=-1, keepdims=True)
    lt = l1 - (l0 * l1).sum(-1, keepdims=True) * l0
    lt = lt / np.linalg.norm(lt, axis=-1, keepdims=True)
    a, bb, c, d = ((x * y).sum(-1) for x, y in ((na, l0), (na, lt), (nt, l0), (nt, lt)))
    r = 0.5 * (np.hypot(a + d, c - bb) + np.hypot(a - d, bb + c))
    return np.minimum(r * (1 + 2.0 ** -40) + 1e-15, 2 * math.sqrt(2))


def _newton_model_error(f0, f1, ks, steps):
    """E_n >= |e_n| of incremental-newton's exact iteration (``model_error``), (S, steps + 1)."""
    out = np.zeros((f0.shape[0], steps + 1))
    q0, q1, q2 = (f0 * f0).sum(-1), 2 * (f0 * f1).sum(-1), (f1 * f1).sum(-1)
    e = np.zeros(f0.shape[0])
    prev = q0
    for n in range(1, steps + 1):
        s = np.minimum(n / ks, 1.0)
        q = q0 + q1 * s + q2 * s * s
        rho = np.sqrt(q / prev)
        lo = (1 - e) * rho * (1 - 2.0 ** -44) - 1
        hi = rho * (1 + 2.0 ** -44) - 1
        eps = np.maximum(np.abs(lo), np.abs(hi))
        e = 1.5 * eps * eps + 0.5 * eps ** 3
        out[:, n] = e
        prev = q
    return out
