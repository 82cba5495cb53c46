"""Point lights (issue 14): every light method against its exact model and exact per-pixel
shading (mpmath), the far-light limit, the model-error laws, perspective-correct pixels
against a pinhole camera, and bad input."""

import math

import numpy as np
import pytest

import accuracy
from accuracy import METHODS, analysis, point_light as pl, truth
from accuracy.dtypes import resolve as resolve_dtype

K = 8
NA = np.array([[0.0, 0.0, 1.0], [0.0, 0.6, 0.8], [0.36, 0.48, 0.8]])
NB = np.array([[1.0, 0.0, 0.0], [0.8, 0.0, 0.6], [-0.6, 0.0, 0.8]])
XA = np.array([[0.0, 0.0, 0.0], [0.25, -0.5, 0.125], [1.0, 2.0, 3.0]])
XB = np.array([[1.0, 0.0, 0.0], [0.75, 0.5, 0.0], [1.5, 2.25, 3.0]])
P = np.array([[0.3, 0.2, 2.0], [-1.0, 0.5, 1.5], [1.25, 1.5, 5.0]])
LIGHT = pl.PointLight(P, XA, XB)
PERSPECTIVE = pl.PointLight(P, XA, XB, za=[2.0, 1.0, 3.0], zb=[5.0, 1.5, 2.0])


def _u(dtype):
    return resolve_dtype(dtype).unit_roundoff


def _rounding_allowance(method, dtype, backend, light, k=K, na=NA, nb=NB):
    """A derived first-order allowance for a per-pixel method's rounding error, per scanline:
    the normal method's closed-form bound (``Method.bound`` at the scanline's angle) plus the
    light direction's: P - X(t) carries the roundings of t, X (two) and the difference,
    about 4 u M (M the scanline's largest coordinate, scaled to [0.5, 1) like the pipeline),
    relative 4 u M / r (r the distance to the span), then the normalization (sqrt, division,
    three products: 4 u) and the dot product (3 u): (4 M / r + 7) u + the normal's."""
    b = pl.pipeline.prepare(na, nb, light, k, resolve_dtype(dtype))
    theta = accuracy.samples.rounded_theta(b.na, b.nb, dtype)
    normal = METHODS[method].bound(dtype, k, theta, backend=backend, setup="acos")
    p, xa, xb = (v.astype(np.float64) for v in b.light[:3])
    big = np.abs(np.stack([p, xa, xb])).max(axis=(0, 2))
    r = pl.geometry.segment_distance(p, xa, xb)
    return normal + (4 * big / r + 7) * _u(dtype)


@pytest.mark.parametrize("dtype", ["float16", "bfloat16", "float32", "float64"])
@pytest.mark.parametrize("backend", ["numpy", "jax"])
@pytest.mark.parametrize("light", [LIGHT, PERSPECTIVE], ids=["affine", "perspective"])
def test_per_pixel_within_a_few_u_of_exact(dtype, backend, light):
    # demoivre's model is exact slerp (exact setup), per-pixel's L is exact: its model truth
    # is exact per-pixel shading, and the computed values are within the derived allowance
    I = pl.shade("demoivre", NA, NB, light, K, light_method="per-pixel", dtype=dtype, backend=backend)
    assert I.dtype == resolve_dtype(dtype).np_dtype
    model, exact = pl.references("demoivre", NA, NB, light, K, light_method="per-pixel", dtype=dtype)
    assert np.abs(model - exact).max() < 1e-30
    err = np.abs(I.astype(np.float64) - exact).max(axis=-1)
    assert (err <= _rounding_allowance("demoivre", dtype, backend, light)).all(), err / _u(dtype)


