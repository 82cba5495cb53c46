"""The affine parts of the analysis's balls (accuracy.analysis.affine).

- each rule encloses what it claims: for values drawn inside the operands' affine forms
  (the symbols and the remainders at random points, the corners included), the exact
  result of the operation (mpmath at 200 bits) lies within the result's affine form and
  within its radius;
- the affine parts only ever tighten: the bound with them is at most the plain balls', and
  still above the measured error, on designs they were not looked at with (fresh seeds,
  theta near pi and near sqrt(u), the light along Nt);
- where they were built to help (slerp's and phong's normalizations) they do: a value
  test that fails if the symbols stop reaching the dot products.
"""

import dataclasses
import warnings

import mpmath
import numpy as np
import pytest
from hypothesis import given, strategies as st

from accuracy import analysis, samples, shade, truth
from accuracy.analysis import affine, ball as B
from accuracy.dtypes import resolve

# no rounding of the operations themselves (u = 0, d = 0 is admissible anyway): what is
# left of the remainder is the rule's own terms and the float64 centres' rounding, so a
# rule that drops a term fails here by far more than that
MODEL = dataclasses.replace(B.model(resolve("float32"), "numpy"), u=0.0)
CTX = mpmath.MPContext()
CTX.prec = 1200          # m + g eps + t rr of any float64s exactly (2^2 down to 2^-1074)


def _ball(m, g, rr, sym):
    """A ball of centre m whose computed value is m + g eps_sym + [-rr, rr]."""
    b = B.Ball(np.array([m]), np.array([(abs(g) + rr) * (1 + 2.0 ** -50)]), np.zeros(1), MODEL)
    b.a = affine.Aff({sym: np.array([g])}, np.array([rr]))
    return b


def _value(b, eps, t):
    """A computed value the ball admits: eps per symbol, t in [-1, 1] of the remainder."""
    v = CTX.mpf(float(b.m[0]))
    for j, g in b.a.g.items():
        v += CTX.mpf(float(np.ravel(g)[0])) * CTX.mpf(eps[j])
    return v + CTX.mpf(t) * CTX.mpf(float(np.ravel(b.a.rr)[0]))


def _inside(out, exact, eps):
    """The rounding model admits d = 0, so the exact result is one of the computed values:
    it must lie in the result's affine form and in its ball."""
    m = CTX.mpf(float(out.m[0]))
    lin = sum((CTX.mpf(float(np.ravel(g)[0])) * CTX.mpf(eps[j]) for j, g in out.a.g.items()), CTX.mpf(0))
    dev = abs(exact - m - lin)
    assert dev <= CTX.mpf(float(np.ravel(out.a.rr)[0])), (float(dev), float(np.ravel(out.a.rr)[0]))
    assert abs(exact - m) <= CTX.mpf(float(out.r[0]))


coef = st.floats(-1e-3, 1e-3, allow_nan=False)
rem = st.floats(0, 1e-4, allow_nan=False)
unit = st.floats(-1, 1, allow_nan=False)
corner = st.sampled_from([-1.0, 1.0]) | unit


@given(m1=st.floats(0.2, 3), m2=st.floats(-3, -0.2), g1=coef, g2=coef, g3=coef, r1=rem, r2=rem,
       e0=corner, e1=corner, t1=corner, t2=corner, op=st.sampled_from(["add", "sub", "mul", "div"]))
def test_arithmetic_rules_enclose_the_exact_result(m1, m2, g1, g2, g3, r1, r2, e0, e1, t1, t2, op):
    x, y = _ball(m1, g1, r1, 0), _ball(m2, g2, r2, 1)
    y.a.g[0] = np.array([g3])            # y shares x's symbol too
    y.a._gs = None
    y.r = np.array([abs(g2) + abs(g3) + r2])
    eps = {0: e0, 1: e1}
    xv, yv = _value(x, eps, t1), _value(y, eps, t2)
    out = {"add": x + y, "sub": x - y, "mul": x * y, "div": x / y}[op]
    exact = {"add": xv + yv, "sub": xv - yv, "mul": xv * yv, "div": xv / yv}[op]
    _inside(out, exact, eps)


@given(m=st.floats(-0.95, 0.95), g=st.floats(-1e-2, 1e-2), r=rem, e=corner, t=corner,
       f=st.sampled_from(["acos", "cos", "sin", "sqrt"]))
