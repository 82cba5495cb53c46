"""Exhaustive measurements by a float64 screen and exact evaluation of the arguments it cannot
decide: atan2 over every pair of a 16-bit format, a one-argument function over every float32."""

from __future__ import annotations


import numpy as np

from ._declared import FUNCTIONS, SCREEN_CHECKS, SCREEN_REL
from .sampling import _emin, _tiny, format_values
from .evaluate import evaluate, exact
from .errors import _point, _summarize, _ulp_value, errors


class ScreenViolation(AssertionError):
    """The float64 screen was further from the exact value than it was assumed to be."""


def _ulp_exp_of(v, fmt):
    """floor(log2 ulp(v)) for float64 magnitudes v >= 0 (the format's ulp)."""
    m, e = np.frexp(v)
    return np.where(v == 0, _emin(fmt), np.maximum(e - 1, _emin(fmt))) - fmt.precision + 1


class _Track:
    """Candidates for the maximum of a quantity known within [lower, upper] per argument.

    At most ``cap`` candidates are kept (the largest uppers): the rest are dropped with the
    largest upper among them remembered (``dropped``), so that the maximum is still bounded
    where ties are many (cos of the subnormals, every one 1 within 2^-16 ulp)."""

    def __init__(self, cap: int = 20_000):
        self.best_lower = -1.0
        self.idx = []
        self.upper = []
        self.cap = cap
        self.dropped = -1.0

    def _trim(self, idx, up):
        if idx.size <= self.cap:
            return idx, up
        order = np.argsort(up)[::-1]
        self.dropped = max(self.dropped, float(up[order[self.cap]]))
        keep = order[:self.cap]
        return idx[keep], up[keep]

    def add(self, lower, upper, mask, flat_index):
        if not mask.any():
            return
        lo = np.where(mask, lower, -1.0)
        self.best_lower = max(self.best_lower, float(lo.max()))
        keep = mask & (upper >= self.best_lower)
        idx, up = self._trim(flat_index[keep], upper[keep])
        self.idx.append(idx)
        self.upper.append(up)
        if sum(i.size for i in self.idx) > 4 * self.cap:
            self.idx, self.upper = map(lambda x: [x], self._trim(*self._pool()))

    def _pool(self):
        idx, up = np.concatenate(self.idx), np.concatenate(self.upper)
        keep = up >= self.best_lower
        return idx[keep], up[keep]

    def candidates(self):
        if not self.idx:
            return np.zeros(0, np.int64)
        idx, _ = self._trim(*self._pool())
        return idx


