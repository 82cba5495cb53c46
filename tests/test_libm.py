"""The measured errors of the library functions (accuracy.libm, accuracy/data/libm_errors.json).

- the data covers every library function the setups and kernels call, in every format and
  both backends, and each record's declared bound is at least what was measured;
- a fresh seeded sample, not the one the data was built from, never exceeds the declared
  bound (the "checked on inputs it was not tuned on" rule);
- the exhaustive records counted every input of their domain;
- the float64 screen of the atan2 grid finds the same worst case as mpmath on every pair,
  and so does the float32 screen on windows of every argument;
- a record's tight bound applies only to the implementation it was measured on.
"""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from accuracy import libm
from accuracy.dtypes import DTYPES, resolve

ROOT = Path(libm.__file__).resolve().parent.parent      # the package: accuracy/
FRESH_SEED = 20240611          # not the seed (0) the data was measured with
FRESH_SAMPLES = 384


@pytest.fixture(scope="module")
def data():
    return json.loads(libm.DATA.read_text())


def _records(meas):
    return {(r["function"], r["dtype"], r["backend"]): r for r in meas["records"]}


def _every_record(data):
    return [r for meas in libm.measurements(data) for r in meas["records"]]


def test_functions_are_those_the_pipeline_calls():
    """Every elementary function the setups and kernels call on arrays is measured."""
    names = {"acos": "acos", "arccos": "acos", "asin": "asin", "arcsin": "asin", "atan2": "atan2",
             "arctan2": "atan2", "cos": "cos", "sin": "sin", "sqrt": "sqrt", "exp": "exp", "log": "log",
             "tan": "tan", "arctan": "atan", "hypot": "hypot"}
    pattern = re.compile(r"\b(?:ops|xp|jnp|np)\.(" + "|".join(names) + r")\(")
    # the closed-form bounds (methods/_bound.py, each method's trailing ``bound_terms``) are
    # float64 formulas about the kernels, not calls the kernels make
    sources = [ROOT / "setup.py", ROOT / "shading.py"] + sorted(
        p for p in (ROOT / "methods").glob("*.py") if p.name != "_bound.py")
    called = {names[m] for p in sources for m in pattern.findall(p.read_text().split("\ndef bound_terms")[0])}
    assert called, "no library calls found: the pattern is stale"
    assert called <= set(libm.FUNCTIONS), f"called but not measured: {called - set(libm.FUNCTIONS)}"
    assert {"acos", "atan2", "cos", "sin", "sqrt"} <= called
    # the Blinn term's power (``x ** shininess``: numpy.power, lax.pow)
    assert "** shininess" in (ROOT / "shading.py").read_text() and "pow" in libm.FUNCTIONS


# the functions every machine's measurement holds (the diffuse pipeline's); a function added
# later (pow, the specular power: 2026-12-25) is measured on the machines it was added on, and
# elsewhere an analysis takes its documented worst case + 1 ulp (``libm.declared_ulps``)
DIFFUSE = ("acos", "atan2", "cos", "sin", "sqrt")


def test_data_covers_every_function_format_and_backend(data):
    assert data["schema"] == 2 and data["unit"] and data["bound"]
    want = {(f, d, b) for f in DIFFUSE for d in DTYPES for b in libm.BACKENDS}
    every = {(f, d, b) for f, fn in libm.FUNCTIONS.items() for d in DTYPES for b in fn.backends}
    assert every <= {k for meas in libm.measurements(data) for k in _records(meas)}, "a function nobody measured"
    impls = []
    for meas in libm.measurements(data):
        recs = _records(meas)
        assert want <= set(recs), f"missing: {sorted(want - set(recs))}"
        # a machine's measurement holds a function in every format and backend, or not at all
        for f in libm.FUNCTIONS:
            have = {k for k in recs if k[0] == f}
            assert not have or have == {k for k in every if k[0] == f}, f"{f}: part of the formats"
        assert len(meas["records"]) == len(recs), "duplicate records"
        for key in ("machine", "date", "records", "config", "generated_by"):
            assert key in meas
        for k in ("numpy", "jax", "jaxlib", "ml_dtypes", "mpmath"):
            assert meas["machine"]["versions"].get(k), k
        assert "cpu_flags" in meas["machine"]
        impls.append({k: r["implementation"] for k, r in recs.items()})
    # one measurement a machine: no two made on the same implementations
    for i, a in enumerate(impls):
        for b in impls[i + 1:]:
            assert any(a[k] != b[k] for k in want), "two measurements of the same implementations"


