"""Drift: the rounding error of each recurrence against truth as k grows.

For seeded random scanlines with sin(theta) >= 0.05 (the range the declared bounds
cover) and every method, format and arithmetic, the error of the computed intensities
against ``accuracy.truth.shade`` of the same method (rounding error only, paper/math.md
sec. 4): max and RMS, absolute and in ULPs, per scanline; the modulus drift
max_n ||Z_n| - 1| of the Z-methods; and, in numpy arithmetic, the decomposition of
the error into

- the Z part: the exact recurrence run on the rounded Z (and rounded Ia, It, first
  step), against truth - what rounding Z itself costs, ~ k |eta|;
- the step part: the computed values against that exact recurrence - the per-step
  rounding;

and beside that measured split the same split of the derived bound
(``accuracy.analysis.attribute``): the share of the bound that the per-step operations
(the recurrence's step function) and the constants (setup, Z, Ia, It, the kernel's
coefficients) create, at each scanline's sample of largest bound; shares are averaged
over scanlines in the summary (``bound_step_share``, ``bound_z_share``; the measured
``measured_step_share`` = step / (Z + step) beside them).

Remedies (``accuracy.studies.remedies``): renormalize Z every m pixels, recompute it
every m pixels, a compensated product. The report fits the growth exponent of the max
error in k (bootstrap CI over scanlines) and finds, per method, the largest k at which
the error stays within one 8-bit grey level (1/255) and within 2x direct slerp.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import analysis, shade, truth
from ..analysis.attribution import is_per_step
from ..dtypes import resolve as resolve_dtype
from ..methods import METHODS
from ..samples import scanlines
from ..sweep.grid import Block, Grid
from . import _pipeline, remedies
from ._measure import per_scanline, truth_prec

NAME = "drift"
THETA_RANGE = (0.05, float(np.pi) - 0.05)
Z_METHODS = ("demoivre", "demoivre-prefix", "singleton")
DECOMPOSED = ("demoivre", "singleton", "chebyshev", "reinsch")
GREY = 1.0 / 255.0
# the derived bound's split, as the measured one (analysis.attribute's groups of operations)
BOUND_GROUPS = {"per-step": is_per_step, "constants": lambda label: not is_per_step(label)}


def grid(quick: bool = False) -> Grid:
    if quick:
        kgroups, dtypes, n, seeds = [[16, 64, 256, 1024, 4096]], ["float32", "float16"], 8, [0]
    else:
        ks = [16 * 2 ** j for j in range(13)]              # 16 .. 65536
        kgroups = [ks[:7], ks[7:9], ks[9:10], ks[10:11], ks[11:12], ks[12:]]
        dtypes, n, seeds = ["float16", "bfloat16", "float32", "float64"], 24, [0, 1]
    arith = ["numpy", "jax"]
    main = Block("methods", {"variant": list(METHODS), "dtype": dtypes, "ks": kgroups, "seed": seeds,
                             "arithmetic": arith},
                 chunk_by=("variant", "dtype", "ks", "seed"), fixed={"scanlines": n})
    rem = Block("remedies", {"variant": list(remedies.REMEDIES), "dtype": dtypes, "ks": kgroups, "seed": seeds,
                             "arithmetic": arith},
                chunk_by=("variant", "dtype", "ks", "seed"), fixed={"scanlines": n})
    return Grid(NAME, (main, rem))


def chunk_cost(params) -> float:
    return float(sum(params["ks"])) * (3.0 if params["variant"] in DECOMPOSED else 1.0)


def inputs(params):
    """The chunk's scanlines: seeded, theta uniform in THETA_RANGE (float64); the same
    scanlines at every k."""
    na, nb, light, theta = scanlines(params["scanlines"], seed=params["seed"], theta_range=THETA_RANGE)
    return na, nb, light, theta


def exact_from_rounded(variant, f, k, prec):
    """The exact recurrence on the constants the numpy kernel formed: (S, k+1) float64.

    ``f`` are the rounded fields (``_pipeline.fields``, numpy arithmetic); the method's
    own ``coefficients`` run on them in the format round each operation as the numpy
    kernel does, and ``accuracy.truth.from_coefficients`` evaluates the closed form
    exactly from those rounded constants.
    """
    m = METHODS[variant]
    with np.errstate(all="ignore"):
        coeffs = m.coefficients(*(f[name] for name in m.inputs))
    return truth.from_coefficients(variant, coeffs, k, prec=prec)


def run_chunk(params, cache) -> pd.DataFrame:
    variant, dtype = params["variant"], params["dtype"]
    ks = [int(k) for k in params["ks"]]
    na, nb, light, theta = inputs(params)
    s = len(theta)
    if variant in remedies.VARIANTS:
        kernel, exact_method, cost = remedies.VARIANTS[variant]
    else:
        kernel, exact_method, cost = None, variant, "registered method (opcount)"
    prec = truth_prec(dtype)
    truths = {k: cache.shade(exact_method, na, nb, light, k, dtype=dtype, prec=prec) for k in ks}
    # every k in one call: k per scanline (one compiled kernel for the chunk)
    rep = lambda a: np.tile(a, (len(ks), 1))  # noqa: E731
    kk = np.repeat(np.asarray(ks, np.int64), s)
    rows = []

    def add(arith, k, metric, values):
        for i, v in enumerate(np.asarray(values, np.float64)):
            rows.append((arith, k, i, float(theta[i]), metric, float(v)))

    for arith in params["arithmetic"]:
        if kernel is not None:
            got_all, re_all, im_all = _pipeline.shade_kernel(kernel, rep(na), rep(nb), rep(light), kk,
                                                             dtype=dtype, backend=arith)
        else:
            got_all = shade(variant, rep(na), rep(nb), rep(light), kk, dtype=dtype, backend=arith)
            re_all = im_all = None
        att = None
        if arith == "numpy" and variant in DECOMPOSED:
            att = analysis.attribute(variant, rep(na), rep(nb), rep(light), kk, dtype=dtype, backend="numpy",
                                     groups=BOUND_GROUPS)
        for j, k in enumerate(ks):
            sl = slice(j * s, (j + 1) * s)
            got, truth = got_all[sl, : k + 1], truths[k]
            for metric, vals in per_scanline(got, truth, dtype).items():
                add(arith, k, metric, vals)
            if re_all is not None and (variant in Z_METHODS or exact_method == "demoivre"):
                re, im = re_all[sl, : k + 1], im_all[sl, : k + 1]
                with np.errstate(all="ignore"):
                    mod = np.abs(np.hypot(re.astype(np.float64), im.astype(np.float64)) - 1.0).max(axis=-1)
                add(arith, k, "modulus_drift", np.where(np.isfinite(mod), mod, np.inf))
            if arith == "numpy" and variant in DECOMPOSED:
                f = _pipeline.fields(na, nb, light, k, dtype=dtype, backend="numpy")
                ex = exact_from_rounded(variant, f, k, prec)
                with np.errstate(invalid="ignore", over="ignore"):
                    st = np.abs(got.astype(np.float64) - ex)
                zp = np.abs(ex - truth).max(axis=-1)
                sp = np.where(np.isfinite(st), st, np.inf).max(axis=-1)
                add(arith, k, "z_part", zp)
                add(arith, k, "step_part", sp)
                with np.errstate(invalid="ignore", divide="ignore"):
                    add(arith, k, "measured_step_share", sp / (zp + sp))
                if att is not None:
                    b = att.bound[sl, : k + 1]
                    n_star = np.argmax(np.where(np.isfinite(b), b, -1.0), axis=-1)
                    rows_ = np.arange(s)
                    top = b[rows_, n_star]
                    with np.errstate(invalid="ignore", divide="ignore"):
                        for group, metric in (("per-step", "bound_step_share"), ("constants", "bound_z_share")):
                            part = att.parts[group][sl, : k + 1][rows_, n_star]
                            add(arith, k, metric, np.where(np.isfinite(top) & (top > 0), part / top, np.nan))
    df = pd.DataFrame(rows, columns=["arithmetic", "k", "scanline", "theta", "metric", "value"])
    df.insert(0, "variant", variant)
    df.insert(1, "method", exact_method)
    df.insert(2, "dtype", dtype)
    df.insert(3, "setup", "acos")
    df["seed"] = int(params["seed"])
    df["scanlines"] = int(params["scanlines"])
    df["truth_prec"] = prec
    df["unit_roundoff"] = resolve_dtype(dtype).unit_roundoff
    df["cost_note"] = cost
    return df


# -- report ---------------------------------------------------------------------------

PAPER = "drift.md"          # the report section, under paper/
FIGURES = ("drift_error_vs_k", "drift_decomposition", "drift_remedies", "drift_modulus")   # under figures/

def summarize(table: pd.DataFrame) -> pd.DataFrame:
    """Per (variant, dtype, arithmetic, k): max over scanlines (RMS pooled) of each metric."""
    keys = ["variant", "method", "dtype", "arithmetic", "k"]
    t = table
    g = t.groupby(keys + ["metric"], sort=True)["value"]
    mx = g.max().unstack("metric")
    rms = t[t.metric.str.startswith("rms")].assign(sq=lambda d: d.value ** 2) \
        .groupby(keys + ["metric"])["sq"].mean().pow(0.5).unstack("metric")
    for c in rms.columns:
        mx[c] = rms[c]
    # shares (of the measured split, of the bound's): the mean over scanlines, not the max
    share = t[t.metric.str.endswith("_share")].groupby(keys + ["metric"])["value"].mean().unstack("metric")
    for c in share.columns:
        mx[c] = share[c]
    mx = mx.reset_index()
    u = t.groupby("dtype")["unit_roundoff"].first()
    mx["max_abs_over_u"] = mx["max_abs"] / mx["dtype"].map(u)
    return mx


def exponents(table: pd.DataFrame) -> pd.DataFrame:
    from ._report import fit_exponent

    out = []
    t = table[table.metric == "max_abs"]
    for (variant, dtype, arith), g in t.groupby(["variant", "dtype", "arithmetic"], sort=True):
        u = float(g["unit_roundoff"].iloc[0])
        piv = g.groupby(["k", "seed", "scanline"])["value"].first().unstack(["seed", "scanline"]).sort_index()
        gexp, lo, hi, npts = fit_exponent(piv.index.values, piv.values, floor=0.0)
        declared = METHODS[variant].bound.typical if variant in METHODS else np.nan
        kmax = METHODS[variant].bound.k_max(dtype) if variant in METHODS else int(piv.index.max())
        below = piv[piv.index <= kmax]
        gk, lok, hik, _ = (fit_exponent(below.index.values, below.values) if len(below) >= 3
                           else (np.nan, np.nan, np.nan, 0))
        out.append({"variant": variant, "dtype": dtype, "arithmetic": arith, "exponent": gexp,
                    "ci_lo": lo, "ci_hi": hi, "points": npts, "declared_growth": declared,
                    "declared_k_max": kmax, "exponent_to_k_max": gk, "ci_lo_to_k_max": lok,
                    "ci_hi_to_k_max": hik,
                    "k_min": int(piv.index.min()), "k_max": int(piv.index.max()),
                    "scanlines": piv.shape[1], "u": u})
    return pd.DataFrame(out)


def k_limits(summary: pd.DataFrame) -> pd.DataFrame:
    """Largest k of the grid at which max error <= 1/255 (and <= 2x slerp) at every k up to it."""
    out = []
    slerp = summary[summary.variant == "slerp"].set_index(["dtype", "arithmetic", "k"])["max_abs"]
    for (variant, dtype, arith), g in summary.groupby(["variant", "dtype", "arithmetic"], sort=True):
        g = g.sort_values("k")
        ks = g["k"].values
        e = g["max_abs"].values
        ref = np.array([slerp.get((dtype, arith, kk), np.nan) for kk in ks])

        def largest(ok):
            if not ok[0]:
                return 0
            bad = np.flatnonzero(~ok)
            return int(ks[bad[0] - 1]) if len(bad) else int(ks[-1])

        out.append({"variant": variant, "dtype": dtype, "arithmetic": arith,
                    "k_within_grey": largest(e <= GREY),
                    "k_within_2x_slerp": largest(e <= 2 * ref),
                    "grid_k_max": int(ks[-1])})
    return pd.DataFrame(out)


def bound_check(table: pd.DataFrame) -> pd.DataFrame:
    """Per (method, dtype, arithmetic, k <= k_max): the largest ratio over scanlines of the
    measured max error to the method's closed-form bound (``ClosedBound``) at that
    scanline's theta, in that arithmetic."""
    t = table[(table.metric == "max_abs") & table.variant.isin(list(METHODS))]
    rows = []
    for (m, dt, arith, k), g in t.groupby(["variant", "dtype", "arithmetic", "k"], sort=True):
        bound = METHODS[m].bound
        if int(k) > bound.k_max(dt):
            continue
        backend = "numpy" if arith == "numpy" else "jax"
        b = np.asarray(bound(dt, int(k), g.theta.values, backend=backend), np.float64)
        ratio = g.value.values / b
        i = int(np.argmax(ratio))
        rows.append({"method": m, "dtype": dt, "arithmetic": arith, "k": int(k), "max_abs": g.value.max(),
                     "worst_ratio": float(ratio[i]), "at_theta": float(g.theta.values[i]),
                     "bound_there": float(b[i]), "k_max": bound.k_max(dt)})
    return pd.DataFrame(rows)


from ._report import rendered_by  # noqa: E402

report = rendered_by(".drift_report")
