"""The arguments a measurement samples: every value of a 16-bit format, or seeded samples (float32, float64)."""

from __future__ import annotations

import math

import ml_dtypes
import numpy as np

from ..dtypes import Format, resolve as resolve_dtype
from ._declared import Argument, EXHAUSTIVE, FUNCTIONS


def _emin(fmt: Format) -> int:
    return int(ml_dtypes.finfo(fmt.np_dtype).minexp)


def _tiny(fmt: Format) -> float:
    return 2.0 ** _emin(fmt)


def format_values(dtype, lo: float, hi: float, *, negative_zero: bool = True) -> np.ndarray:
    """Every finite value of a 16-bit format in [lo, hi], in bit-pattern order."""
    fmt = resolve_dtype(dtype)
    if fmt.bits != 16:
        raise ValueError(f"dtype: format_values enumerates 16-bit formats only, got {fmt.name!r}")
    v = np.arange(1 << 16, dtype=np.uint32).astype(np.uint16).view(fmt.np_dtype)
    with np.errstate(invalid="ignore"):
        w = v.astype(np.float64)
    keep = np.isfinite(w) & (w >= lo) & (w <= hi)
    if not negative_zero:
        keep &= ~((w == 0) & np.signbit(w))
    return v[keep]


def _ordinal(x: np.ndarray, fmt: Format) -> np.ndarray:
    """The float's position on the number line as an int64 (-0 and +0 both 0)."""
    ints = {16: np.int16, 32: np.int32, 64: np.int64}[fmt.bits]
    b = np.asarray(x, fmt.np_dtype).view(ints).astype(np.int64)
    mag = b & ((1 << (fmt.bits - 1)) - 1)
    return np.where(b < 0, -mag, mag)


def _from_ordinal(o: np.ndarray, fmt: Format) -> np.ndarray:
    uints = {16: np.uint16, 32: np.uint32, 64: np.uint64}[fmt.bits]
    o = np.asarray(o, np.int64)
    mag = np.abs(o).astype(np.uint64)
    bits = np.where(o < 0, mag | np.uint64(1 << (fmt.bits - 1)), mag)
    return bits.astype(uints).view(fmt.np_dtype)


def _bounds_ordinal(arg: Argument, fmt: Format):
    big = float(ml_dtypes.finfo(fmt.np_dtype).max)
    lo = np.asarray([max(arg.lo, -big)], fmt.np_dtype)
    hi = np.asarray([min(arg.hi, big)], fmt.np_dtype)
    return int(_ordinal(lo, fmt)[0]), int(_ordinal(hi, fmt)[0])


def _ordinal_uniform(arg, fmt, n, rng):
    lo, hi = _bounds_ordinal(arg, fmt)
    return _from_ordinal(rng.integers(lo, hi + 1, size=n, dtype=np.int64), fmt)


def _interval_uniform(arg, fmt, n, rng):
    big = float(ml_dtypes.finfo(fmt.np_dtype).max)
    lo, hi = max(arg.lo, -big), min(arg.hi, big if arg.hi == math.inf else arg.hi)
    if arg.hi == math.inf:
        hi = 4.0                                    # the pipeline's unit-scale arguments
    return np.clip(rng.uniform(lo, hi, n), lo, hi).astype(fmt.np_dtype)


def _window(point, arg, fmt, width):
    """The 2 width + 1 consecutive floats around ``point`` (clipped to the domain)."""
    lo, hi = _bounds_ordinal(arg, fmt)
    o = int(_ordinal(np.asarray([point], fmt.np_dtype), fmt)[0])
    return _from_ordinal(np.arange(max(o - width, lo), min(o + width, hi) + 1), fmt)


# a function's place in its sample's seed: the first five in sorted order, as they were
# when they were measured; a function added later goes at the end (the others' samples stay)
_SEED_ORDER = ("acos", "atan2", "cos", "sin", "sqrt", "pow", "rsqrt")   # appended: earlier seeds unchanged


