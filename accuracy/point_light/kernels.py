"""The point-light methods' kernels: how each pixel gets N(n) . L(n).

Every kernel is ``kernel(m, f, steps, *, bk, fmt) -> (S, steps + 1)``: ``m`` the normal
method (``accuracy.METHODS``), ``f`` the prepared scanlines (``accuracy.point_light.pipeline``:
unit normals ``na``, ``nb``, tangent ``nt`` and the setup's ``angles``, ``k``, the scaled
positions ``p``, ``xa``, ``xb``, depths ``za``, ``zb`` or None, and the backend's ``unit``
(normalize), ``pair`` (geometry and setup of another pair of unit vectors) and ``newton``
(one Newton step for 1/sqrt, ``newton_rsqrt``)). Written
against ``bk.xp`` only, so the same code runs rounded (numpy), compiled (jax) and exact
(mpmath object arrays, ``accuracy.truth.mp_backend``): the last is each method's own model
in exact arithmetic (``accuracy.point_light.truth.model``).

The specular term (Blinn: S(n) = max(0, N(n) . H(n))^shininess, H = (L + V) / |L + V| for a
viewer in direction V, ``f["view"]``) varies per pixel as L does; each light method forms
H(n) its own way (``LightMethod.half``, ``specular``): per-pixel normalizes L(n) + V at
every pixel; the incremental methods take N.H = (N.L + N.V) / sqrt(2 + 2 L.V) with N.V from
the rotation and L.V = (V.F(s)) / |F(s)| by the same forward differences; the methods that
interpolate L interpolate H the same way between its end values H(0), H(1).

The normal methods' own kernels give the interpolated vectors, through the fields they
take (``accuracy.shading.FIELDS``): a kernel is linear in its per-channel weights
(wa, wt, wb, w), so the channels w = e_j give N(n)'s components (``accuracy.shading.normals``)
and (wa, wt) = (1, 0), (0, 1) give Re Z_n, Im Z_n. Derivations: paper/math.md sec. 6.3.
"""

from __future__ import annotations

import numpy as np

from ..methods import _table
from ..methods import angular as _angular
from ..methods._common import sample_ratio
from ..ops import dot3
from ..shading import run_method
from .geometry import surface_parameter

GREAT_CIRCLE = frozenset(("wa", "wt", "k", "theta", "phi", "cos_phi", "sin_phi", "sin_half_phi"))


def great_circle(m) -> bool:
    """Whether ``m``'s kernel sees a scanline only through (Ia, It) and the angles: it then
    interpolates along the great circle, I(n) = Ia Re Z_n + It Im Z_n for its own Z_n."""
    return m.interpolates != "intensity" and set(m.inputs) <= GREAT_CIRCLE


def _fields(f, wa, wt, wb, w, na=None, nb=None, nt=None, angles=None):
    ang = f["angles"] if angles is None else angles
    return dict(wa=wa, wt=wt, wb=wb, w=w, na=f["na"] if na is None else na,
                nb=f["nb"] if nb is None else nb, k=f["k"], **ang._asdict())


def _axes(like, xp):
    """The lights e_0, e_1, e_2 as channels (3, S, 3), in like's arithmetic."""
    zero = like[:, 0] * 0.0
    one = zero + 1.0
    return xp.stack([xp.stack([one if i == j else zero for i in range(3)], axis=-1) for j in range(3)])


def components(m, f, steps, bk, fmt, na=None, nb=None, nt=None, angles=None):
    """The vector ``m`` interpolates from na to nb (default the normals), componentwise:
    (3, S, steps + 1), component j the kernel under the light e_j (wa = na_j exactly)."""
    xp = bk.xp
    na = f["na"] if na is None else na
    nb = f["nb"] if nb is None else nb
    nt = f["nt"] if nt is None else nt
    w = _axes(na, xp)
    cols = [xp.stack([v[:, j] for j in range(3)]) for v in (na, nt, nb)]
    return run_method(m, _fields(f, cols[0], cols[1], cols[2], w, na, nb, nt, angles), steps, bk, fmt, None)