def test_declared_at_least_measured(data):
    for r in _every_record(data):
        key = (r["function"], r["dtype"], r["backend"])
        assert r["declared_ulps"] >= r["max_ulps_normal"], key
        assert r["declared_ulps"] >= 0.5, key            # nothing beats correct rounding
        # the floor covers what the subnormal class needs beyond the measured normal worst
        assert r["declared_abs_floor"] >= r["subnormal_excess"], key
        applied = [x["ulps"] for x in r["literature"] if x.get("applies", True)]
        if applied and not r["exhaustive"]:
            assert r["declared_ulps"] >= max(applied), key
        guaranteed = any(x.get("guarantee") for x in r["literature"])
        if not r["exhaustive"] and not guaranteed:
            assert r["declared_ulps"] >= r["max_ulps_normal"] + libm.SAMPLED_MARGIN, key
        # another implementation (numpy dispatch, C library, jaxlib) gets every documented
        # worst case and the sampling margin
        # (every path: each documented worst case numpy or XLA may run, not only this one's)
        every = max([x["ulps"] for x in libm.every_path(*key)], default=0.0)
        assert every >= max([x["ulps"] for x in r["literature"]], default=0.0), key
        floor = every if guaranteed else max(every, r["max_ulps_normal"]) + libm.SAMPLED_MARGIN
        assert r["declared_ulps_elsewhere"] >= max(floor, r["declared_ulps"]), key
        assert r["implementation"], key
        assert r["method"] and r["domain"] and r["n_inputs"] > 0, key
        assert r["max_abs_error"] >= 0 and math.isfinite(r["max_abs_error"]), key


def test_sampled_functions_are_sampled_with_their_size(data):
    """pow (the specular power): no grid covers its exponent's range, so every format is a
    seeded sample, 2^18 pairs in the 16-bit formats."""
    recs = [r for r in _every_record(data) if r["function"] in libm.SAMPLED]
    assert recs and all(not r["exhaustive"] and r["seed"] is not None for r in recs)
    for r in recs:
        if r["dtype"] in libm.EXHAUSTIVE:
            assert r["n_inputs"] == libm.SAMPLES_SAMPLED_16BIT, (r["dtype"], r["backend"])


def test_exhaustive_where_promised(data):
    for r in _every_record(data):
        promised = ((r["dtype"] in libm.EXHAUSTIVE and r["function"] not in libm.SAMPLED)
                    or (r["dtype"] == "float32" and r["function"] in libm.EXHAUSTIVE_FLOAT32))
        assert r["exhaustive"] == promised, (r["function"], r["dtype"], r["backend"])
        if r["dtype"] == "float32" and promised:
            # every float32 of the domain, -0 included: the patterns 0 .. bits(1.0) of each
            # sign for [-1, 1], 0 .. bits(4.0) for [-4, 4]; rsqrt's (0, max finite]: 1 .. 0x7F7FFFFF
            n = {"acos": 2 * (0x3F800000 + 1), "cos": 2 * (0x40800000 + 1), "sin": 2 * (0x40800000 + 1),
                 "rsqrt": 0x7F7FFFFF}[r["function"]]
            assert r["n_inputs"] == n, (r["function"], r["backend"], r["n_inputs"])