def test_function_rules_enclose_the_exact_result(m, g, r, e, t, f):
    if f == "sqrt":
        m = abs(m) + 0.05
    x = _ball(m, g, r, 0)
    xv = _value(x, {0: e}, t)
    out = {"acos": B.acos, "cos": B.cos, "sin": B.sin, "sqrt": B.sqrt}[f](x)
    if out.a is None or not np.isfinite(out.a.rr).all():
        return                       # no affine part claimed (outside the domain): nothing to check
    exact = {"acos": CTX.acos, "cos": CTX.cos, "sin": CTX.sin, "sqrt": CTX.sqrt}[f](xv)
    _inside(out, exact, {0: e})


ROUNDED = B.model(resolve("float32"), "numpy")        # with the format's rounding


def _vec(ms, gs, rrs, model):
    """A ball of a vector, every entry on symbol 0: m_i + g_i eps_0 + [-rr_i, rr_i]."""
    ms, gs, rrs = (np.asarray(v, np.float64) for v in (ms, gs, rrs))
    b = B.Ball(ms, (np.abs(gs) + rrs) * (1 + 2.0 ** -50), np.zeros(ms.shape), model)
    b.a = affine.Aff({0: gs}, rrs)
    return b


def _sample(b, eps, t):
    """Admissible computed values of a vector ball, as mpf: eps for symbol 0, t[i] of rr_i."""
    m, g, rr = (np.broadcast_to(np.asarray(v, np.float64), b.shape).ravel() for v in (b.m, b.a.g[0], b.a.rr))
    return [CTX.mpf(float(mi)) + CTX.mpf(float(gi)) * eps + CTX.mpf(float(ti)) * CTX.mpf(float(ri))
            for mi, gi, ri, ti in zip(m, g, rr, t)]


def _encloses(out, values, eps):
    m = np.ravel(np.asarray(out.m, np.float64))
    g = np.broadcast_to(np.asarray(out.a.g.get(0, 0.0), np.float64), out.shape).ravel()
    rr = np.broadcast_to(np.asarray(out.a.rr, np.float64), out.shape).ravel()
    r = np.broadcast_to(np.asarray(out.r, np.float64), out.shape).ravel()
    for i, v in enumerate(values):
        assert abs(v - CTX.mpf(float(m[i])) - CTX.mpf(float(g[i])) * eps) <= CTX.mpf(float(rr[i])), (i, float(v))
        assert abs(v - CTX.mpf(float(m[i]))) <= CTX.mpf(float(r[i])), i


@given(a=st.lists(st.floats(-2, 2), min_size=2, max_size=2), b=st.lists(st.floats(-2, 2), min_size=2, max_size=2),
       ga=st.lists(coef, min_size=2, max_size=2), gb=st.lists(coef, min_size=2, max_size=2),
       ta=st.lists(corner, min_size=2, max_size=2), tb=st.lists(corner, min_size=2, max_size=2), eps=corner,
       op=st.sampled_from(["where", "maximum", "minimum", "abs", "clamp", "stack", "concatenate", "getitem",
                           "reshape", "moveaxis", "broadcast_to"]))
def test_structural_rules_enclose_the_exact_result(a, b, ga, gb, ta, tb, eps, op):
    x, y = _vec(a, ga, [1e-5, 2e-5], MODEL), _vec(b, gb, [3e-5, 1e-6], MODEL)
    xv, yv = _sample(x, CTX.mpf(eps), ta), _sample(y, CTX.mpf(eps), tb)
    if op == "where":
        cond = x > y
        out = B.where(cond, x, y)
        # where the condition is decided its branch, else either: check both possibilities
        t, f = np.broadcast_to(cond.maybe_true, x.shape), np.broadcast_to(cond.maybe_false, x.shape)
        for pick in ([xi if ti else yi for xi, yi, ti in zip(xv, yv, t)],
                     [yi if fi else xi for xi, yi, fi in zip(xv, yv, f)]):
            _encloses(out, pick, CTX.mpf(eps))
        return
    out, exact = {
        "maximum": lambda: (B.maximum(x, y), [max(p, q) for p, q in zip(xv, yv)]),
        "minimum": lambda: (B.minimum(x, y), [min(p, q) for p, q in zip(xv, yv)]),
        "abs": lambda: (abs(x), [abs(p) for p in xv]),
        "clamp": lambda: (B.clamp_magnitude(x, 1.0), [max(min(p, 1), -1) for p in xv]),
        "stack": lambda: (B.stack([x, y]), xv + yv),
        "concatenate": lambda: (B.concatenate([x, y]), xv + yv),
        "getitem": lambda: (x[1:], xv[1:]),
        "reshape": lambda: (x.reshape(2, 1), xv),
        "moveaxis": lambda: (B.moveaxis(B.stack([x, y]), 0, 1), [xv[0], yv[0], xv[1], yv[1]]),
        "broadcast_to": lambda: (B.broadcast_to(x, (3, 2)), xv * 3),
    }[op]()
    _encloses(out, exact, CTX.mpf(eps))


