"""shade's checks compiled beside the values (accuracy.checked): the same values, bitwise,
and the same refusals and warnings as the host's checks (shading._checked_on_host)."""

import warnings

import jax
import numpy as np
import pytest

import accuracy
from accuracy import backends, checked, inputs, samples, shading, usability
from accuracy.dtypes import resolve
from accuracy.methods import METHODS

DTYPES = ("float32", "bfloat16", "float64", "float16")
KW = dict(backend="jax", setup="acos", eps=0.0, fallback="constant", view=None, shininess=None, normalize=True)


def _inputs(n=24, seed=3, span=30):
    rng = np.random.default_rng(seed)
    na, nb, light, _ = samples.scanlines(n, seed=seed)
    na = na * np.exp2(rng.integers(-span, span, (n, 1)))      # every row scaled
    return na, nb, light, samples.sphere(rng, n)


def _both(method, na, nb, light, k, **kw):
    """(compiled checks, host checks): the values or the refusal's message."""
    args = dict(KW, **kw)
    res = []
    for on_host in (False, True):
        try:
            cfg, batch, eps, sh, fmt = shading._configure(method, na, nb, light, k, **args, check_values=on_host)
            if on_host:
                res.append(shading._checked_on_host(cfg, batch, eps, sh, fmt, method))
            else:
                got = checked.run(cfg, batch, eps, sh, fmt, method, (-np.inf, np.inf))
                res.append(None if got is None else got[0])
        except ValueError as exc:
            res.append(str(exc))
    return res


def _same(a, b):
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return a == b


# float32 and float16 in the default suite (the scaled-bit path of a 32-bit and a 16-bit
# format); bfloat16 and float64 under slow (each about 20 s of compilation)
@pytest.mark.parametrize("dtype", [d if d in ("float32", "float16") else pytest.param(d, marks=pytest.mark.slow)
                                   for d in DTYPES])
def test_compiled_checks_change_no_value(dtype):
    # every method in every format: scalar k (scaled inputs), per-scanline k, the specular
    # term with a fallback, another setup, inputs taken as given; the program computes the
    # values of the pipeline bitwise
    na, nb, light, view = _inputs(span=2 if resolve(dtype).bits == 16 else 30)
    cases = [(9, {}), (np.arange(1, 25), dict(view=view, shininess=8.0, eps=0.3, fallback="phong"))]
    if dtype == "float32":
        cases += [(16, dict(setup="atan2")), (5, dict(normalize=False))]
    refused = 0
    for m in METHODS:
        for k, kw in cases:
            got, ref = _both(m, na, nb, light, k, dtype=dtype, **kw)
            assert _same(got, ref), (m, dtype, kw.keys())      # the values, or the same refusal
            refused += isinstance(ref, str)
    assert refused <= len(METHODS) // 4             # a few fast-Phong methods overflow float16


def _scale_bits(v, fmt):
    with backends.precision_scope(fmt):
        s, issue = jax.jit(lambda x: checked.scale_bits(x, fmt, True))(v)
        return np.asarray(s), np.asarray(issue)


@pytest.mark.parametrize("dtype", DTYPES)
def test_scale_bits_is_scale_pow2_on_every_kind_of_number(dtype):
    # random bit patterns (subnormals, zeros, infinities, NaNs, every exponent) and plain
    # vectors: where no issue is flagged the scaling is inputs.scale_pow2's bitwise; the
    # flags are exactly the non-finite or zero vectors and the ones a subnormal touches
    fmt = resolve(dtype)
    rng = np.random.default_rng(1)
    bits = rng.integers(0, 2 ** fmt.bits, (4000, 3), dtype=np.uint64).astype(fmt.uint)
    v = bits.view(fmt.np_dtype).copy()
    span = 5 if fmt.bits == 16 else 20
    v[:500] = rng.uniform(0.5, 1.5, (500, 3)) * np.exp2(rng.integers(-span, span, (500, 1)))
    v[500:520] = 0
    v[520:540, 1:] = 0
    scaled, issue = _scale_bits(v, fmt)
    with np.errstate(invalid="ignore"):
        wide = v.astype(np.float64)
    bad = ~np.isfinite(wide).all(-1) | (wide == 0).all(-1)
    np.testing.assert_array_equal((issue & checked.BAD_INPUT) != 0, bad)
    mag = np.abs(wide)
    tiny = np.finfo(fmt.np_dtype).smallest_normal
    with np.errstate(all="ignore"):
        ref = np.where(bad[:, None], 0, inputs.scale_pow2(np.where(bad[:, None], 1, v), fmt))
        sub_in = ((mag < tiny) & (mag > 0)).any(-1)
        sub_out = ((np.abs(ref.astype(np.float64)) < tiny) & (mag > 0)).any(-1)
    ok = ~bad
    np.testing.assert_array_equal(((issue & checked.HOST_SCALE) != 0)[ok], (sub_in | sub_out)[ok])
    plain = ok & (issue == 0)
    assert plain[:500].all() and plain.sum() > 1000
    assert scaled[plain].tobytes() == ref[plain].astype(fmt.np_dtype).tobytes()