def test_declared_depends_on_the_implementation(monkeypatch):
    """The measured implementation's bound here, the documented worst cases elsewhere."""
    from accuracy.libm import _declared

    rec = libm.record("cos", "float32", "numpy")
    every = _declared._load()[("cos", "float32", "numpy")]
    elsewhere = max(r["declared_ulps_elsewhere"] for r in every)
    here = libm.declared_ulps("cos", "float32", "numpy")
    same = rec["implementation"] == libm.implementation("cos", "float32", "numpy")
    assert same == libm.measured_here("cos", "float32", "numpy")
    assert here == (rec["declared_ulps"] if same else elsewhere)
    monkeypatch.setattr(_declared, "_implementation", lambda *a: (("numpy", "another"),))
    assert libm.declared_ulps("cos", "float32", "numpy") == elsewhere
    monkeypatch.setattr(_declared, "_implementation", lambda *a: None)        # cannot be told
    assert libm.declared_ulps("cos", "float32", "numpy") == elsewhere
    # SVML's documented 4 ulps (numpy's AVX-512 loops) bound it on another CPU
    assert rec["declared_ulps_elsewhere"] >= 4.0 + libm.SAMPLED_MARGIN
    # each measurement's own bound where its implementation runs
    for r in every:
        monkeypatch.setattr(_declared, "_implementation", lambda *a, r=r: tuple(r["implementation"].items()))
        assert libm.record("cos", "float32", "numpy") is r
        assert libm.declared_ulps("cos", "float32", "numpy") == r["declared_ulps"]
        assert libm.declared_abs_floor("cos", "float32", "numpy") == r["declared_abs_floor"]


