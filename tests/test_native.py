"""The native recurrence kernels (accuracy.native) give the XLA loop's values, bitwise.

The kernels write each step's fused multiply-adds out by hand (recur.cc); these tests
are what makes that claim true on this machine: every kernel, float32, float64,
bfloat16 and (with AVX512-FP16) float16, shapes that fill and do not fill the SIMD lanes
and tiles, both channels, subnormal and large inputs, under vmap - against the same
pipeline with ``ACCURACY_NATIVE=0``.
"""

import json
import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import accuracy
from accuracy import backends, methods, native

KERNELS = tuple(native.METHODS)      # the registered methods with a kernel
HAS_F16 = "float16" in native.dtypes()
NATIVE_FLOATS = (jnp.float32,) + ((jnp.float16,) if HAS_F16 else ())

pytestmark = pytest.mark.skipif(native.compiler() is None or native.unsupported_cpu() is not None,
                                reason=f"no kernels here: {native.unsupported_cpu() or 'no C++ compiler'}")


def _scanlines(S, seed, spread=0.3):
    rng = np.random.default_rng(seed)
    na = rng.normal(size=(S, 3))
    nb = na + rng.normal(scale=spread, size=(S, 3))
    return na, nb, rng.normal(size=(S, 3)), rng.normal(size=(S, 3))


def _both(monkeypatch, method, na, nb, light, k, view=None, **kw):
    """(native, XLA loop) shade_terms of the same inputs."""
    kw = dict(kw, view=view, shininess=None if view is None else 16.0)
    monkeypatch.setenv("ACCURACY_NATIVE", "1")
    a = accuracy.shade_terms(method, na, nb, light, k, **kw)
    monkeypatch.setenv("ACCURACY_NATIVE", "0")
    b = accuracy.shade_terms(method, na, nb, light, k, **kw)
    return a, b


def test_the_kernels_build_and_load():
    assert native.available(), native.describe()
    d = native.describe()
    assert d["native"] and d["library"].startswith("recur-") and "-ffp-contract=off" in d["flags"]


@pytest.mark.parametrize("method", KERNELS)
@pytest.mark.parametrize("dtype,S,k", [("float32", 1, 3), ("float32", 15, 16), ("float32", 16, 17),
                                       ("float32", 33, 64), ("float32", 257, 1024), ("float32", 100, 1023), ("float64", 9, 16), ("float64", 70, 300),
                                       ("float16", 1, 3), ("float16", 16, 17), ("float16", 31, 33),
                                       ("float16", 32, 64), ("float16", 100, 1024),
                                       ("bfloat16", 16, 17), ("bfloat16", 40, 100)])
def test_bitwise_equal_to_the_xla_loop(monkeypatch, method, dtype, S, k):
    # S around the 16- (float32) and 8-lane (float64) blocks, k + 1 around the 16- and
    # 8-step tiles; k = 1024 and 1023 take the strided-rows and the aligned-lines paths
    # (recur.cc, row_step)
    if dtype == "float16" and not HAS_F16:     # both sides would be the XLA loop
        pytest.skip("no float16 kernels on this CPU")
    na, nb, light, view = _scanlines(S, seed=S * 7 + k)
    a, b = _both(monkeypatch, method, na, nb, light, k, view=view, dtype=dtype)
    np.testing.assert_array_equal(a.diffuse, b.diffuse)
    np.testing.assert_array_equal(a.specular, b.specular)


@pytest.mark.parametrize("method", KERNELS)
def test_batches_per_scanline_k_and_fallback(monkeypatch, method):
    na, nb, light, _ = _scanlines(60, seed=3)
    shape = (3, 20, 3)
    k = np.random.default_rng(4).integers(3, 90, size=60)
    a, b = _both(monkeypatch, method, na.reshape(shape), nb.reshape(shape), light.reshape(shape),
                 k.reshape(3, 20), dtype="float32", eps=0.05, fallback="phong")
    np.testing.assert_array_equal(a.diffuse, b.diffuse)


@pytest.mark.parametrize("dtype", ["float32", "float16"])
@pytest.mark.parametrize("method", KERNELS)
def test_small_k_within_a_few_ulps(monkeypatch, method, dtype):
    """k = 1, 2: XLA inlines a loop of one step (or none) into its neighbours and picks
    other fused multiply-adds there; the kernel keeps the same ones at every k."""
    if dtype == "float16" and not HAS_F16:
        pytest.skip("no float16 kernels on this CPU")
    na, nb, light, _ = _scanlines(40, seed=5)
    eps = float(np.finfo(dtype).eps)
    for k in (1, 2):
        a, b = _both(monkeypatch, method, na, nb, light, k, dtype=dtype)
        np.testing.assert_allclose(a.diffuse.astype(np.float64), b.diffuse.astype(np.float64),
                                   rtol=0, atol=native.AGREEMENT_ULPS["small_k"] * eps)