@pytest.mark.parametrize("bad", [
    dict(na=[np.nan, 0, 1]), dict(nb=[0, np.inf, 1]), dict(light=[0, 0, 0]),
    dict(na=[0, 0, 1e-30], dtype="float16"),          # rounds to zero in the format
    dict(light=[0, 1e6, 1], dtype="float16"),          # overflows the format
    dict(na=[1e-6, 0, 1e-6], dtype="float16"),         # subnormal: scaled on the host
    dict(na=[1e-40, 0, 0]),                              # subnormal float32
    dict(nb=[-1, 0, 0], na=[1, 0, 0]),                 # opposite normals
    dict(view=[0, -1, 0], light=[0, 1, 0], na=[0, 0, 0], shininess=4.0),   # the zero vector first
    dict(view=[0, -1, 0], light=[0, 1, 0], shininess=4.0),                  # view opposite to light
])
def test_refusals_are_the_hosts(bad):
    bad = dict(bad)
    dtype = bad.pop("dtype", "float32")
    vecs = {"na": np.array([[0, 0, 1.0]] * 5), "nb": np.array([[1, 0, 0.0]] * 5),
            "light": np.array([[0, 0.6, 0.8]] * 5)}
    kw = {"dtype": dtype}
    if "shininess" in bad:
        kw.update(shininess=bad.pop("shininess"), view=np.array([[0, 0, 1.0]] * 5))
    for name, row in bad.items():
        target = kw if name == "view" else vecs
        target[name] = np.array(target[name], float)
        target[name][3] = row
    for m in ("demoivre", "gouraud"):
        got, ref = _both(m, vecs["na"], vecs["nb"], vecs["light"], 6, **kw)
        if got is None:         # sent back to the host's checks: shade gives the host's answer
            try:
                got = shading.shade_terms(m, vecs["na"], vecs["nb"], vecs["light"], 6, **kw)
                got = got.specular if kw.get("view") is not None else got.diffuse
                ref = ref[-1] if kw.get("view") is not None else ref[0]
            except ValueError as exc:
                got = str(exc)
        assert _same(got, ref), (m, got, ref)
        if isinstance(ref, str):
            assert "scanline 3" in ref


def test_non_finite_values_are_refused_and_overflowing_sums_are_not():
    # float16 as given: L.Na = 9e4 overflows, refused at its scanline; float32 values of
    # 1e38 are finite though their row's sum overflows: the row is checked sample by sample
    v = np.array([[0, 0, 300.0]] * 4)
    got, ref = _both("gouraud", v, v, v, 6, dtype="float16", normalize=False)
    assert got == ref and "non-finite diffuse value at scanline 0" in got
    v = np.array([[0, 0, 1e19]] * 4)
    got, ref = _both("gouraud", v, v, v, 8, dtype="float32", normalize=False)
    assert _same(got, ref) and np.isfinite(got).all() and (got > 1e37).all()


def test_the_prefilter_keeps_every_suspect_of_the_host():
    # the compiled program's suspects include every scanline the host's own prefilter picks
    # (near theta = pi here), so the warning looks at the same scanlines
    na, nb, light = (np.concatenate(p) for p in zip(samples.scanlines(200, seed=5)[:3],
                                                     samples.scanlines(50, np.pi - 1e-4, seed=6)[:3]))
    fmt = resolve("float32")
    for m, k in (("demoivre", 1024), ("slerp", 64)):
        usability._WARNED.discard((m, "float32", "jax", k))
        cfg, batch, eps, sh, fmt = shading._configure(m, na, nb, light, k, dtype="float32", **dict(KW),
                                                      check_values=False)
        lo, hi = usability.prefilter(m, fmt, "jax", "acos", 0.0, k)
        _, rows = checked.run(cfg, batch, eps, sh, fmt, m, (lo, hi))
        c_lo, c_hi = usability.usable_cosines(m, "float32", "jax", "acos", k)
        a, b = batch.na.astype(np.float32), batch.nb.astype(np.float32)
        c = (a * b).sum(-1) / np.sqrt((a * a).sum(-1) * (b * b).sum(-1))
        host = np.flatnonzero((c < c_lo + usability.MARGIN) | ((c > c_hi - usability.MARGIN) if c_hi < 1 else False))
        assert host.size and set(host) <= set(rows), m