@given(m1=st.floats(0.2, 3), m2=st.floats(0.2, 3), g1=coef, g2=coef, e0=corner, t1=corner, t2=corner,
       op=st.sampled_from(["add", "sub", "mul", "div", "sqrt", "cos"]))
def test_the_format_rounding_reaches_the_remainder(m1, m2, g1, g2, e0, t1, t2, op):
    """With the format's rounding on: the value rounded to float32 (an admissible computed
    value) lies in the result's affine form, so the rounding's own terms are in rr."""
    x, y = _ball(m1, g1, 1e-6, 0), _ball(m2, g2, 1e-6, 0)
    x.model = y.model = ROUNDED
    eps = {0: e0}
    xv, yv = _value(x, eps, t1), _value(y, eps, t2)
    out = {"add": lambda: x + y, "sub": lambda: x - y, "mul": lambda: x * y, "div": lambda: x / y,
           "sqrt": lambda: B.sqrt(x), "cos": lambda: B.cos(x)}[op]()
    exact = {"add": xv + yv, "sub": xv - yv, "mul": xv * yv, "div": xv / yv, "sqrt": CTX.sqrt(xv),
             "cos": CTX.cos(xv)}[op]
    if op in ("sqrt", "cos"):
        # a library function may err by its declared ulps: the farthest such value
        # (the value itself, not rounded again: the declared error is of the computed value)
        ulps = ROUNDED.libm(op)[0]
        step = CTX.mpf(2.0 ** (np.floor(np.log2(abs(float(exact)))) - 23))
        _inside(out, exact + ulps * step * (1 if e0 >= 0 else -1), eps)
        return
    _inside(out, CTX.mpf(float(np.float32(float(exact)))), eps)


def test_an_undefined_radius_stays_undefined():
    r = np.array([np.nan, 1.0, np.inf])
    part = affine.Aff({0: np.array([1e-3, 1e-3, 1e-3])}, np.zeros(3))
    got = affine.tightened(r, part)
    assert np.isnan(got[0]) and got[1] == pytest.approx(1e-3) and got[2] == pytest.approx(1e-3)
    x = _vec([np.nan, 0.5], [1e-3, 1e-3], [0.0, 0.0], MODEL)
    c = B.clamp_magnitude(x, 1.0)          # the NaN centre moved to 0: its part no longer holds
    assert c.a.g[0][0] == 0 and np.array_equal(c.a.rr[:1], c.r[:1], equal_nan=True) and c.a.g[0][1] == 1e-3
    assert not np.isfinite((c + 0.5).r[0]) and not np.isfinite((c / 3.0).r[0])


def test_a_scanline_alone_and_in_a_batch_get_the_same_bound():
    """The symbols are per scanline: nothing in the pipeline mixes two scanlines, so each
    scanline's bound is the same alone as in a batch (bit for bit)."""
    na, nb, light = _design("float32", "random", 5, 8300)
    for method in ("slerp", "phong", "demoivre"):
        together = analysis.bound(method, na, nb, light, 8, dtype="float32", backend="numpy")
        for i in range(5):
            alone = analysis.bound(method, na[i:i + 1], nb[i:i + 1], light[i:i + 1], 8, dtype="float32",
                                   backend="numpy")
            assert np.array_equal(alone[0], together[i]), (method, i)


def test_a_shared_symbol_cancels_where_a_radius_cannot():
    x = _ball(2.0, 1e-3, 0.0, 0)
    d = x - x * 1.0                       # the same error along both paths
    assert np.all(d.r < 1e-6) and np.all(x.r >= 1e-3)
    plain = B.Ball(np.array([2.0]), np.array([1e-3]), np.zeros(1), MODEL)
    assert np.all((plain - plain * 1.0).r >= 2e-3)
    assert d.settled().a is None and np.array_equal(d.settled().r, d.r)