def _pow_sample(f, fmt: Format, n: int, rng, seed: int):
    """pow(x, s) as the Blinn term calls it: x = max(0, H.N) in [0, 2], s the shininess.
    x: a quarter uniform over the bit patterns of [0, 2] (every binade, the subnormals
    too), a quarter uniform over the interval, a half about 1 (1 -+ j ulps, j log-uniform
    up to the binade: the highlight, where x^s is not small; H.N above 1 by rounding or a
    recurrence's drift), 0 and 1 once;
    s: a third the integers 1..256, a third log-uniform over [2^-4, 2^12], a third uniform
    over the bit patterns of the domain (each rounded to the format)."""
    ax, a_s = f.args
    # the subnormal corner: the largest and smallest subnormal bases with exponents from 2^-4
    # (a flushed base errs by x^s there, most at the smallest s) and at 1
    tiny = _tiny(fmt)
    corner_x = np.concatenate([_window(tiny, ax, fmt, 16), _window(0.0, ax, fmt, 16)])
    corner_x = corner_x[(corner_x.astype(np.float64) > 0) & (corner_x.astype(np.float64) < tiny)]
    lo_s = _window(a_s.lo, a_s, fmt, 8)
    corner_s = np.concatenate([lo_s, np.asarray([0.125, 0.25, 0.5, 1.0], fmt.np_dtype)])
    cx, cs = (a.ravel() for a in np.meshgrid(corner_x, corner_s))
    if cx.size > n // 4:            # a small sample (a test's): a seeded quarter of it at the corner
        pick = np.sort(rng.choice(cx.size, n // 4, replace=False))
        cx, cs = cx[pick], cs[pick]
    n = n - cx.size
    n_x = n - 2
    q = n_x // 4
    below = np.asarray(1.0, fmt.np_dtype)
    one = int(_ordinal(below[None], fmt)[0])
    j = np.floor(2.0 ** rng.uniform(0, fmt.precision - 1, n_x - 2 * q)).astype(np.int64)
    side = np.where(rng.random(j.size) < 0.75, -1, 1)                  # mostly below 1
    x = np.concatenate([_ordinal_uniform(ax, fmt, q, rng), _interval_uniform(ax, fmt, q, rng),
                        _from_ordinal(one + side * j, fmt), np.asarray([0.0, 1.0], fmt.np_dtype)])
    t = n // 3
    big = float(ml_dtypes.finfo(fmt.np_dtype).max)
    log_uniform = np.clip(2.0 ** rng.uniform(-4, 12, t), a_s.lo, min(a_s.hi, big))
    s = np.concatenate([rng.integers(1, 257, t).astype(np.float64).astype(fmt.np_dtype),
                        log_uniform.astype(fmt.np_dtype), _ordinal_uniform(a_s, fmt, n - 2 * t, rng)])
    s = np.clip(s.astype(np.float64), a_s.lo, a_s.hi).astype(fmt.np_dtype)
    rng.shuffle(s)
    x, s = np.concatenate([x, cx]), np.concatenate([s, cs])
    # a pair whose x^s overflows is outside the domain: its exponent is drawn again from
    # below the threshold (s <= (emax - 2) / log2 x), the base kept
    keep = f.in_domain((x, s), fmt)
    if not keep.all():
        lx = np.log2(x[~keep].astype(np.float64))
        emax = ml_dtypes.finfo(fmt.np_dtype).maxexp
        cap = np.minimum((emax - 2) / lx, a_s.hi)
        s[~keep] = (a_s.lo + rng.random(lx.size) * (cap - a_s.lo)).astype(fmt.np_dtype)
    desc = (f"{n} pairs (x, s): x {q} uniform over the bit patterns of [0, 2], {q} uniform over the "
            f"interval, {n_x - 2 * q} at 1 -+ j ulps (j log-uniform up to 2^{fmt.precision - 1}, 3/4 below 1), "
            f"0 and 1; "
            f"s (shuffled) {t} integers in [1, 256], {t} log-uniform over [2^-4, 2^12], {n - 2 * t} uniform "
            f"over the bit patterns of [2^-4, 2^12]; and {cx.size} corner pairs: the 16 largest and "
            f"16 smallest subnormal bases with s at 2^-4 and the 8 floats above it, 1/8, 1/4, 1/2, 1 "
            f"(seed {seed})")
    return (x, s), desc


def sample(function: str, dtype, n: int, seed: int):
    """A seeded sample of n arguments (tuple of arrays) and a description of its parts."""
    f, fmt = FUNCTIONS[function], resolve_dtype(dtype)
    rng = np.random.default_rng([seed, fmt.bits, fmt.precision, _SEED_ORDER.index(function)])
    if function == "pow":
        return _pow_sample(f, fmt, n, rng, seed)
    if fmt.name in EXHAUSTIVE:
        full = [format_values(fmt, a.lo, a.hi, negative_zero=a.negative_zero) for a in f.args]
        picks = tuple(v[rng.integers(0, len(v), 8 * n)] for v in full)
        keep = f.in_domain(picks, fmt)
        picks = tuple(v[keep][:n] for v in picks)
        return picks, f"{n} arguments drawn uniformly from the format's values in the domain (seed {seed})"
    n_ord, n_uni = n // 2, n // 4
    n_edge = n - n_ord - n_uni
    if f.arity == 1:
        a = f.args[0]
        # the subnormal/normal boundary and the smallest subnormals, where flushing shows
        tiny = [_window(s * _tiny(fmt), a, fmt, 64) for s in (1.0, -1.0)]
        n_tiny = sum(t.size for t in tiny)
        width = max(1, (n_edge - n_tiny) // (2 * len(f.special) + 2))
        edges = np.concatenate([_window(s, a, fmt, width) for s in f.special] + tiny)
        x = np.concatenate([_ordinal_uniform(a, fmt, n_ord, rng), _interval_uniform(a, fmt, n_uni, rng), edges])
        desc = (f"{n_ord} uniform over the bit patterns in the domain, {n_uni} uniform over the "
                f"interval, {edges.size} in windows of up to {2 * width + 1} consecutive floats "
                f"around {', '.join(f'{s:.6g}' for s in f.special)} and of 129 around +-2^emin "
                f"(seed {seed})")
        return (x,), desc
    # atan2(y, x) on its domain: y in [+0, 2], x in [-1, 1], y^2 + x^2 >= 1/4
    ay, ax = f.args

    def fill(make, count):
        ys, xs, have = [], [], 0
        while have < count:
            y, x = make(max(4 * (count - have), 64))
            keep = f.in_domain((y, x), fmt)
            ys.append(y[keep])
            xs.append(x[keep])
            have += int(keep.sum())
        return np.concatenate(ys)[:count], np.concatenate(xs)[:count]

    def ordinal_pairs(m):
        return _ordinal_uniform(ay, fmt, m, rng), _ordinal_uniform(ax, fmt, m, rng)

    def uniform_pairs(m):
        return _interval_uniform(ay, fmt, m, rng), _interval_uniform(ax, fmt, m, rng)

    def ratio_pairs(m):
        # every angle: y/|x| log-uniform in [2^-30, 2^30], radius in [1/2, 3/2]
        t = 2.0 ** rng.uniform(-30, 30, m)
        r = rng.uniform(0.5, 1.5, m) / np.sqrt(1 + t * t)
        return (r * t).astype(fmt.np_dtype), (r * np.where(rng.random(m) < 0.5, -1, 1)).astype(fmt.np_dtype)

    def diagonal_pairs(m):
        # y = |x| (pi/4, 3pi/4) and one ulp off it
        x = (rng.uniform(0.36, 1.0, m) * np.where(rng.random(m) < 0.5, -1, 1)).astype(fmt.np_dtype)
        o = np.abs(_ordinal(np.abs(x.astype(np.float64)).astype(fmt.np_dtype), fmt)) + rng.integers(-1, 2, m)
        return _from_ordinal(o, fmt), x

    def axis_pairs(m):
        # theta near 0 and near pi (x = +-1, +-(1 - ulp), y small), and near pi/2 (x small)
        h = m // 2
        y1 = _ordinal_uniform(Argument("y", 0.0, 2.0 ** -8, False), fmt, h, rng)
        one_minus = float(np.nextafter(np.asarray(1.0, fmt.np_dtype), np.asarray(0.0, fmt.np_dtype)))
        x1 = rng.choice(np.asarray([-1.0, -one_minus, one_minus, 1.0]), h).astype(fmt.np_dtype)
        y2 = _interval_uniform(Argument("y", 0.5, 2.0, False), fmt, m - h, rng)
        x2 = _ordinal_uniform(Argument("x", -2.0 ** -8, 2.0 ** -8), fmt, m - h, rng)
        return np.concatenate([y1, y2]), np.concatenate([x1, x2])

    q = n_edge // 3
    parts = [fill(ordinal_pairs, n_ord), fill(uniform_pairs, n_uni), fill(ratio_pairs, q),
             fill(diagonal_pairs, q), fill(axis_pairs, n_edge - 2 * q)]
    y = np.concatenate([a for a, _ in parts])
    x = np.concatenate([b for _, b in parts])
    desc = (f"pairs in the domain: {n_ord} uniform over the bit patterns of y and of x (rejecting those "
            f"outside), {n_uni} uniform over the intervals, {q} with y/|x| log-uniform in [2^-30, 2^30] "
            f"at radius 1/2 to 3/2, {q} on and one ulp off the diagonals y = |x|, {n_edge - 2 * q} near "
            f"the axes (x = +-1 or one ulp inside with y in [0, 2^-8]; |x| <= 2^-8 with y in [1/2, 2]) "
            f"(seed {seed})")
    return (y, x), desc


# -- evaluation -------------------------------------------------------------------------