@pytest.mark.parametrize("light_method", list(pl.LIGHT_METHODS))
@pytest.mark.parametrize("backend", ["numpy", "jax"])
def test_every_light_method_near_its_model(light_method, backend):
    # rounding error against the method's own exact model, float32: a few u (kuijk-blake: or
    # one table step where a rounded angle crosses a bin edge, pi / (N - 1) R)
    dtype = "float32"
    I = pl.shade("demoivre", NA, NB, PERSPECTIVE, K, light_method=light_method, dtype=dtype, backend=backend)
    T = pl.truth.model("demoivre", NA, NB, PERSPECTIVE, K, light_method=light_method, dtype=dtype)
    err = np.abs(I.astype(np.float64) - T)
    allowance = _rounding_allowance("demoivre", dtype, backend, PERSPECTIVE)[:, None] * 2
    if light_method == "kuijk-blake":
        allowance = allowance + 2 * math.pi / 255 * (err > allowance)
    assert (err <= allowance).all(), err.max() / _u(dtype)


@pytest.mark.parametrize("light_method", ["incremental", "two-rotations"])
def test_derivations_exact_in_exact_arithmetic(light_method):
    # incremental's homogeneous form (perspective included) is per-pixel's model exactly;
    # two-rotations' product-to-sum form is slerp-L's: equal to the context's precision
    other = "per-pixel" if light_method == "incremental" else "slerp-L"
    for light in (LIGHT, PERSPECTIVE):
        a = pl.truth.model("slerp", NA, NB, light, K, light_method=light_method, dtype="float64")
        b = pl.truth.model("slerp", NA, NB, light, K, light_method=other, dtype="float64")
        assert np.abs(a - b).max() < 1e-30


def test_light_methods_with_slerp_and_phong_normals():
    # any normal method combines with per-pixel, lerp-L and slerp-L; phong's slerp-L is lerp-L
    for m in ("slerp", "phong", "chebyshev", "singleton"):
        I = pl.shade(m, NA, NB, LIGHT, K, light_method="per-pixel", dtype="float64", backend="numpy")
        T = pl.truth.model(m, NA, NB, LIGHT, K, light_method="per-pixel", dtype="float64")
        assert np.abs(I - T).max() < 1e-13
    a = pl.truth.model("phong", NA, NB, LIGHT, K, light_method="slerp-L", dtype="float64")
    b = pl.truth.model("phong", NA, NB, LIGHT, K, light_method="lerp-L", dtype="float64")
    assert np.abs(a - b).max() < 1e-30


def _far_light(d):
    """A light at distance d along the unit direction ldir from the span's start."""
    ldir = np.array([0.0, 0.6, 0.8])
    return ldir, pl.PointLight(d * ldir, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])


@pytest.mark.parametrize("light_method", ["per-pixel", "incremental", "lerp-L", "two-rotations"])
def test_far_light_converges_to_directional(light_method):
    # P = d L: P - X(t) = d L - t D, and |a/|a| - b/|b|| <= 2 |a - b| / |b| gives
    # |L(t) - L| <= 2 t |D| / d, so the exact intensities differ by at most 2 |D| / d; the
    # computed ones by that plus both methods' rounding (allowance: 40 u in float32)
    na, nb = NA[0], NB[0]
    for d in (1e2, 1e4, 1e6):
        ldir, light = _far_light(d)
        exact_pt = pl.truth.exact(na, nb, light, K, dtype="float32")
        exact_dir = truth.shade("slerp", na, nb, ldir, K, dtype="float32")
        assert np.abs(exact_pt - exact_dir).max() <= 2 / d
        I = pl.shade("demoivre", na, nb, light, K, light_method=light_method, dtype="float32", backend="numpy")
        J = accuracy.shade("demoivre", na, nb, ldir, K, dtype="float32", backend="numpy")
        assert np.abs(I.astype(np.float64) - J).max() <= 2 / d + 40 * _u("float32")