def test_a_symbol_keeps_the_symbols_a_ball_has_and_names_its_remainder():
    # the remainder rr of x (one number in [-rr, rr]) becomes a symbol of its own, so two
    # paths that carry it cancel; the symbols x had are kept, and so is its radius
    x = _ball(2.0, 1e-3, 5e-4, 7)
    s = affine.symbol(x)
    assert 7 in s.a.g and len(s.a.g) == 2 and np.all(s.a.rr == 0) and np.array_equal(s.r, x.r)
    assert np.all((x - x * 1.0).r >= 1e-3) and np.all((s - s * 1.0).r < 1e-6)
    for eps, t in ((1.0, 1.0), (-1.0, 0.5), (0.3, -1.0)):      # the same values admitted
        new = [j for j in s.a.g if j != 7][0]
        assert _value(s, {7: eps, new: t}, 0.0) == _value(x, {7: eps}, t)


def _design(dtype, name, n, seed):
    na, nb, light, _ = samples.corners(dtype, name, n, seed=seed)
    return na, nb, light


@pytest.mark.parametrize("method", ["slerp", "phong", "gouraud", "demoivre", "chebyshev", "bishop-weimer"])
@pytest.mark.parametrize("dtype,arith", [("float32", "numpy"), ("float32", "jax"), ("float64", "numpy"),
                                         ("float16", "jax")])
def test_affine_only_tightens_and_stays_sound(method, dtype, arith):
    k = 16
    prec = 212 if dtype == "float64" else 128
    for i, name in enumerate(samples.CORNERS):
        na, nb, light = _design(dtype, name, 6, 8101 + i)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                exact = truth.shade(method, na, nb, light, k, dtype=dtype, prec=prec)
            except ValueError:
                continue
            got = shade(method, na, nb, light, k, dtype=dtype, backend=arith).astype(np.float64)
            tight = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=arith)
            plain = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=arith, affine=False)
        err = np.abs(got - exact)
        assert not (err > tight).any(), (method, dtype, arith, name)
        fin = np.isfinite(plain)
        assert np.all((tight <= plain * (1 + 1e-9))[fin]), (method, dtype, arith, name)


@pytest.mark.parametrize("method,arith,design,gain", [
    ("slerp", "numpy", "random", 1.6), ("slerp", "jax", "random", 1.6), ("phong", "numpy", "random", 1.6),
    ("phong", "numpy", "near_pi", 1.3), ("demoivre", "numpy", "near_pi", 1.25)])
# (Phong under jax carries no symbols for N(t) since 2026-12-25: BallOps.shared, numpy only)
def test_affine_parts_tighten_the_direct_methods(method, arith, design, gain):
    """The median over 40 float32 scanlines (k = 16) of plain / affine bound. The floors were
    set on seed 8200: with the norms alone as symbols, 1.45 for slerp and 1.32 for phong
    (random); with c and theta (the setup's) and Phong's t and N(t) (per sample) too, slerp
    1.86 (numpy) and 1.90 (jax), phong 1.84, random; near pi, phong 1.51 and demoivre 1.42
    (2026-12-25). They are checked on another seed, 8300 (then: slerp 1.89 and 1.92, phong
    1.98 on both designs, demoivre 1.59)."""
    na, nb, light = _design("float32", design, 40, 8300)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tight = analysis.bound(method, na, nb, light, 16, dtype="float32", backend=arith).max(-1)
        plain = analysis.bound(method, na, nb, light, 16, dtype="float32", backend=arith, affine=False).max(-1)
    assert np.median(plain / tight) >= gain


def test_the_bound_is_the_same_on_every_call():
    """The affine parts' radii are summed in the symbols' order of creation, not in a dict's
    order that followed set iteration over the global symbol counter (the same call gave a
    bound in two last bits on alternate calls, and an attribution's bound differed from the
    bound itself)."""
    parts = [samples.corners("float32", d, 4, seed=2991 + i) for i, d in enumerate(samples.CORNERS)]
    na, nb, light = (np.concatenate([p[i] for p in parts]) for i in range(3))
    first = analysis.bound("slerp", na, nb, light, 6, backend="numpy")
    kept = []
    for i in range(5):
        kept.append(np.empty(1000 + 37 * i))      # other allocations between the calls
        assert np.array_equal(analysis.bound("slerp", na, nb, light, 6, backend="numpy"), first), i
