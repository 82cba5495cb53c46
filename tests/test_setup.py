from fractions import Fraction

import numpy as np
import pytest

from accuracy import setup, truth
from accuracy.ops import ArrayOps, MpOps


def test_series_coefficients_match_mpmath_taylor():
    ctx = truth.context(200)
    n = 7
    # mpmath.taylor gives the Maclaurin coefficients numerically; ours are exact rationals
    cos_t = ctx.taylor(ctx.cos, 0, 2 * n)
    sin_t = ctx.taylor(ctx.sin, 0, 2 * n + 1)
    asin_t = ctx.taylor(ctx.asin, 0, 2 * n + 1)
    for j, (c, s, a) in enumerate(zip(setup.cos_series(n), setup.sin_series(n), setup.asin_series(n))):
        assert abs(ctx.mpf(c.numerator) / c.denominator - cos_t[2 * j]) < ctx.mpf(10) ** -50
        assert abs(ctx.mpf(s.numerator) / s.denominator - sin_t[2 * j + 1]) < ctx.mpf(10) ** -50
        assert abs(ctx.mpf(a.numerator) / a.denominator - asin_t[2 * j + 1]) < ctx.mpf(10) ** -50


def test_exact_setups_agree_and_match_mpmath():
    ctx = truth.context(160)
    ops = MpOps(ctx)
    na = [ctx.mpf(1), ctx.mpf(0), ctx.mpf(0)]
    th = ctx.mpf("0.7")
    nb = [ctx.cos(th), ctx.sin(th), ctx.mpf(0)]
    geo = setup.geometry_exact(na, nb, ops)
    for name in ("acos", "atan2"):
        ang = setup.parse(name).angles(geo, 8, ops, lambda a, b: a / b)
        assert abs(ang.theta - th) < ctx.mpf(2) ** -150
        assert abs(ang.cos_phi - ctx.cos(th / 8)) < ctx.mpf(2) ** -150
        assert abs(ang.sin_half_phi - ctx.sin(th / 16)) < ctx.mpf(2) ** -150


def test_maclaurin_error_shrinks_with_terms():
    ctx = truth.context(160)
    ops = MpOps(ctx)
    na = [ctx.mpf(1), ctx.mpf(0), ctx.mpf(0)]
    th = ctx.mpf("1.2")
    nb = [ctx.cos(th), ctx.sin(th), ctx.mpf(0)]
    geo = setup.geometry_exact(na, nb, ops)
    errs = [abs(setup.parse(f"maclaurin:{n}").angles(geo, 4, ops, lambda a, b: a / b).theta - th)
            for n in (2, 4, 8, 16)]
    assert all(b < a for a, b in zip(errs, errs[1:]))
    # theta = 1.2 means c = cos(1.2) = 0.36: the acos series' terms fall as c^(2j) / j^1.5
    assert errs[-1] < 1e-14


def test_array_setup_matches_exact_in_float64():
    rng = np.random.default_rng(0)
    na = rng.standard_normal((16, 3))
    nb = rng.standard_normal((16, 3))
    na /= np.linalg.norm(na, axis=-1, keepdims=True)
    nb /= np.linalg.norm(nb, axis=-1, keepdims=True)
    ops = ArrayOps(np)
    geo = setup.geometry(na, nb, ops)
    ang = setup.parse("atan2").angles(geo, np.full(16, 5.0), ops, lambda a, b: a / b)
    ctx = truth.context(160)
    for i in range(16):
        g = setup.geometry_exact([ctx.mpf(float(x)) for x in na[i]], [ctx.mpf(float(x)) for x in nb[i]], MpOps(ctx))
        assert abs(float(ctx.atan2(g.sx, g.c)) - ang.theta[i]) < 1e-15
        assert abs(float(g.c) - geo.c[i]) < 1e-15


@pytest.mark.parametrize("spec,msg", [("nope", "unknown setup"), ("acos:3", "takes no parameter"),
                                      ("maclaurin:x", "integer"), ("maclaurin:0", ">= 1"), (3, "string")])
def test_parse_rejects(spec, msg):
    with pytest.raises(ValueError, match=msg):
        setup.parse(spec)


def test_parse_default_terms_and_label():
    assert setup.parse("maclaurin").label == "maclaurin:8"
    assert setup.parse("maclaurin:5").n == 5
    assert Fraction(1, 6) == -setup.sin_series(2)[1]