def test_shade_is_shade_on_the_host(monkeypatch):
    # the public entry point, compiled checks against the same call on the host's checks,
    # the usability warning included
    na, nb, light, _ = _inputs(30, seed=8)
    calls = [("demoivre", 40, {}), ("chebyshev", 64, dict(dtype="bfloat16")), ("phong", np.arange(1, 31), {})]
    fast = []
    for m, k, kw in calls:
        usability._WARNED.clear()
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            fast.append((accuracy.shade(m, na, nb, light, k, **kw), [str(x.message) for x in w]))
    monkeypatch.setattr(checked, "run", lambda *a, **k: None)
    for (m, k, kw), (vals, warned) in zip(calls, fast):
        usability._WARNED.clear()
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            ref = accuracy.shade(m, na, nb, light, k, **kw)
        assert _same(vals, ref) and warned == [str(x.message) for x in w], m
    assert fast[1][1]                  # chebyshev in bfloat16 at k = 64 warns


def test_the_float64_pass_clears_the_false_suspects_and_keeps_the_true_ones(monkeypatch):
    # demoivre in float32 at k = 1024 passes 0.05 only within about 2.5e-5 of pi; the
    # float32 prefilter (a margin of 1e-5 in the cosine) also picks scanlines 0.002 to 0.006
    # from pi. The float64 pass clears those without evaluating a closed form, and keeps
    # every scanline whose exact cosine (mpmath, 60 digits) is outside the usable range
    import mpmath

    m, k = "demoivre", 1024
    c_lo, _ = usability.usable_cosines(m, "float32", "jax", "acos", k)
    gap = float(np.arccos(-c_lo) if c_lo > -1 else 0.0)         # pi - theta at the range's end
    pis = np.concatenate([np.geomspace(2e-3, 6e-3, 20), gap * np.linspace(0.5, 2.0, 41)])
    na, nb, light = (np.concatenate(p) for p in zip(*[samples.scanlines(1, np.pi - d, seed=i)[:3]
                                                       for i, d in enumerate(pis)]))
    a, b = (v.astype(np.float32) for v in (na, nb))
    ctx = mpmath.MPContext()
    ctx.dps = 60
    exact = np.array([float(ctx.fdot(x, y) / (ctx.norm(x) * ctx.norm(y)))
                      for x, y in zip(a.astype(np.float64).tolist(), b.astype(np.float64).tolist())])
    inside = usability._inside(usability._cosine(a, b, resolve("float64")), (c_lo, 1.0), usability.EXACT_MARGIN)
    assert not (inside & (exact <= c_lo)).any()               # never clears a true suspect
    assert inside[:20].all()                                   # the far ones are cleared
    calls = []
    real = samples.rounded_theta
    monkeypatch.setattr(samples, "rounded_theta", lambda *x: calls.append(len(x[0])) or real(*x))
    usability._WARNED.discard((m, "float32", "jax", k))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        accuracy.shade(m, na[:20], nb[:20], light[:20], k)     # only false suspects: no bound evaluated
    assert calls == []
    with pytest.warns(usability.UnusableWarning, match="demoivre in float32"):
        accuracy.shade(m, na, nb, light, k)
    assert calls and calls[0] == int((~inside).sum())


@pytest.mark.parametrize("dtype,scale", [("float32", 1e-25), ("float32", 1e-12), ("float32", 1e10), ("float32", 1e25),
                                         ("float64", 3.16e-160), ("float64", 1e100), ("float64", 1e160)])
def test_tiny_and_huge_normals_past_the_usable_range_warn(dtype, scale):
    # their cosine's squares, or the product of the squared norms, under- or overflow
    # unscaled (NaN, zero, or a wrong cosine): judged on scaled copies they are suspects
    m, k = ("demoivre", 1024) if dtype == "float32" else ("bishop-weimer", 1024)
    c_lo, _ = usability.usable_cosines(m, dtype, "numpy", "acos", k)
    gap = float(np.arccos(-c_lo))
    na, nb, light = samples.scanlines(1, np.pi - gap / 2, seed=11)[:3]
    for backend in ("numpy", "jax"):
        usability._WARNED.discard((m, dtype, backend, k))
        with pytest.warns(usability.UnusableWarning, match=f"{m} in {dtype}"):
            accuracy.shade(m, na * scale, nb * scale, light, k, dtype=dtype, backend=backend)