def _screen(function, fmt, evaluators, chunks, lookup, checks):
    """The worst errors of ``function`` over every argument ``chunks`` yields, screened.

    ``chunks`` yields (args, flat): arguments of the format in the domain and an int64 index
    of each that ``lookup(flat) -> args`` inverts; ``checks``: indices of random arguments
    whose exact values check the screen. Every argument is compared with the float64
    numpy function (assumed within ``SCREEN_REL`` relative of the exact value, and checked
    on every argument refined): that brackets its error in [lower, upper]; the arguments
    whose upper bound reaches the best lower bound (per class: ulps of normal and
    subnormal arguments, absolute error) are evaluated exactly with mpmath, and their
    summary is the record's. Where a class's ties outnumber ``_Track.cap``, the largest
    upper bound of those not refined is kept (``unrefined_upper``) and the record's maximum
    is raised to it if it is larger."""
    f = FUNCTIONS[function]
    ref_fn = FLOAT64_REFERENCE.get(function) or getattr(np, f.ufunc)
    tracks = {ev: {k: _Track() for k in ("ulps_n", "ulps_s", "abs", "abs_s")} for ev in evaluators}
    nonfinite = {ev: [0, 0, []] for ev in evaluators}     # count, in the normal class, first examples
    subnormal_stash = {ev: [] for ev in evaluators}         # the subnormal class's screen bounds
    tiny = _tiny(fmt)
    slack = 1 + 2.0 ** -50
    n_sub = n_in = 0
    for args, flat in chunks:
        if not flat.size:
            continue
        n_in += int(flat.size)
        a64 = [a.astype(np.float64) for a in args]
        with np.errstate(all="ignore"):
            ref = ref_fn(*a64)
        ar = np.abs(ref)
        # |ref - exact| <= SCREEN_REL |exact| <= SCREEN_REL |ref| / (1 - SCREEN_REL), rounded up
        delta = ar * (SCREEN_REL * (1 + 2.0 ** -30))
        ue_lo, ue_hi = _ulp_exp_of(ar - delta, fmt), _ulp_exp_of(ar + delta, fmt)
        args_ok = np.ones(ar.size, bool)
        for a in a64:
            args_ok &= (a == 0) | (np.abs(a) >= tiny)
        maybe_sub = (ar - delta < tiny) & (ar != 0)
        maybe_norm = ar + delta >= tiny
        sub = ~args_ok | maybe_sub
        normal_any = args_ok & (maybe_norm | (ar == 0))
        n_sub += int((~args_ok | ((ar < tiny) & (ar != 0))).sum())
        everything = np.ones(ar.size, bool)
        seen = {}
        for ev in evaluators:
            c = evaluate(function, fmt, ev[0], args, ev[1]).astype(np.float64)
            key = c.tobytes()
            if key not in seen:
                d = np.abs(c - ref)
                upper_a = d * slack + delta
                lower_a = np.maximum(d / slack - delta, 0.0)
                upper_u = np.ldexp(upper_a, -ue_lo)
                lower_u = np.ldexp(lower_a, -ue_hi)
                fin = np.isfinite(c)
                m = sub & fin
                stash = (lower_a[m], upper_a[m], ue_lo[m], ue_hi[m], flat[m])
                seen[key] = (lower_u, upper_u, lower_a, upper_a, stash)
            lower_u, upper_u, lower_a, upper_a, stash = seen[key]
            subnormal_stash[ev].append(stash)
            fin = np.isfinite(c)
            if not fin.all():
                nf = nonfinite[ev]
                nf[0] += int((~fin).sum())
                nf[1] += int((~fin & args_ok & ~maybe_sub).sum())
                nf[2].extend(flat[~fin][:1].tolist())
            t = tracks[ev]
            t["ulps_n"].add(lower_u, upper_u, normal_any & fin, flat)
            t["ulps_s"].add(lower_u, upper_u, sub & fin, flat)
            t["abs"].add(lower_a, upper_a, everything & fin, flat)
            t["abs_s"].add(lower_a, upper_a, sub & fin, flat)
    cand = np.unique(np.concatenate([t.candidates() for tr in tracks.values() for t in tr.values()]
                                    + [np.asarray(checks, np.int64)]
                                    + [np.asarray(nf[2][:1], np.int64) for nf in nonfinite.values()]))
    worst_gap = [0.0]

    def refine(flats):
        if flats.size > 200_000:
            raise RuntimeError(f"{function} screen: {flats.size} candidates to refine; too many ties")
        args = lookup(flats)
        ex_hi, ex_lo, ex = exact(function, fmt, args)
        with np.errstate(all="ignore"):
            ref = ref_fn(*(a.astype(np.float64) for a in args))
        e_val = np.ldexp(ex_hi, ex) + np.ldexp(ex_lo, ex)
        gap = np.abs(ref - e_val)
        limit = np.abs(e_val) * SCREEN_REL
        if np.any(gap > limit):
            i = int(np.argmax(gap - limit))
            raise ScreenViolation(f"float64 {f.ufunc} off by {gap[i]:.3g} at {[float(a[i]) for a in args]!r}")
        rel = np.where(e_val != 0, gap / np.where(e_val != 0, np.abs(e_val), 1.0), 0.0)
        worst_gap[0] = max(worst_gap[0], float(rel.max(initial=0.0)))
        return args, ex_hi, ex_lo, ex

    args, ex_hi, ex_lo, ex = refine(cand)
    n_refined = int(cand.size)
    summaries = {}
    for ev in evaluators:
        c = evaluate(function, fmt, ev[0], args, ev[1])
        summaries[ev] = s = _summarize(f, fmt, args, c, ex_hi, ex_lo, ex)
        # the class sizes of the whole domain (by the screen's value; the refined arguments
        # decide the maxima)
        s["n_normal"] = int(n_in - n_sub)
        s["n_subnormal"] = int(n_sub)
        s["n_nonfinite"], s["n_nonfinite_normal"] = nonfinite[ev][0], nonfinite[ev][1]
        t = tracks[ev]
        unrefined = {"ulps_n": t["ulps_n"].dropped, "abs": t["abs"].dropped}
        s["unrefined_upper"] = {k: v for k, v in unrefined.items() if v >= 0} or None
        if t["ulps_n"].dropped > s["max_ulps_normal"]:
            s["max_ulps_normal"] = t["ulps_n"].dropped
            s["max_ulps"] = max(s["max_ulps"], t["ulps_n"].dropped)
        if t["abs"].dropped > s["max_abs_error"]:
            s["max_abs_error"] = t["abs"].dropped
        # the subnormal class's excess over max_ulps_normal ulp(exact), now that it is known
        parts = subnormal_stash[ev]
        if not parts or not sum(p[4].size for p in parts):
            continue
        lo_a, up_a, uel, ueh, fl = (np.concatenate([p[i] for p in parts]) for i in range(5))
        m = s["max_ulps_normal"]
        up_x = up_a - m * np.ldexp(1.0, uel)
        lo_x = lo_a - m * np.ldexp(1.0, ueh)
        best = float(lo_x.max())
        pick = np.unique(fl[(up_x >= best) & (up_x > 0)])
        if pick.size == 0:
            s["subnormal_excess"], s["at_excess"] = 0.0, None
            continue
        a2, h2, l2, e2 = refine(pick)
        n_refined += int(pick.size)
        c2 = evaluate(function, fmt, ev[0], a2, ev[1])
        ulps2, abs2 = errors(c2, h2, l2, e2, fmt)
        excess = abs2 - m * _ulp_value(h2, e2, fmt)
        j = int(np.argmax(excess))
        s["subnormal_excess"] = max(0.0, float(excess[j]))
        s["at_excess"] = _point(f, a2, j, c2, h2, l2, e2, fmt, ulps2, abs2) if excess[j] > 0 else None
    meta = {"n_inputs": int(n_in), "n_refined": n_refined, "screen_worst_relative": worst_gap[0]}
    return summaries, meta


