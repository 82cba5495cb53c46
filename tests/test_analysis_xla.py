"""What XLA does to the pipeline's divisions, and the analysis's model of it under jax.

XLA's algebraic simplifier rewrites, in every compiled pipeline:

- x / broadcast(y) as x * broadcast(1 / y): the normalizations' quotient by a norm, the
  tangent's by s, n / k of every kernel's t = n / k (two roundings where the code has one);
- x / sqrt(z) and x / broadcast(sqrt(z)) as x * rsqrt(z), the CPU's rsqrt an estimate
  refined by Newton's iteration (float32: 1.74 ulps of 1 / sqrt over [1, 4) on the machine
  of accuracy/data/libm_errors.json, where a square root and a division err by 1 ulp at most).

``accuracy.analysis.rounding.Model.quotient_slack`` models both: every division under jax
may carry a reciprocal's rounding, and one by a square root rsqrt's declared error. Here:

1. the tripwire: every instruction of the optimized programs that comes from a division
   or a square root is one of the forms the model covers (a divide, a product with a
   reciprocal or an rsqrt, the broadcasts and reshapes between them), for every method in
   float32 and both channels, six methods (those with divisions of their own and a
   recurrence) in bfloat16, float16 and float64, and every point-light method; a new
   rewrite fails it. (It cannot tell at which divisor an rsqrt sits: the review of
   2026-12-25 compiled each and found every one at a divisor the model takes for a root.);
2. the values: jax's normalized vectors and its n / k lie within the jax model's bound
   and outside the per-operation model's (which the model had before 2026-12-25): the
   rewrite is real and the model holds it.
"""

import re
import warnings
from fractions import Fraction

import numpy as np
import pytest

from accuracy import methods, shading
from accuracy.analysis import ball as B
from accuracy.analysis.arith import BallOps, backend as ball_backend
from accuracy.dtypes import resolve

# the opcodes an instruction whose source (its op_name's last part) is a division or a
# square root may have in the optimized program: the operation, its rewrites, and the
# data movement and fusion XLA wraps around them
COVERED = {
    "div": {"divide", "multiply", "broadcast", "bitcast", "reshape", "copy", "transpose", "convert",
            "constant", "fusion", "select"},
    "sqrt": {"sqrt", "rsqrt", "broadcast", "bitcast", "reshape", "copy", "transpose", "convert", "fusion"},
}
_INSTRUCTION = re.compile(r"^\s*(?:ROOT )?%?[\w.\-]+ = \S+ ([\w-]+)\(.*op_name=\"([^\"]*)\"")


def _program(method, dtype, specular):
    rng = np.random.default_rng(3)
    na, nb, light, view = rng.normal(size=(4, 4, 3))
    cfg, batch, eps, shininess, fmt = shading._configure(
        method, na, nb, light, 8, dtype=dtype, backend="jax", setup="acos", eps=0.0, fallback="constant",
        view=view if specular else None, shininess=16.0 if specular else None, normalize=True)
    from accuracy import backends

    with backends.precision_scope(fmt):
        return shading._jitted(cfg).lower(*shading._arguments(cfg, batch, fmt), eps, shininess).compile().as_text()


def _sources(text):
    """{source primitive: {opcodes}} over the program's instructions with an op_name."""
    out = {}
    for line in text.splitlines():
        m = _INSTRUCTION.match(line)
        if m:
            out.setdefault(m.group(2).split("/")[-1], set()).add(m.group(1))
    return out


# every method in float32; in the other formats the methods with divisions of their own (by
# a root among them) and a recurrence
FEW = ("phong", "slerp", "demoivre", "duff", "bishop-weimer", "quadratic")