def _model_error(light_method, lam, k=16):
    """max_n |model - exact| for a span of length 1 lit from distance 1 / lam at 45 degrees
    to the span (the generic case: the law's constant is ~ sin(2 beta) / 8 lambda^2)."""
    r = 1.0 / lam
    light = pl.PointLight([r * math.sqrt(0.5), 0.1, r * math.sqrt(0.5)], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    na, nb = [0.0, 0.28, 0.96], [0.6, 0.0, 0.8]
    model, exact = pl.references("slerp", na, nb, light, k, light_method=light_method, dtype="float64")
    return np.abs(model - exact).max()


@pytest.mark.parametrize("light_method", ["lerp-L", "slerp-L", "incremental-newton"])
def test_model_error_law(light_method):
    # derived (paper/math.md sec. 6.3): interpolating L between its end values errs by
    # O(lambda^2) (the exact direction's angle psi(s) has psi'' ~ 2 lambda^2 sin(beta) cos(beta));
    # incremental-newton by (3/2) e^2, e ~ lambda / k: also order 2 in lambda at fixed k
    p = pl.LIGHT_METHODS[light_method].model_order
    errs = [_model_error(light_method, lam) for lam in (1 / 16, 1 / 32, 1 / 64)]
    slopes = [math.log2(a / b) for a, b in zip(errs, errs[1:])]
    assert all(abs(s - p) < 0.15 for s in slopes), (errs, slopes)


def test_perspective_parameter_is_the_pinhole_projection():
    # a pinhole camera at the origin looking along +z, image plane z = 1: the pixel at screen
    # parameter s lies at sigma = (1 - s) xa/za + s xb/zb; the ray through it meets the
    # segment at X(t) with (Xa + t D)_x = sigma (Xa + t D)_z, solved directly for t
    ctx = truth.context(200)
    rng = np.random.default_rng(14)
    for _ in range(20):
        xa = [ctx.mpf(float(v)) for v in (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(1, 10))]
        xb = [ctx.mpf(float(v)) for v in (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(1, 10))]
        d = [b - a for a, b in zip(xa, xb)]
        for n in range(9):
            s = ctx.mpf(n) / 8
            sigma = (1 - s) * xa[0] / xa[2] + s * xb[0] / xb[2]
            t_ray = (sigma * xa[2] - xa[0]) / (d[0] - sigma * d[2])
            t = pl.surface_parameter(s, xa[2], xb[2])
            assert abs(t - t_ray) < ctx.mpf(2) ** -150
            # and the y coordinate projects consistently (the point is on the same ray)
            y = [(1 - t) * a + t * b for a, b in zip(xa, xb)]
            assert abs(y[1] / y[2] - ((1 - s) * xa[1] / xa[2] + s * xb[1] / xb[2])) < ctx.mpf(2) ** -150


def test_affine_error_reported():
    err = pl.affine_error(NA, NB, PERSPECTIVE, K)
    assert err.distance.shape == err.intensity.shape == (3, K + 1)
    assert (err.distance[:, [0, K]] < 1e-15).all() and (err.distance[:, 1:K] > 0).all()
    # za = zb would make it vanish; here it is a model error of the affine shortcut, measured
    a = pl.truth.exact(NA, NB, PERSPECTIVE, K, dtype="float64")
    b = pl.truth.exact(NA, NB, pl.PointLight(P, XA, XB), K, dtype="float64")
    np.testing.assert_allclose(err.intensity, a - b, atol=1e-15)
    assert np.abs(pl.affine_error(NA, NB, LIGHT, K).intensity).max() == 0


def test_light_behind_the_surface_is_not_clamped_like_a_directional_light():
    # the directional convention (paper/math.md sec. 1.4): diffuse values are not clamped;
    # a light below the surface gives N.L < 0 as it is, as a directional light behind does
    na, nb = [0.0, 0.0, 1.0], [0.6, 0.0, 0.8]
    light = pl.PointLight([0.5, 0.0, -2.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    I = pl.shade("demoivre", na, nb, light, K, dtype="float32", backend="numpy")
    T = pl.truth.exact(na, nb, light, K, dtype="float32")
    assert (T < 0).all() and (I < 0).all()
    assert np.abs(I - T).max() < 16 * _u("float32")
    J = accuracy.shade("demoivre", na, nb, [0.0, 0.0, -1.0], K, dtype="float32", backend="numpy")
    assert (J < 0).all()
    # the same term a directional light from there gives: a light far behind the surface
    # (distance 1e4 from a span of length 1, lambda = 1e-4) against the directional light
    # along w: every pixel's L is within |X - X0| / |P - X| <= (1/2) / (1e4 - 1/2) of w (X0,
    # the span's midpoint, is where P is placed from), so |N.L - N.w| <= 5.0003e-5 (|N| = 1);
    # 2e-4 leaves the rest for the rounding of both, far below it in float64
    w = np.array([0.3, 0.2, -1.0]) / np.linalg.norm([0.3, 0.2, -1.0])
    far = pl.PointLight(0.5 * np.array([1.0, 0.0, 0.0]) + 1e4 * w, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    for backend in ("numpy", "jax"):
        I = pl.shade("demoivre", na, nb, far, K, dtype="float64", backend=backend)
        D = accuracy.shade("demoivre", na, nb, w, K, dtype="float64", backend=backend)
        assert (I < 0).all() and (D < 0).all()
        assert np.abs(I - D).max() < 2e-4, backend


def test_cost_counted_from_the_jaxpr():
    # what each method's derivation says it costs per pixel, counted, not typed in
    c = {m: pl.cost.per_pixel(m, "demoivre") for m in
         ("per-pixel", "incremental", "incremental-newton", "two-rotations", "kuijk-blake")}
    assert c["incremental"]["sqrt"] == 1 and c["incremental"]["div"] == 1          # one 1/sqrt, no t
    assert c["incremental-newton"]["sqrt"] == 0 and c["incremental-newton"]["div"] == 0
    assert c["two-rotations"]["sqrt"] == c["two-rotations"]["div"] == c["two-rotations"]["trig"] == 0
    # kuijk-blake, per term: the angle's addition, the fold, the index a s_f + 1/2 (one
    # product), the lookup and R T (one product): two products a term, no library call
    assert c["kuijk-blake"]["mul"] == 4 and c["kuijk-blake"]["trig"] == 0
    assert c["per-pixel"]["sqrt"] == 1 and c["per-pixel"]["div"] == 2               # t and 1/sqrt
    assert c["incremental"]["mul"] < c["per-pixel"]["mul"]


# -- bad input ------------------------------------------------------------------------

def test_light_on_the_span_is_refused_by_scanline():
    p = P.copy()
    p[1] = 0.5 * (XA[1] + XB[1])
    with pytest.raises(ValueError, match=r"light.position: .*on the span at scanline 1"):
        pl.shade("demoivre", NA, NB, pl.PointLight(p, XA, XB), K)
    with pytest.raises(ValueError, match=r"light.position: .*on the span at scanline 1"):
        pl.truth.exact(NA, NB, pl.PointLight(p, XA, XB), K)


def test_light_too_close_to_represent_is_refused():
    # 1e-3 of the span's scale: resolvable in float32, not in float16, whose closeness limit
    # max(16 u, 2^((emin + 4) / 2)) is 2^-5 (16 u = 2^-7 is the smaller; emin = -14)
    light = pl.PointLight([0.5, 1e-3, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    pl.shade("demoivre", NA[0], NB[0], light, K, dtype="float32", backend="numpy")
    with pytest.raises(ValueError, match=r"light.position: .*too close to the span to represent at the scanline"):
        pl.shade("demoivre", NA[0], NB[0], light, K, dtype="float16", backend="numpy")
    assert pl.closeness_limit(resolve_dtype("float16")) == 2.0 ** -5


@pytest.mark.parametrize("kw, match", [
    (dict(position=[[0, 0, 1], [np.nan, 0, 1]]), r"light.position: NaN or infinite component at scanline 1"),
    (dict(xa=[0, np.inf, 0]), r"light.xa: NaN or infinite"),
    (dict(za=[1.0, -1.0, 2.0], zb=[1.0, 1.0, 1.0]), r"light.za: .*scanline 1"),
    (dict(za=1.0), r"light.za, light.zb: perspective needs both"),
    (dict(position=[[0, 0, 70000.0]]), r"light.position: NaN or infinite component .*after rounding to float16"),
])
def test_bad_light_values_are_refused(kw, match):
    base = dict(position=P, xa=XA, xb=XB)
    base.update(kw)
    with pytest.raises(ValueError, match=match):
        light = pl.PointLight(**base)
        pl.shade("demoivre", NA, NB, light, K, dtype="float16", backend="numpy")


def test_bad_combinations_are_refused():
    with pytest.raises(ValueError, match="method: 'gouraud' interpolates intensities"):
        pl.shade("gouraud", NA, NB, LIGHT, K)
    with pytest.raises(ValueError, match="method: 'incremental' needs a slerp-family method"):
        pl.shade("phong", NA, NB, LIGHT, K, light_method="incremental")
    with pytest.raises(ValueError, match="light_method: unknown"):
        pl.shade("demoivre", NA, NB, LIGHT, K, light_method="nope")
    with pytest.raises(ValueError, match="kuijk-blake:N"):
        pl.shade("demoivre", NA, NB, LIGHT, K, light_method="kuijk-blake:1")
    with pytest.raises(ValueError, match="view, shininess: the specular term needs both"):
        pl.shade("demoivre", NA, NB, LIGHT, K, view=[0, 0, 1])
    with pytest.raises(ValueError, match="shininess: must be finite and > 0"):
        pl.shade("demoivre", NA, NB, LIGHT, K, view=[0, 0, 1], shininess=0)
    with pytest.raises(ValueError, match="view: NaN or infinite component at scanline 1"):
        pl.shade("demoivre", NA, NB, LIGHT, K, view=[[0, 0, 1], [np.nan, 0, 1], [0, 0, 1]], shininess=8)
    with pytest.raises(ValueError, match="view: .*zero"):
        pl.shade("demoivre", NA, NB, LIGHT, K, view=[0, 0, 0], shininess=8)
    with pytest.raises(ValueError, match="eps"):
        pl.shade("demoivre", NA, NB, LIGHT, K, eps=1e-3)
    with pytest.raises(ValueError, match="do not broadcast"):
        pl.shade("demoivre", NA, NB, pl.PointLight(P[:2], XA[:2], XB[:2]), K)
    with pytest.raises(ValueError, match="na, nb: opposite normals at scanline 0"):
        pl.shade("demoivre", [[0, 0, 1.0]] * 3, [[0, 0, -1.0]] * 3, LIGHT, K, backend="numpy")


def test_per_scanline_k_pads_with_zeros_and_stays_finite():
    k = np.array([2, 8, 5])
    I = pl.shade("demoivre", NA, NB, LIGHT, k, dtype="float32", backend="numpy")
    T = pl.truth.exact(NA, NB, LIGHT, k, dtype="float32")
    assert I.shape == (3, 9) and (I[0, 3:] == 0).all() and (T[0, 3:] == 0).all()
    assert np.abs(I - T).max() < 32 * _u("float32")


def test_truth_entry_points_take_a_point_light():
    # accuracy.truth.shade dispatches a PointLight to the point-light truth; on a direction
    # the point-light keywords are refused rather than ignored
    got = truth.shade("demoivre", NA, NB, LIGHT, K, dtype="float32", light_method="lerp-L")
    want = pl.truth.model("demoivre", NA, NB, LIGHT, K, light_method="lerp-L", dtype="float32")
    np.testing.assert_array_equal(got, want)
    ex = truth.shade("demoivre", NA, NB, LIGHT, K, dtype="float32", reference="exact")
    np.testing.assert_array_equal(ex, pl.truth.exact(NA, NB, LIGHT, K, dtype="float32"))
    with pytest.raises(ValueError, match="light_method, reference: only with a point light"):
        truth.shade("demoivre", NA, NB, [0, 0, 1], K, light_method="per-pixel")
    with pytest.raises(ValueError, match="reference"):
        truth.shade("demoivre", NA, NB, LIGHT, K, reference="nope")


def test_shade_entry_points_take_a_point_light():
    # accuracy.shade / shade_terms dispatch a PointLight (directional stays the default)
    for backend in ("numpy", "jax"):
        got = accuracy.shade("demoivre", NA, NB, PERSPECTIVE, K, light_method="two-rotations", backend=backend)
        want = pl.shade("demoivre", NA, NB, PERSPECTIVE, K, light_method="two-rotations", backend=backend)
        np.testing.assert_array_equal(got, want)
    terms = accuracy.shade_terms("slerp", NA, NB, LIGHT, K, backend="numpy")
    assert terms.specular is None
    np.testing.assert_array_equal(terms.diffuse, pl.shade("slerp", NA, NB, LIGHT, K, backend="numpy"))
    with pytest.raises(ValueError, match="light: expected an accuracy.PointLight"):
        accuracy.shade("demoivre", NA, NB, [0, 0, 1], K, light_method="per-pixel")


def test_strong_perspective_costs_incremental_its_accuracy():
    # paper/math.md sec. 6.3: F = F0 + s F1 with F0 = zb E, F1 = (za - zb) E - za D cancels as
    # zb / za grows, so incremental's forward differences of N . F and |F|^2 lose digits that
    # per-pixel shading (X(t(s)) formed per pixel) keeps: its error against exact per-pixel
    # shading grows with zb / za (measured, float32 numpy, k = 256: ~2 grey levels at 100, ~0.3
    # at 1000), and the analysis's bound still covers the rounding (at 1000 it is infinite:
    # the analysis gives up rather than claim a finite bound)
    na, nb, k = [0.0, 0.28, 0.96], [0.6, 0.0, 0.8], 256
    err = {}
    for ratio in (3.0, 100.0, 1000.0):
        light = pl.PointLight([0.3, 0.2, 2.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], za=1.0, zb=ratio)
        got = pl.shade("demoivre", na, nb, light, k, light_method="incremental", dtype="float32", backend="numpy")
        per_pixel = pl.shade("demoivre", na, nb, light, k, light_method="per-pixel", dtype="float32",
                             backend="numpy")
        model, exact = pl.references("demoivre", na, nb, light, k, light_method="incremental", dtype="float32")
        bound = analysis.bound("demoivre", na, nb, light, k, light_method="incremental", dtype="float32",
                               backend="numpy")
        assert (bound >= np.abs(got - model)).all(), ratio
        err[ratio] = np.abs(got - exact).max(), np.abs(per_pixel - exact).max()
    # what holds beyond this one configuration (an audit perturbed it: at 100 incremental's
    # error ranged from 0.23 to 3.4 grey levels, its growth from 100 to 1000 from 3.9x to 98x,
    # and it stayed above 855x per-pixel's): the error grows with zb / za, to more than half a
    # grey level at 1000 (at least 0.23 x 3.9 = 0.9 there), incremental loses what per-pixel
    # shading keeps, and per-pixel stays within a hundredth of a grey level
    grey = 1 / 255
    assert err[3.0][0] < grey / 10
    assert err[3.0][0] < err[100.0][0] < err[1000.0][0] and err[1000.0][0] > grey / 2
    assert err[100.0][0] > 100 * err[100.0][1]                 # incremental, not the shading, loses it
    assert max(e[1] for e in err.values()) < grey / 100


VIEW = np.array([0.2, -0.3, 1.0])


@pytest.mark.parametrize("light_method", list(pl.LIGHT_METHODS))
@pytest.mark.parametrize("backend", ["numpy", "jax"])
def test_specular_near_its_model(light_method, backend):
    # the Blinn term under a point light against the method's own exact model (its half
    # vector formed its own way, kernels.specular), float32: the diffuse allowance scaled by
    # the power's gain (shininess |N.H|^(s-1) <= shininess) and the half vector's own
    # normalization (a sum, a sqrt, a division, three products: 6 u)
    s, dtype = 8.0, "float32"
    t = pl.shade_terms("demoivre", NA, NB, PERSPECTIVE, K, light_method=light_method, dtype=dtype,
                       backend=backend, view=VIEW, shininess=s)
    np.testing.assert_array_equal(t.diffuse, pl.shade("demoivre", NA, NB, PERSPECTIVE, K, light_method=light_method,
                                                      dtype=dtype, backend=backend))
    T = pl.truth.model("demoivre", NA, NB, PERSPECTIVE, K, light_method=light_method, dtype=dtype, view=VIEW,
                       shininess=s)
    assert (T >= 0).all() and (T <= 1 + 1e-12).all()
    err = np.abs(t.specular.astype(np.float64) - T)
    allowance = s * (2 * _rounding_allowance("demoivre", dtype, backend, PERSPECTIVE)[:, None] + 6 * _u(dtype))
    if light_method == "kuijk-blake":
        allowance = allowance + s * 2 * math.pi / 255 * (err > allowance)
    assert (err <= allowance).all(), err.max() / _u(dtype)


@pytest.mark.parametrize("dtype", ["bfloat16", "float16"])
def test_the_exponent_is_the_one_the_format_holds(dtype):
    # as for a directional light (inputs.exponent_in_format): the shininess is rounded once
    # to the format, the pipelines (both backends) raise to that one, and the truth takes the
    # same; 257 + 2^-20 is 258 in bfloat16 and 257 in float16 (the truth took 257 + 2^-20)
    s = 257.0 + 2.0 ** -20
    held = float(np.float64(s).astype(resolve_dtype(dtype).np_dtype))
    assert held != s
    for backend in ("numpy", "jax"):
        got, ref = (pl.shade_terms("slerp", NA, NB, PERSPECTIVE, K, dtype=dtype, backend=backend, view=VIEW,
                                   shininess=e).specular for e in (s, held))
        assert got.tobytes() == ref.tobytes(), backend
    a, b = (pl.truth.model("slerp", NA, NB, PERSPECTIVE, K, dtype=dtype, view=VIEW, shininess=e, as_mpf=True)
            for e in (s, held))
    assert (a == b).all() and (a != 0).any()
    a, b = (pl.truth.exact(NA, NB, PERSPECTIVE, K, dtype=dtype, view=VIEW, shininess=e, as_mpf=True)
            for e in (s, held))
    assert (a == b).all()


@pytest.mark.parametrize("light_method", ["per-pixel", "incremental"])
def test_specular_models_exact_where_the_half_vector_is(light_method):
    # per-pixel normalizes L + V at every pixel and incremental's (N.L + N.V) / sqrt(2 + 2 L.V)
    # is the same quantity: both models equal exact per-pixel Blinn shading (with exact slerp
    # normals), affine and perspective, to the context's precision
    for light in (LIGHT, PERSPECTIVE):
        m = pl.truth.model("slerp", NA, NB, light, K, light_method=light_method, dtype="float64", view=VIEW,
                           shininess=16.0)
        e = pl.truth.exact(NA, NB, light, K, dtype="float64", view=VIEW, shininess=16.0)
        assert np.abs(m - e).max() < 1e-30


def test_interpolated_half_vector_error_shrinks_with_the_light_distance():
    # lerp-L and slerp-L interpolate H between its end values: exact at the ends, off in
    # between by an amount that falls with the span's length over the light's distance
    # (paper/math.md sec. 6.3's O(lambda^2) for L, here for H)
    errs = {}
    for lm in ("lerp-L", "slerp-L"):
        for d in (2.0, 8.0, 32.0):
            ldir, light = _far_light(d)
            m = pl.truth.model("slerp", NA[0], NB[0], light, 16, light_method=lm, dtype="float64", view=VIEW,
                               shininess=8.0)
            e = pl.truth.exact(NA[0], NB[0], light, 16, dtype="float64", view=VIEW, shininess=8.0)
            assert abs(m[0] - e[0]) < 1e-30 and abs(m[-1] - e[-1]) < 1e-30
            errs[lm, d] = np.abs(m - e).max()
        assert errs[lm, 2.0] > errs[lm, 8.0] > errs[lm, 32.0] > 0
        assert errs[lm, 8.0] / errs[lm, 32.0] > 8          # at least first order in lambda; the law is 2


def test_far_light_specular_converges_to_directional():
    # a far light's Blinn term tends to the directional one with L = its direction
    ldir, light = _far_light(1e6)
    for lm in ("per-pixel", "incremental", "two-rotations"):
        I = pl.shade("demoivre", NA[0], NB[0], light, K, light_method=lm, dtype="float64", backend="numpy",
                     view=VIEW, shininess=8.0)
        J = accuracy.shade("demoivre", NA[0], NB[0], ldir, K, dtype="float64", backend="numpy", view=VIEW,
                           shininess=8.0)
        assert np.abs(I - J).max() <= 8 * 2 / 1e6 + 1e-12


def test_view_opposite_to_the_light_at_a_pixel_is_refused_by_name():
    # a light at the span's midpoint height, the viewer looking straight back along L there:
    # the half vector L + V vanishes at that pixel
    light = pl.PointLight([0.5, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="view: the specular term .* not finite at the scanline: the view is opposite"):
        pl.shade("demoivre", [0, 0, 1.0], [0, 0.6, 0.8], light, 2, light_method="per-pixel", dtype="float64",
                 backend="numpy", view=[0, 0, -1.0], shininess=8.0)


def test_incremental_newton_refuses_where_its_step_cannot_converge():
    # Newton's 1/sqrt from the previous pixel stays positive while |F|^2 grows by less than
    # 3x a pixel (kernels.newton_ratio); a strong perspective at few pixels breaks that, and
    # the scanline is refused by name (before, +-1e125 came back in float64); per-pixel and
    # incremental shade it, and more pixels bring Newton back
    light = pl.PointLight([[0.3, 0.2, 2.0]], [[0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], za=[1.0], zb=[0.01])
    r4 = pl.kernels.newton_ratio(pl.pipeline.prepare(NA[:1], NB[:1], light, 4, resolve_dtype("float64")).light,
                                  [4])
    assert r4[0] >= 3
    with pytest.raises(ValueError, match=r"light: incremental-newton cannot track 1/\|P - X\| at scanline 0: "
                                         r".*grows by .*x between neighbouring pixels.*zb/za = 0.01"):
        pl.shade("slerp", NA[:1], NB[:1], light, 4, light_method="incremental-newton", dtype="float64",
                 backend="numpy")
    for lm in ("per-pixel", "incremental"):
        I = pl.shade("slerp", NA[:1], NB[:1], light, 4, light_method=lm, dtype="float64", backend="numpy")
        assert np.abs(I).max() <= 1 + 1e-12
    b = pl.pipeline.prepare(NA[:1], NB[:1], light, 4096, resolve_dtype("float64"))
    assert pl.kernels.newton_ratio(b.light, 4096)[0] < 3
    I = pl.shade("slerp", NA[:1], NB[:1], light, 4096, light_method="incremental-newton", dtype="float64",
                 backend="numpy")
    E = pl.shade("slerp", NA[:1], NB[:1], light, 4096, light_method="per-pixel", dtype="float64", backend="numpy")
    assert np.abs(I - E).max() < 1e-3