def _kernel_inputs(method, wa, wt, phi, dtype):
    """The kernel's parameters as the method computes them, for a direct call: in the
    pipeline's shapes (weights (C, S) with C = 1 channel, angles (S,))."""
    c, s, h = np.cos(phi), np.sin(phi), np.sin(phi / 2)
    f = {"cos_phi": c, "sin_phi": s, "sin_half_phi": h, "wa": np.reshape(wa, (1, -1)),
         "wt": np.reshape(wt, (1, -1))}
    m = methods.resolve(method)
    return [jnp.asarray(f[name], dtype) for name in m.inputs]


def _direct(method, args, steps, native_):
    m = methods.resolve(method)
    bk = backends.jax_backend(native=native_)
    return np.asarray(jax.jit(lambda *a: m.kernel(*a, steps, bk=bk, fmt=None))(*args))


@given(st.sampled_from(KERNELS), st.sampled_from(NATIVE_FLOATS), st.integers(1, 40),
       st.integers(3, 70), st.floats(1e-6, 3.0), st.integers(0, 2 ** 31 - 1))
def test_property_kernels_match_on_random_rows(method, dtype, rows, steps, max_phi, seed):
    rng = np.random.default_rng(seed)
    wa, wt = rng.uniform(-1, 1, (2, rows))
    phi = rng.uniform(0, max_phi, rows)
    args = _kernel_inputs(method, wa, wt, phi, dtype)
    got, want = _direct(method, args, steps, True), _direct(method, args, steps, False)
    if method == "demoivre-blocked" and rows == 1:     # XLA's own exception (see below)
        _within_ulps(got[0], want[0], wa, wt, dtype, BLOCKED_ULPS)
    elif method == "demoivre-prefix" and steps <= 4:   # XLA without AVX-512 (native.AGREEMENT_ULPS)
        _within_ulps(got, want, wa, wt, dtype, native.AGREEMENT_ULPS["small_k"])
    else:
        np.testing.assert_array_equal(got, want)


@given(st.sampled_from(KERNELS), st.integers(1, 40), st.integers(3, 70),
       st.floats(1e-6, 3.0), st.integers(0, 2 ** 31 - 1))
def test_property_bfloat16_every_operation_rounded(method, rows, steps, max_phi, seed):
    """XLA's bfloat16 rounds after every operation; so does the kernel, and so does numpy."""
    rng = np.random.default_rng(seed)
    wa, wt = rng.uniform(-1, 1, (2, rows))
    args = _kernel_inputs(method, wa, wt, rng.uniform(0, max_phi, rows), jnp.bfloat16)
    got = _direct(method, args, steps, True)
    np.testing.assert_array_equal(got, _direct(method, args, steps, False))
    m = methods.resolve(method)
    with np.errstate(all="ignore"):
        ref = m.kernel(*[np.asarray(a) for a in args], steps, bk=backends.numpy_backend(), fmt=None)
    np.testing.assert_array_equal(got, np.asarray(ref))


@pytest.mark.parametrize("method", ["gouraud", "phong"])
def test_xla_bfloat16_is_every_operation_rounded(method):
    """The kernels' bfloat16 model (BF in recur.cc) for the whole of a pipeline without
    transcendental functions: jax-jit equals the numpy backend bitwise."""
    na, nb, light, view = _scanlines(200, seed=12)
    a = accuracy.shade_terms(method, na, nb, light, 40, dtype="bfloat16", view=view, shininess=8.0)
    b = accuracy.shade_terms(method, na, nb, light, 40, dtype="bfloat16", view=view, shininess=8.0,
                             backend="numpy")
    np.testing.assert_array_equal(a.diffuse, b.diffuse)
    np.testing.assert_array_equal(a.specular, b.specular)


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.bfloat16] + ([jnp.float16] if HAS_F16 else []))
@pytest.mark.parametrize("method", KERNELS)
def test_subnormal_and_large_values(method, dtype):
    # float32's subnormals and overflow, then float16's (below 6.1e-5; max 65504)
    wa = np.array([1e-40, -3e-39, 1e-45, 3e38, -3e38, 0.0, 1.0, -1.0, 3e-5, -6e-8, 6e4] * 3)
    wt = np.array([1e-39, 2e-40, -1e-45, 1e38, 3e38, 1e-30, 0.0, 1e-40, 1e-6, 4e-5, 6.5e4] * 3)
    phi = np.linspace(1e-7, 2.5, wa.size)
    with np.errstate(over="ignore"):
        args = _kernel_inputs(method, wa, wt, phi, dtype)
    a, b = _direct(method, args, 40, True), _direct(method, args, 40, False)
    np.testing.assert_array_equal(a, b)       # equal also where both overflowed to inf