def _measure_libm():
    import importlib.util
    import sys

    path = ROOT.parent / "experiments" / "measure_libm.py"
    spec = importlib.util.spec_from_file_location("measure_libm", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["measure_libm"] = mod          # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_measurements_merge_by_implementation():
    """A new machine's measurement is appended; the same machine's replaces its records (all
    of them, or a partial run's); a schema-1 file reads as one measurement."""
    ml = _measure_libm()

    def meas(impl, fns, value, date="d", dtypes=DTYPES, backends=libm.BACKENDS):
        recs = [{"function": f, "dtype": d, "backend": b, "implementation": {"cpu": impl} if impl else None,
                 "max_ulps_normal": value} for f in fns for d in dtypes for b in backends
                if b in libm.FUNCTIONS[f].backends]
        return {"date": date, "config": {}, "seconds": 1.0, "machine": {"cpu": impl or "?"}, "records": recs}

    every = list(libm.FUNCTIONS)
    a = meas("avx2", every, 1.0)
    old = {"schema": 1, "unit": "u", "bound": "b", **a}
    assert libm.measurements(old) == [a]
    two = ml.merge(old, meas("avx512", every, 2.0))
    assert [m["machine"]["cpu"] for m in two["measurements"]] == ["avx2", "avx512"] and two["schema"] == 2
    # the same implementations, every record: replaced
    again = ml.merge(two, meas("avx512", every, 3.0, date="e"))
    assert len(again["measurements"]) == 2 and again["measurements"][1]["date"] == "e"
    assert {r["max_ulps_normal"] for r in again["measurements"][1]["records"]} == {3.0}
    # a partial run: its records replaced, the rest kept, the update noted
    part = ml.merge(again, meas("avx512", ["cos"], 4.0, date="f", dtypes=["float32"]))
    m = part["measurements"][1]
    got = {(r["function"], r["dtype"], r["backend"]): r["max_ulps_normal"] for r in m["records"]}
    assert got[("cos", "float32", "numpy")] == got[("cos", "float32", "jax")] == 4.0
    assert got[("acos", "float32", "numpy")] == got[("cos", "float16", "jax")] == 3.0
    assert m["date"] == "e" and m["partial_updates"][0]["date"] == "f"
    assert part["measurements"][0] == a
    # an implementation that cannot be told (None) is no evidence of the same machine; and a
    # new machine's measurement must be whole
    unknown = ml.merge(again, meas(None, every, 6.0))
    assert len(unknown["measurements"]) == 3
    with pytest.raises(ValueError, match="partial run"):
        ml.merge(again, meas("arm64", ["cos"], 7.0))
    # a function measured for the first time on a machine (rsqrt, jax only): its records
    # join that machine's measurement, told by the jax records of the same format
    before = {**again, "measurements": [dict(m, records=[r for r in m["records"] if r["function"] != "rsqrt"])
                                        for m in again["measurements"]]}
    joined = ml.merge(before, meas("avx512", ["rsqrt"], 8.0, dtypes=["float32"]))
    assert len(joined["measurements"]) == 2
    assert ("rsqrt", "float32", "jax") in {(r["function"], r["dtype"], r["backend"])
                                            for r in joined["measurements"][1]["records"]}
    with pytest.raises(ValueError, match="partial run"):
        ml.merge(before, meas("arm64", ["rsqrt"], 8.0, dtypes=["float32"]))


@pytest.mark.parametrize("function", ["acos", "cos", "sin"])
def test_jax_does_not_fuse_a_library_call(function):
    """The exhaustive jax float32 records are of the function jitted alone, declared with no
    margin for a fused last rounding: XLA calls these as opaque library functions, so the
    function inside an expression (a multiply-add after it, a sum, an FMA with it as the
    addend) is bitwise the function alone, on a fresh sample of its domain."""
    import jax
    import jax.numpy as jnp

    rng = np.random.default_rng(FRESH_SEED)
    f = libm.FUNCTIONS[function]
    x = rng.uniform(f.args[0].lo, f.args[0].hi, 1 << 16).astype(np.float32)
    y = rng.uniform(-2, 2, x.size).astype(np.float32)
    g = getattr(jnp, f.ufunc)
    alone = jax.jit(g)(x)                     # the function's value, rounded and stored
    for rest in (lambda v, b: v * b + b, lambda v, b: v + b, lambda v, b: b * b + v):
        fused = np.asarray(jax.jit(lambda a, b: rest(g(a), b))(x, y))
        apart = np.asarray(jax.jit(rest)(alone, y))      # the same rest, the same contractions
        assert np.array_equal(fused, apart), (function, int((fused != apart).sum()))


@pytest.mark.parametrize("function,window", [("cos", (0.7, 0.70003)), ("acos", (-1.0, -0.99998)),
                                             ("sin", (-3e-44, 2e-44)), ("acos", (1.1752e-38, 1.1756e-38))])
def test_float32_screen_matches_mpmath(function, window):
    """The float32 screen (every argument by bit pattern, the float64 function bracketing
    the error, the candidates refined exactly) finds what evaluating every argument of a
    window exactly finds: normal, subnormal and the subnormal excess."""
    fmt = resolve("float32")
    evs = [("numpy", "contiguous"), ("numpy", "strided"), ("jax", "jit")]
    parts, meta = libm._bits_measure(function, fmt, evs, chunk=1 << 10, window=window)
    f = libm.FUNCTIONS[function]
    pats = np.concatenate([np.arange(a, b + 1, dtype=np.int64) for a, b in libm.grid._bit_ranges(*window)])
    x = pats.astype(np.uint32).view(np.float32)
    x = x[f.in_domain((x,), fmt) & (x >= window[0]) & (x <= window[1])]
    assert meta["n_inputs"] == x.size > 10
    ex_hi, ex_lo, ex = libm.exact(function, fmt, (x,))
    for ev in evs:
        direct = libm._summarize(f, fmt, (x,), libm.evaluate(function, fmt, ev[0], (x,), ev[1]), ex_hi, ex_lo, ex)
        unrefined = (parts[ev]["unrefined_upper"] or {}).values()
        for key in ("max_ulps_normal", "max_abs_error", "subnormal_max_ulps", "n_normal", "n_subnormal"):
            got, want = parts[ev][key], direct[key]
            # exact, or (ties past the cap) raised to the largest upper bound not refined
            assert got == pytest.approx(want, rel=1e-12, abs=1e-300) or (got >= want and got in unrefined), (ev, key)
        assert parts[ev]["subnormal_excess"] == pytest.approx(direct["subnormal_excess"], rel=1e-9, abs=1e-30)


def _count_in_domain(rec, dtype):
    """Count the finite values (pairs, for atan2) of a 16-bit format in the record's domain,
    from the bit patterns, independently of accuracy.libm."""
    fmt = resolve(dtype)
    with np.errstate(invalid="ignore"):
        v = np.arange(1 << 16, dtype=np.uint32).astype(np.uint16).view(fmt.np_dtype).astype(np.float64)
    cols = []
    for a in rec["domain"]["arguments"]:
        hi = math.inf if a["hi"] == "max finite" else a["hi"]
        keep = np.isfinite(v) & (v >= a["lo"]) & (v <= hi)
        if not a["negative_zero"]:
            keep &= ~((v == 0) & np.signbit(v))
        cols.append(v[keep])
    if len(cols) == 1:
        return cols[0].size
    assert rec["domain"]["constraint"] == "y^2 + x^2 >= 0.25"
    y2, x2 = np.sort(cols[0] ** 2), np.sort(cols[1] ** 2)
    # for each y, the x with x^2 >= 1/4 - y^2 (squares of 16-bit values are exact in float64)
    return int((x2.size - np.searchsorted(x2, 0.25 - y2, side="left")).sum())


@pytest.mark.parametrize("dtype", ["float16", "bfloat16"])
def test_exhaustive_counts(data, dtype):
    for r in _every_record(data):
        if r["dtype"] == dtype and r["exhaustive"]:
            assert r["n_inputs"] == _count_in_domain(r, dtype), (r["function"], r["backend"])


def test_known_answers(data):
    for meas in libm.measurements(data):
        _known_answers(_records(meas))


def _known_answers(recs):
    for d in DTYPES:
        # IEEE square root is correctly rounded (the exact 0.5 is a tie, never attained)
        assert recs[("sqrt", d, "numpy")]["max_ulps"] <= 0.5, d
        assert recs[("sqrt", d, "jax")]["max_ulps_normal"] <= 0.5, d
    for f in libm.FUNCTIONS:
        # bfloat16 by ml_dtypes: the float32 libm function, rounded once
        if (f, "bfloat16", "numpy") in recs:
            assert recs[(f, "bfloat16", "numpy")]["max_ulps_normal"] < 0.5 + 2.0 ** -12, f


def _fresh_check(function, dtype, rec_by_backend):
    fmt = resolve(dtype)
    f = libm.FUNCTIONS[function]
    args, _ = libm.sample(function, dtype, FRESH_SAMPLES, FRESH_SEED)
    assert f.in_domain(args, fmt).all()
    ex_hi, ex_lo, ex = libm.exact(function, dtype, args)
    normal = libm._normal_class(args, ex_hi, ex, fmt)
    ulp = libm._ulp_value(ex_hi, ex, fmt)
    for backend, rec in rec_by_backend.items():
        for layout in libm.LAYOUTS[backend]:
            c = libm.evaluate(function, dtype, backend, args, layout)
            ulps, absolute = libm.errors(c, ex_hi, ex_lo, ex, dtype)
            finite = np.isfinite(c.astype(np.float64))
            if not finite.all():
                # only where the record says so, and only in the subnormal class
                assert rec["not_covered"] and not (normal & ~finite).any(), (function, dtype, backend)
            where = (function, dtype, backend, layout)
            # what an analysis in this process uses: the measured implementation's bound if it
            # runs here, the documented worst cases' otherwise
            declared = libm.declared_ulps(function, dtype, backend)
            assert ulps[normal & finite].max(initial=0) <= declared, where
            bound = declared * ulp + np.where(normal, 0.0, rec["declared_abs_floor"])
            assert np.all(absolute[finite] <= bound[finite]), where


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("function", sorted(libm.FUNCTIONS))
def test_fresh_sample_within_declared(function, dtype):
    recs = {b: libm.record(function, dtype, b) for b in libm.FUNCTIONS[function].backends}
    _fresh_check(function, dtype, recs)


def test_declared_lookup_and_errors():
    rec = libm.record("acos", "float32", "jax")
    assert libm.declared_ulps("acos", "float32", "jax") in (rec["declared_ulps"], rec["declared_ulps_elsewhere"])
    assert libm.declared_ulps("sqrt", np.float64, "numpy") >= 0.5
    assert libm.declared_abs_floor("sqrt", "float32", "numpy") == 0.0
    with pytest.raises(ValueError, match="function"):
        libm.declared_ulps("tan", "float32", "jax")
    with pytest.raises(ValueError, match="dtype"):
        libm.declared_ulps("acos", "float8", "jax")
    with pytest.raises(ValueError, match="backend"):
        libm.declared_ulps("acos", "float32", "torch")
    with pytest.raises(ValueError, match="backend"):
        libm.measure("acos", "float32", "torch", samples=8)
    with pytest.raises(ValueError, match="function"):
        libm.measure("tan", "float32", "numpy", samples=8)


def test_errors_in_ulps_of_the_exact_value():
    """0.5 means correctly rounded; a result one ulp off counts one ulp more."""
    x = np.asarray([0.1, 1.0 / 3.0], np.float64)
    hi, lo, ex = libm.exact("sqrt", "float32", (x.astype(np.float32),))
    c = np.sqrt(x.astype(np.float32))
    ulps, _ = libm.errors(c, hi, lo, ex, "float32")
    assert np.all(ulps <= 0.5)
    off = np.nextafter(c, np.float32(2))
    ulps2, _ = libm.errors(off, hi, lo, ex, "float32")
    assert np.all(np.abs(ulps2 - ulps - 1) < 1e-6) or np.all(np.abs(ulps2 + ulps - 1) < 1e-6)


def test_atan2_screen_matches_mpmath():
    """The grid's float64 screen and candidate refinement find the worst pair that mpmath
    finds when every pair is evaluated exactly (a few rows of the float16 grid)."""
    fmt = resolve("float16")
    stride = 4096
    evs = [("numpy", "contiguous"), ("jax", "jit")]
    parts, meta = libm._grid_measure(fmt, evs, y_stride=stride)
    f = libm.FUNCTIONS["atan2"]
    yv = libm.format_values(fmt, 0.0, 2.0, negative_zero=False)[::stride]
    xv = libm.format_values(fmt, -1.0, 1.0)
    y, x = np.repeat(yv, xv.size), np.tile(xv, yv.size)
    keep = f.in_domain((y, x), fmt)
    y, x = y[keep], x[keep]
    assert meta["n_inputs"] == y.size
    ex_hi, ex_lo, ex = libm.exact("atan2", fmt, (y, x))
    for ev in evs:
        c = libm.evaluate("atan2", fmt, ev[0], (y, x), ev[1])
        direct = libm._summarize(f, fmt, (y, x), c, ex_hi, ex_lo, ex)
        for key in ("max_ulps", "max_ulps_normal", "max_abs_error", "subnormal_max_ulps"):
            assert parts[ev][key] == pytest.approx(direct[key], rel=1e-12, abs=1e-300), (ev, key)
        assert parts[ev]["subnormal_excess"] == pytest.approx(direct["subnormal_excess"], rel=1e-9, abs=1e-30)


def test_measure_small_sample_record():
    rec = libm.measure("cos", "float32", "jax", samples=256, seed=3)
    assert rec["exhaustive"] is False and rec["n_inputs"] > 200
    assert rec["max_ulps_normal"] < 4
    d = libm.declare(rec)
    assert d["declared_ulps"] >= rec["max_ulps_normal"] + 1