def _grid_measure(fmt, evaluators, y_stride=1, seed=0):
    """Every pair (y, x) of the 16-bit format in atan2's domain (y rows with ``y_stride``),
    screened with float64 arctan2 and the candidates evaluated exactly (``_screen``)."""
    f = FUNCTIONS["atan2"]
    ay, ax = f.args
    yv = format_values(fmt, ay.lo, ay.hi, negative_zero=False)[::y_stride]
    xv = format_values(fmt, ax.lo, ax.hi)
    nx = xv.size
    rows = max(1, (1 << 22) // nx)

    def chunks():
        for r0 in range(0, yv.size, rows):
            yr = yv[r0:r0 + rows]
            y2, x2 = np.repeat(yr, nx), np.tile(xv, yr.size)
            flat = (np.arange(r0, r0 + yr.size, dtype=np.int64)[:, None] * nx + np.arange(nx)).ravel()
            keep = f.in_domain((y2, x2), fmt)
            yield (y2[keep], x2[keep]), flat[keep]

    def lookup(flats):
        return yv[flats // nx], xv[flats % nx]

    rng = np.random.default_rng([seed, 7919])
    checks = rng.integers(0, yv.size * nx, 8 * SCREEN_CHECKS)
    checks = checks[f.in_domain(lookup(checks), fmt)][:SCREEN_CHECKS]
    summaries, meta = _screen("atan2", fmt, evaluators, chunks(), lookup, checks)
    meta.update(n_y=int(yv.size), n_x=int(nx))
    return summaries, meta


def _bit_ranges(lo: float, hi: float):
    """[(first, last)] bit patterns (inclusive) covering the float32 values in [lo, hi]
    (a superset at the ends, which the domain's own test trims): the non-negative values,
    then the negative ones, each in pattern order."""
    def up(x):                               # the smallest float32 >= x >= 0, as its pattern
        y = np.float32(x)
        if float(y) < x:
            y = np.nextafter(y, np.float32(np.inf))
        return int(y.view(np.uint32))

    def down(x):                             # the largest float32 <= x (x >= 0), as its pattern
        y = np.float32(x)
        if float(y) > x:
            y = np.nextafter(y, np.float32(0))
        return int(y.view(np.uint32))
    out = []
    if hi >= 0:
        out.append((down(max(lo, 0.0)), up(hi)))
    if lo <= 0:
        out.append((0x80000000 | down(max(-hi, 0.0)), 0x80000000 | up(-lo)))
    return out


# the float64 screen of a function numpy has no ufunc for: 1 / sqrt(x) in float64 is within
# 2^-52 relative of the exact value, far inside SCREEN_REL
FLOAT64_REFERENCE = {"rsqrt": lambda x: 1.0 / np.sqrt(x)}


def _bits_measure(function, fmt, evaluators, seed=0, chunk=1 << 22, window=None):
    """Every float32 argument of a one-argument function's domain, by bit pattern: the
    exhaustive measurement ``_screen`` makes affordable (2^31 arguments or so).
    ``window=(lo, hi)`` narrows the domain (the tests check the screen on one)."""
    f = FUNCTIONS[function]
    (arg,) = f.args
    lo, hi = (arg.lo, arg.hi) if window is None else (max(arg.lo, window[0]), min(arg.hi, window[1]))
    ranges = _bit_ranges(lo, hi)

    def lookup(flats):
        return (np.asarray(flats, np.int64).astype(np.uint32).view(np.float32),)

    def inside(flat):
        """The patterns of ``flat`` whose values lie in the domain (and the window)."""
        (x,) = lookup(flat)
        with np.errstate(invalid="ignore"):
            return flat[f.in_domain((x,), fmt) & (x >= lo) & (x <= hi)]

    def chunks():
        for first, last in ranges:
            for start in range(first, last + 1, chunk):
                flat = inside(np.arange(start, min(start + chunk, last + 1), dtype=np.int64))
                yield lookup(flat), flat

    rng = np.random.default_rng([seed, 7919])
    checks = np.concatenate([rng.integers(a, b + 1, SCREEN_CHECKS) for a, b in ranges])
    checks = inside(checks[rng.permutation(checks.size)])[:SCREEN_CHECKS]   # both signs among those kept
    summaries, meta = _screen(function, fmt, evaluators, chunks(), lookup, checks)
    meta.update(ranges=[[hex(a), hex(b)] for a, b in ranges])
    return summaries, meta


# -- measure ------------------------------------------------------------------------------