def test_float64_under_x64():
    with jax.enable_x64(True):
        rng = np.random.default_rng(9)
        args = _kernel_inputs("demoivre", *rng.uniform(-1, 1, (2, 50)), rng.uniform(0, 0.1, 50), jnp.float64)
        a, b = _direct("demoivre", args, 200, True), _direct("demoivre", args, 200, False)
    assert a.dtype == np.float64
    np.testing.assert_array_equal(a, b)


def test_vmap_adds_batch_axes():
    rng = np.random.default_rng(11)
    wa, wt, c, s = (jnp.asarray(rng.uniform(-1, 1, (4, 19)), jnp.float32) for _ in range(4))
    batched = jax.jit(jax.vmap(lambda *p: native.call("demoivre", p, 33)))(wa, wt, c, s)
    one_by_one = [native.call("demoivre", (wa[i], wt[i], c[i], s[i]), 33) for i in range(4)]
    assert batched.shape == (4, 19, 34)
    np.testing.assert_array_equal(np.asarray(batched), np.stack([np.asarray(o) for o in one_by_one]))


def test_the_methods_with_kernels_are_the_recurrences():
    assert set(native.METHODS.values()) == set(native.KERNELS)
    assert set(native.METHODS) == {m for m, v in methods.METHODS.items() if v.recurrence}


BLOCKED_ULPS = native.AGREEMENT_ULPS["blocked_shape"]


def _within_ulps(got, want, wa, wt, dtype, n):
    """|got - want| <= n ulps of the weights' scale, row by row."""
    ulp = float(jnp.finfo(dtype).eps) * (np.abs(wa) + np.abs(wt))[:, None]
    assert np.all(np.abs(got.astype(np.float64) - want.astype(np.float64)) <= n * ulp)


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.bfloat16])
@pytest.mark.parametrize("steps", [5, 16, 17, 40, 1024])
@pytest.mark.parametrize("rows", [1, 64])
def test_blocked_where_xla_depends_on_the_shape(dtype, steps, rows):
    """XLA's fused multiply-adds in demoivre-blocked's block product depend on the
    weights' shape: for (C, S) with C S > 1 it fuses the second product of Im(W_m P_j),
    and the kernel is its values bitwise (the tests above); for 1-D weights (S,), and for
    a lone single-channel row (1, 1), it fuses others, so its values differ from its own
    batched ones by an ulp. The kernel's values do not depend on the shape, and stay
    within two ulps of the weights' scale of XLA's there."""
    rng = np.random.default_rng(steps)
    wa, wt = rng.uniform(-1, 1, (2, rows))
    args = _kernel_inputs("demoivre-blocked", wa, wt, rng.uniform(0, 0.3, rows), dtype)
    flat = [a[0] if a.ndim == 2 else a for a in args]
    native_2d, native_1d = (_direct("demoivre-blocked", a, steps, True) for a in (args, flat))
    np.testing.assert_array_equal(native_1d, native_2d[0])
    _within_ulps(native_1d, _direct("demoivre-blocked", flat, steps, False), wa, wt, dtype, BLOCKED_ULPS)
    if rows == 1:
        _within_ulps(native_2d[0], _direct("demoivre-blocked", args, steps, False)[0], wa, wt, dtype,
                     BLOCKED_ULPS)


def test_blocked_lone_scanline_within_ulps(monkeypatch):
    """Through the pipeline, the lone single-channel scanline: weights (1, 1), whose
    scale |wa| + |wt| is at most 2 (unit vectors)."""
    for k in (3, 17, 100):
        na, nb, light, _ = _scanlines(1, seed=k)
        a, b = _both(monkeypatch, "demoivre-blocked", na, nb, light, k, dtype="float32")
        np.testing.assert_allclose(a.diffuse, b.diffuse, rtol=0, atol=2 * BLOCKED_ULPS * 2.0 ** -23)


def test_float16_only_where_the_cpu_computes_it():
    """XLA computes float16 natively on a CPU with AVX512-FP16 (single-rounding float16
    fused multiply-adds), and the kernels are built for it there; elsewhere XLA's float16
    is not that arithmetic, so the XLA loop runs."""
    # (a compiler without AVX512-FP16 leaves float16 out even on such a CPU)
    assert not HAS_F16 or "avx512_fp16" in native._cpu_signature().split()
    y = jnp.ones(5, jnp.float16)
    got = native.call("chebyshev", (y, y, y), 8)
    assert (got is None) != HAS_F16
    if HAS_F16:
        assert got.dtype == jnp.float16 and got.shape == (5, 9)