def rotation(m, f, steps, bk, fmt):
    """(Re Z_n, Im Z_n) of a great-circle method: its kernel with (wa, wt) = (1, 0), (0, 1)."""
    xp = bk.xp
    zero = f["angles"].phi * 0.0
    one = zero + 1.0
    wa, wt = xp.stack([one, zero]), xp.stack([zero, one])
    return run_method(m, _fields(f, wa, wt, wa, None), steps, bk, fmt, None)


def parameter(f, steps, bk, fmt):
    """Per pixel the surface parameter t(s), s = n / k rounded once (clamped to 1 past k)."""
    s = bk.xp.minimum(sample_ratio(f["k"], steps, bk, fmt), 1.0)
    if f["za"] is None:
        return s
    return surface_parameter(s, f["za"][:, None], f["zb"][:, None])


def _dot_rows(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def pixel_lights(f, steps, bk, fmt):
    """L(n) per pixel, componentwise [(S, steps + 1)] * 3: X = Xa + t (Xb - Xa), v = P - X,
    L = v / |v| (one sqrt, one division, three products)."""
    t = parameter(f, steps, bk, fmt)
    p, xa, d = f["p"], f["xa"], f["xb"] - f["xa"]
    v = [p[:, j, None] - (xa[:, j, None] + t * d[:, j, None]) for j in range(3)]
    inv = 1.0 / bk.xp.sqrt(_dot_rows(v, v))
    return [c * inv for c in v]


def per_pixel(m, f, steps, *, bk, fmt):
    """N(n) by the normal method, L(n) per pixel (``pixel_lights``), I = N . L: what a GPU
    does per fragment."""
    return _dot_rows(components(m, f, steps, bk, fmt), pixel_lights(f, steps, bk, fmt))


def per_pixel_half(m, f, steps, *, bk, fmt):
    """N(n) . H(n) with H = (L + V) / |L + V| normalized at every pixel (one more sqrt and
    division, three additions): the GPU's Blinn half vector."""
    v = f["view"]
    h = [c + v[:, j, None] for j, c in enumerate(pixel_lights(f, steps, bk, fmt))]
    inv = 1.0 / bk.xp.sqrt(_dot_rows(h, h))
    return _dot_rows(components(m, f, steps, bk, fmt), [c * inv for c in h])


def _homogeneous(f):
    """F(s) = F0 + s F1 with P - X(t(s)) = F(s) / w(s), w(s) = (1 - s) zb + s za > 0:
    F0 = zb E, F1 = (za - zb) E - za D (E = P - Xa, D = Xb - Xa); affine: F0 = E, F1 = -D."""
    e, d = f["p"] - f["xa"], f["xb"] - f["xa"]
    if f["za"] is None:
        return e, 0.0 - d
    za, zb = f["za"][:, None], f["zb"][:, None]
    return zb * e, (za - zb) * e - za * d


def _incremental(m, f, steps, bk, fmt, newton, half=False):
    xp = bk.xp
    if not great_circle(m):
        raise ValueError(f"method: {m.name!r} does not interpolate along the great circle; the "
                         "incremental point light needs Re Z_n, Im Z_n (a slerp-family method)")
    f0, f1 = _homogeneous(f)
    na, nt = f["na"], f["nt"]
    a0, a1 = dot3(na, f0), dot3(na, f1)          # N.F = Re Z (a0 + s a1) + Im Z (b0 + s b1)
    b0, b1 = dot3(nt, f0), dot3(nt, f1)
    q0, q1, q2 = dot3(f0, f0), 2.0 * dot3(f0, f1), dot3(f1, f1)      # |F(s)|^2
    h = bk.rounded_ratio(1, f["k"], fmt)
    h2 = h * h
    da, db = a1 * h, b1 * h                       # first differences in n
    dq0, ddq = q1 * h + q2 * h2, 2.0 * q2 * h2    # Q's first difference at n = 0, its second
    y0 = 1.0 / xp.sqrt(q0)

    # with the half vector, one more linear carry: V.F(s) = c0 + s c1 (L.V = (V.F) y)
    v = f["view"] if half else None
    extra = (dot3(v, f0),) if half else ()
    dc = dot3(v, f1) * h if half else None

    def step(carry):
        a, b, q, dq, y = carry[:5]
        a, b, q, dq = a + da, b + db, q + dq, dq + ddq
        y = f["newton"](y, q) if newton else 1.0 / xp.sqrt(q)
        more = (carry[5] + dc,) if half else ()
        return (a, b, q, dq, y) + more, xp.stack([a, b, y, *more])

    rest = bk.recur(step, (a0, b0, q0, dq0, y0) + extra, steps)          # (steps, 3 or 4, S)
    w = xp.moveaxis(xp.concatenate([xp.stack([a0, b0, y0, *extra])[None], rest], axis=0), 0, -1)
    z = rotation(m, f, steps, bk, fmt)
    diffuse = (z[0] * w[0] + z[1] * w[1]) * w[2]
    if not half:
        return diffuse
    # N.H = (N.L + N.V) / sqrt(2 + 2 L.V), N.V = Re Z_n (Na.V) + Im Z_n (Nt.V)
    nv = z[0] * dot3(f["na"], v)[:, None] + z[1] * dot3(f["nt"], v)[:, None]
    return (diffuse + nv) / xp.sqrt(2.0 + 2.0 * (w[3] * w[2]))


def incremental(m, f, steps, *, bk, fmt):
    """N(n).(P - X) from the recurrence's Z_n and linear weights, |P - X|^2 a quadratic in n:
    everything by forward differences, then one reciprocal square root a pixel:

        I(n) = [Re Z_n (a0 + n da) + Im Z_n (b0 + n db)] / sqrt(Q(n)),
        Q(n) = |F0 + s F1|^2 = q0 + q1 s + q2 s^2,  s = n / k,  by Q <- Q + dQ, dQ <- dQ + 2 q2 / k^2

    (homogeneous form, ``_homogeneous``: exact for perspective too, since w(s) > 0 cancels)."""
    return _incremental(m, f, steps, bk, fmt, newton=False)


def newton_rsqrt(y, q):
    """One Newton step for 1/sqrt(q) from y: y (3 - q y^2) / 2, evaluated as
    y (1.5 - (q / 2) y^2). The array arithmetics' step (the rounding-error analysis replaces
    it, through ``fields``' ``newton``, by its centred form: ``accuracy.analysis.point_light``)."""
    return y * (1.5 - (0.5 * q) * (y * y))


NEWTON_RATIO = 3.0     # Q(n) / Q(n-1) below this at every pixel: Newton's 1/sqrt stays positive


def newton_ratio(light, k) -> np.ndarray:
    """Per scanline, max over n of Q(n) / Q(n-1), Q(n) = |F0 + (n/k) F1|^2 (``_homogeneous``),
    in float64 from the prepared light (``geometry.Positions``) and k (scalar or per scanline).

    incremental-newton steps y <- y (3 - Q y^2) / 2 from the previous pixel's y. With
    r = Q(n) y(n-1)^2 the step gives Q(n) y(n)^2 = r (3 - r)^2 / 4 <= 1 for 0 < r < 3, so
    after the first (exact) pixel r(n) <= Q(n) / Q(n-1): where that ratio stays below 3 at
    every pixel, y stays positive and the iteration tracks 1/sqrt(Q) (its model error is
    then O((lambda / k)^2), sec. 6.3); from 3 on, y(3 - r)/2 can be <= 0 and the values
    diverge (measured: +-1e125 in float64 at zb/za = 1/100, k = 4). ``pipeline`` refuses
    such a scanline."""
    f = {name: None if v is None else np.asarray(v, np.float64) for name, v in zip(light._fields, light)}
    f0, f1 = _homogeneous(f)
    k = np.broadcast_to(np.asarray(k, np.int64), (len(f0),))
    out = np.empty(len(f0))
    for kk in np.unique(k):
        sel = k == kk
        s = np.arange(int(kk) + 1) / kk
        q = ((f0[sel, None, :] + s[None, :, None] * f1[sel, None, :]) ** 2).sum(-1)
        out[sel] = (q[:, 1:] / q[:, :-1]).max(-1)
    return out


def incremental_newton(m, f, steps, *, bk, fmt):
    """``incremental`` with no square root or division a pixel: 1/sqrt(Q(n)) by one Newton
    step from the previous pixel's, y <- y (3 - Q y^2) / 2 (y_0 = 1/sqrt(q0) once a
    scanline). Its model error: Newton's -3/2 e^2 from the relative change e ~ dQ / (2Q) of
    the seed, so about (3/8) (dQ/Q)^2 <= (3/2) (|D| / (k r))^2 (r the distance to the light)."""
    return _incremental(m, f, steps, bk, fmt, newton=True)


def _end_lights(f):
    """L(0), L(1): the unit directions to the light from the span's ends (in the backend);
    with ``f["ends"]`` set (``on_half_ends``), those directions instead."""
    if f.get("ends") is not None:
        return f["ends"]
    return f["unit"](f["p"] - f["xa"]), f["unit"](f["p"] - f["xb"])


def on_half_ends(kernel, m, f, steps, *, bk, fmt):
    """``kernel`` (a method interpolating L between its end values) on the half vector's end
    values H(0) = unit(L(0) + V), H(1) = unit(L(1) + V): N(n) . H(n) with H interpolated as
    that method interpolates L."""
    l0, l1 = _end_lights(f)
    v = f["view"]
    return kernel(m, {**f, "ends": (f["unit"](l0 + v), f["unit"](l1 + v))}, steps, bk=bk, fmt=fmt)


def specular(light_method, kernel):
    """The kernel of N(n) . H(n) for a light method (``LightMethod.half`` says how H is
    formed) whose diffuse kernel is ``kernel`` (as ``methods.resolve`` gives it)."""
    import functools

    if light_method.half == "per-pixel":
        return per_pixel_half
    if light_method.half == "incremental":
        return lambda m, f, steps, *, bk, fmt: _incremental(m, f, steps, bk, fmt, light_method.newton, half=True)
    if light_method.half == "ends":
        return functools.partial(on_half_ends, kernel)
    raise ValueError(f"light_method: {light_method.name} declares no half vector ({light_method.half!r})")


def lerp_l(m, f, steps, *, bk, fmt):
    """L(n) = nlerp(L(0), L(1), s): the end directions lerped, l = (1 - s) L(0) + s L(1), and
    normalized per pixel as a GPU normalizes, L = l (1 / sqrt(l . l)); I = N(n) . L(n).
    (In exact arithmetic the Phong kernel on the light's two ends: ``slerp-L`` with phong.)"""
    xp = bk.xp
    l0, l1 = _end_lights(f)
    s = xp.minimum(sample_ratio(f["k"], steps, bk, fmt), 1.0)
    r = 1.0 - s
    v = [r * l0[:, j, None] + s * l1[:, j, None] for j in range(3)]
    inv = 1.0 / xp.sqrt(_dot_rows(v, v))
    return _dot_rows(components(m, f, steps, bk, fmt), [c * inv for c in v])


def slerp_l(m, f, steps, *, bk, fmt):
    """L(n) slerped from L(0) to L(1) by the normal method itself (its own setup and kernel
    on the light's pair), I = N(n) . L(n). With m = phong this is ``lerp-L``."""
    l0, l1 = _end_lights(f)
    nt, ang = f["pair"](l0, l1)
    light = components(m, f, steps, bk, fmt, l0, l1, nt, ang)
    return _dot_rows(components(m, f, steps, bk, fmt), light)


def _sum_terms(m, f, steps, bk, fmt):
    """slerp-L's model as two directional terms. With N(n) = cos(nA) Na + sin(nA) Nt,
    L(n) = cos(nB) L0 + sin(nB) Lt (A, B the step angles of the normals and the light):

        I(n) = [(a + d) cos n(A-B) + (c - b) sin n(A-B) + (a - d) cos n(A+B) + (b + c) sin n(A+B)] / 2
        a = Na.L0, b = Na.Lt, c = Nt.L0, d = Nt.Lt

    Returns ((wa, wt), theta) of the (A-B) and (A+B) terms, theta = k x the step angle
    (the minus term's angle made >= 0 by flipping its sine weight)."""
    xp = bk.xp
    if not great_circle(m):
        raise ValueError(f"method: {m.name!r} does not interpolate along the great circle; the "
                         "two-term light needs a slerp-family method")
    l0, l1 = _end_lights(f)
    lt, ang_l = f["pair"](l0, l1)
    na, nt = f["na"], f["nt"]
    a, b, c, d = dot3(na, l0), dot3(na, lt), dot3(nt, l0), dot3(nt, lt)
    minus = f["angles"].theta - ang_l.theta
    half = 0.5
    wt = half * (c - b)
    wt = xp.where(minus < 0, -wt, wt)             # the sine weight's sign flipped with the angle's
    return ((half * (a + d), wt), xp.abs(minus)), \
           ((half * (a - d), half * (b + c)), f["angles"].theta + ang_l.theta)


def _angles(theta, f, bk, fmt):
    """The angle fields of a step theta / k, by the backend's cos and sin (the acos setup's tail)."""
    from ..setup import Angles

    xp = bk.xp
    phi = bk.rounded_ratio(theta, f["k"], fmt)
    return Angles(theta, phi, xp.cos(phi), xp.sin(phi), xp.sin(phi * 0.5))


def two_rotations(m, f, steps, *, bk, fmt):
    """slerp-L's model with no per-pixel vector at all: two directional recurrences of the
    normal method at the step angles A - B and A + B (``_sum_terms``), added: the cost of
    two directional scanlines, no square root or division a pixel."""
    out = None
    for (wa, wt), theta in _sum_terms(m, f, steps, bk, fmt):
        ang = _angles(theta, f, bk, fmt)
        fld = _fields(f, wa[None], wt[None], wa[None], None, angles=ang)
        term = run_method(m, fld, steps, bk, fmt, None)[0]
        out = term if out is None else out + term
    return out


def kuijk_blake(m, f, steps, *, bk, fmt, n=_angular.DEFAULT_N):
    """Angular interpolation of both vectors (after Kuijk & Blake 1989): each of slerp-L's two
    terms is R cos(x(n)), R = sqrt(wa^2 + wt^2), x(0) = -atan2(wt, wa), x <- x + phi (one
    addition a pixel), the cosine read from the N-entry table of ``angular:N`` (nearest
    entry of cos(i pi / (N - 1)) after folding x into [0, pi]: a = ||x| reflected about pi|).
    The normal method only supplies the setup (its angles)."""
    xp = bk.xp
    pi_f, s_f = _angular.constants(n, fmt)
    table = _table.cos_table(n)
    out = None
    for (wa, wt), theta in _sum_terms(m, f, steps, bk, fmt):
        phi = bk.rounded_ratio(theta, f["k"], fmt)
        r = xp.sqrt(wa * wa + wt * wt)
        x0 = 0.0 - xp.arctan2(wt, wa)

        def step(carry):
            (x,) = carry
            x = x + phi
            return (x,), x

        x = xp.concatenate([x0[None], bk.recur(step, (x0,), steps)], axis=0)     # (steps + 1, S)
        a = xp.abs(x)
        a = xp.abs(xp.where(a > pi_f, 2.0 * pi_f - a, a))
        idx = xp.floor(a * s_f + 0.5)
        term = xp.moveaxis(r[None] * _table.lookup(bk, table, idx, fmt), 0, -1)
        out = term if out is None else out + term
    return out