def _point_light_program(light_method, dtype):
    from accuracy import backends
    from accuracy import point_light as pl
    from accuracy.point_light.pipeline import _configure, _jitted

    rng = np.random.default_rng(4)
    na, nb = rng.normal(size=(2, 4, 3))
    light = pl.PointLight([0.3, 2.0, 1.5], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    cfg, _, fmt, _, args = _configure("slerp", na, nb, light, 8, light_method, dtype, "jax", "acos", True)
    with backends.precision_scope(fmt):
        return _jitted(cfg).lower(*args).compile().as_text()


@pytest.mark.parametrize("dtype", ["float32", "bfloat16", "float16", "float64"])
def test_every_rewrite_of_a_division_is_one_the_model_covers(dtype):
    seen = {"div": set(), "sqrt": set()}
    programs = [(m, sp) for m in (methods.METHODS if dtype == "float32" else FEW) for sp in (False, True)]
    for method, specular in programs:
        src = _sources(_program(method, dtype, specular))
        for prim, covered in COVERED.items():
            got = src.get(prim, set())
            assert got <= covered, (method, dtype, specular, prim, got - covered)
            seen[prim] |= got
    # the rewrites are there (else the model's slack is there for nothing, and this test
    # would no longer see them): products for divisions in both formats, rsqrt in float32
    assert "multiply" in seen["div"] and "divide" in seen["div"]
    if dtype in ("float32", "float64"):
        assert "rsqrt" in seen["sqrt"]


def test_the_point_light_programs_divide_as_the_model_covers():
    from accuracy.point_light import methods as plm

    for light_method in plm.LIGHT_METHODS:
        if light_method == "kuijk-blake":
            light_method = "kuijk-blake:16"
        src = _sources(_point_light_program(light_method, "float32"))
        for prim, covered in COVERED.items():
            got = src.get(prim, set())
            assert got <= covered, (light_method, prim, got - covered)


def _exact_unit(v):
    """v / |v| per component, exactly enough (Fractions; the square root in float64 of the
    exact |v|^2 is within 2^-52 relative, far below the formats' u)."""
    out = np.empty(v.shape)
    for i, row in enumerate(v.astype(np.float64)):
        n2 = sum(Fraction(float(x)) ** 2 for x in row)
        out[i] = [float(Fraction(float(x)) / Fraction(np.sqrt(float(n2)))) for x in row]
    return out


def _normalize_bound(v, dtype, backend):
    """The analysis's bound on each normalized component of v (as ``shading.normalize``)."""
    model = B.model(resolve(dtype), backend)
    ops = BallOps(model)
    out = shading.normalize(B.Ball.exact(v.astype(np.float64), model), ops.xp, ops)
    return np.asarray(out.r + out.e, np.float64)


def test_jax_normalization_lies_within_the_jax_model_and_outside_the_per_operation_one():
    import jax

    rng = np.random.default_rng(20261225)             # not a seed any bound was looked at on
    v = rng.normal(size=(4096, 3)).astype(np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got = np.asarray(jax.jit(lambda x: shading.normalize(x, jax.numpy))(v)).astype(np.float64)
    err = np.abs(got - _exact_unit(v))
    jax_bound = _normalize_bound(v, "float32", "jax")
    numpy_bound = _normalize_bound(v, "float32", "numpy")
    assert np.all(err <= jax_bound)
    # the per-operation model (sqrt and division each rounded once) does not hold jax's values
    assert np.any(err > numpy_bound), "XLA no longer rewrites the normalization: revisit Model.quotient_slack"


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_jax_n_over_k_lies_within_the_jax_model_and_outside_one_rounding(dtype):
    import jax

    from accuracy import backends

    fmt = resolve(dtype)
    k = np.array([3, 7, 11, 13, 1023, 4095])
    n = np.arange(4096)
    bk = backends.jax_backend()
    with backends.precision_scope(fmt):       # compiled, as in the pipeline (eager ops are not rewritten)
        got = np.asarray(jax.jit(lambda a, b: bk.rounded_ratio(a, b, fmt))(n, k[:, None])).astype(np.float64)
    exact = np.array([[float(Fraction(int(i), int(kk))) for i in n] for kk in k])
    err = np.abs(got - exact)
    for backend, holds in (("jax", True), ("numpy", False)):
        model = B.model(fmt, backend)
        q = ball_backend(model).rounded_ratio(n, k[:, None], fmt)
        bound = np.asarray(q.r + q.e, np.float64)
        inside = err <= bound
        assert inside.all() == holds, (backend, int((~inside).sum()))


def test_the_divisions_by_a_root_reach_the_model_as_roots(monkeypatch):
    """The divisors XLA takes as rsqrt are square roots' balls when the analysis divides by
    them (``Ball.root_lo``): the three input normalizations and Phong's L.N / |N| (under jax,
    Phong's N(t) is not a shared symbol); a lost tag would give them a reciprocal's slack
    only, less than rsqrt's error (1.75 ulps in float32 against 0.5)."""
    from accuracy import analysis

    seen = []
    orig = B.Ball._quotient_slack

    def spy(self, other, o, unit_numerator):
        seen.append((o.root_lo is not None, o.shape))
        return orig(self, other, o, unit_numerator)

    monkeypatch.setattr(B.Ball, "_quotient_slack", spy)
    rng = np.random.default_rng(11)
    na, nb, light = rng.normal(size=(3, 2, 3))
    analysis.bound("phong", na, nb, light, 4, dtype="float32", backend="jax")
    roots = [shape for is_root, shape in seen if is_root]
    assert len([s for s in roots if s == (2, 1)]) >= 3           # |Na|, |Nb|, |L|: a norm a scanline
    assert any(s == (2, 5) for s in roots)                       # |N(t)|: a norm a sample
    # the tangent Nu / where(s > 0, s, 1) is no root (XLA leaves a select alone)
    assert any(not is_root for is_root, _ in seen)