def test_bad_calls():
    x = jnp.ones(5, jnp.bfloat16)
    with pytest.raises(ValueError, match="chebyshev: 3 parameters"):
        native.call("chebyshev", (x, x), 8)


def test_environment_switches_them_off(monkeypatch):
    monkeypatch.setenv("ACCURACY_NATIVE", "0")
    assert not native.wanted() and native.describe() == {"native": False, "reason": "ACCURACY_NATIVE=0"}
    assert backends.resolve("jax").native("demoivre", (), 3) is None
    monkeypatch.setenv("ACCURACY_NATIVE", "1")
    assert native.wanted()


def test_build_is_cached_keyed_by_its_target_and_reports_failure(tmp_path):
    """One build (the slow part), in a process with another target: ``ACCURACY_NATIVE_MARCH``
    (read at import) is the kernels' ``-march=`` and, being in FLAGS, in the build key, so
    they build apart from this process's, and without float16 whatever the CPU (a baseline
    target stands in for a CPU without AVX512-FP16); a second build finds the library and
    leaves it as it is, and no temporary is left behind."""
    march = "haswell" if native.MARCH != "haswell" else "x86-64"
    code = ("import json, os; from accuracy import native; p = native.build(); t = os.stat(p).st_mtime_ns; "
            "again = native.build() == p and os.stat(p).st_mtime_ns == t; "
            "print(json.dumps([native.FLAGS, p.name, again, native.dtypes()]))")
    env = dict(os.environ, ACCURACY_NATIVE_MARCH=march, ACCURACY_CACHE=str(tmp_path))
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    flags, name, again, dtypes = json.loads(res.stdout.splitlines()[-1])
    assert f"-march={march}" in flags and f"-march={native.MARCH}" in native.FLAGS
    assert again and [q.name for q in tmp_path.iterdir()] == [name]      # no temporary left behind
    assert name != native.build().name
    assert tuple(dtypes) == native.DTYPES       # float32, float64, bfloat16; no float16
    with pytest.raises(RuntimeError, match="failed"):
        native.build(cache=tmp_path / "other", cxx="/bin/false")
    assert not list((tmp_path / "other").iterdir())


@pytest.mark.parametrize("native_on", ["1", "0"])
@pytest.mark.parametrize("method,kw", [
    ("demoivre", {}), ("demoivre", dict(eps=1e-2, fallback="phong")), ("chebyshev", dict(setup="halving:3")),
    ("demoivre-blocked", dict(eps=1e-2, fallback="gouraud")), ("slerp", {}), ("phong", {}), ("gouraud", {}),
    ("reinsch", dict(view=True)), ("demoivre-prefix", dict(eps=1e-2))])
def test_flags_beside_the_values_change_no_value(monkeypatch, native_on, method, kw):
    # shading._jitted computes the flags in the values' own program: the values are those of
    # the channels compiled alone, bitwise, and no copy of the whole output is added
    from accuracy import shading

    monkeypatch.setenv("ACCURACY_NATIVE", native_on)
    rng = np.random.default_rng(9)
    theta = np.exp(rng.uniform(np.log(1e-3), np.log(3.0), 40))
    na, nb, light, _ = accuracy.samples.scanlines(40, theta, seed=9)
    view = rng.normal(size=(40, 3))
    kw = dict(kw)
    if kw.pop("view", False):
        kw.update(view=view, shininess=16.0)
    for k in (7, rng.integers(1, 40, 40)):
        cfg, batch, eps, shininess, fmt = shading._configure(
            method, na, nb, light, k, dtype="float32", backend="jax", setup=kw.get("setup", "acos"),
            eps=kw.get("eps", 0.0), fallback=kw.get("fallback", "constant"), view=kw.get("view"),
            shininess=kw.get("shininess"), normalize=True)
        args = shading._arguments(cfg, batch, fmt) + (eps, shininess)
        alone = jax.jit(lambda *a: shading.compute(cfg, *a)[0])
        out, flags = shading._jitted(cfg)(*args)
        assert np.asarray(out).tobytes() == np.asarray(alone(*args)).tobytes()
        np.testing.assert_array_equal(flags, jax.jit(lambda *a: shading.compute(cfg, *a)[1])(*args))
        shape = "f32[" + ",".join(map(str, np.shape(out))) + "]"
        moves = lambda f: sum(f"= {shape}" in ln and (" copy(" in ln or "transpose(" in ln)  # noqa: E731
                              for ln in f.lower(*args).compile().as_text().splitlines())
        assert moves(shading._jitted(cfg)) <= moves(alone)      # the XLA loop has its own
