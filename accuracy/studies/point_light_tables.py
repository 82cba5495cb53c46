"""The point-light study's tables: the summary per case, the model-error laws (with the
orders derived in paper/math.md sec. 6.3), the limits (closest light, largest k within one
grey level, half a grey level and 2x per-pixel shading) and the affine shortcut's cost,
each computed from the study's table (``accuracy.studies.point_light.run_chunk``'s rows)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import point_light as pl

GREY = 1.0 / 255.0
DEPTH_RATIO = (1.0 / 3.0, 3.0)      # zb / za of the random perspective spans
STRONG = "strong perspective"       # the full grid's scanlines at zb / za beyond DEPTH_RATIO


def depth_classes(table: pd.DataFrame) -> pd.DataFrame:
    """The table with the strong-perspective scanlines (zb / za outside ``DEPTH_RATIO``: the
    full grid's ``strong_depths``, 10, 100, 1/10, 1/100) under their own projection, STRONG,
    so that the limits and laws of "perspective" are those of the random spans and the
    strong ones are reported beside them, not folded into the worst case over both."""
    if "depth_ratio" not in table or not len(table):
        return table
    r = table["depth_ratio"].astype(np.float64)
    strong = (table["projection"].astype(str) == "perspective") & r.notna() & (
        (r < DEPTH_RATIO[0] * (1 - 1e-9)) | (r > DEPTH_RATIO[1] * (1 + 1e-9)))
    if not strong.any():
        return table
    out = table.copy()
    out["projection"] = out["projection"].astype(str).where(~strong, STRONG)
    return out
LAW_LAMBDA_MAX = 0.25       # the laws are fitted where lambda is small (their asymptotic regime)
MODEL_ZERO = 2.0 ** -96     # a model error under this is 0 (the truths run at >= 128 bits)
ERRORS = ("model", "rounding", "total")


SCANLINE_KEYS = ["light_method", "method", "dtype", "projection", "theta", "lam", "k", "scanline", "beta",
                 "depth_ratio"]


def model_where_run(table: pd.DataFrame) -> pd.DataFrame:
    """The "model" rows of the scanlines that no arithmetic refused, relabelled "model_run".

    A refused scanline (``point_light.shade`` raised: incremental-newton where |P - X|^2 grows
    by 3x or more between neighbouring pixels, a non-finite intermediate) still has an exact
    model, computed in mpmath, and there it may be meaningless (Newton's iteration diverges
    in exact arithmetic: 1e111 under strong perspective); the largest model error of a
    method and its laws are of the scanlines it shades."""
    model = table[table.metric == "model"]
    ref = table[(table.metric == "refused") & (table.value > 0)]
    if not len(ref):
        return model.assign(metric="model_run")
    keys = [c for c in SCANLINE_KEYS if c in table.columns]
    gone = ref[keys].drop_duplicates().assign(_gone=True)
    m = model.merge(gone, on=keys, how="left")
    out = m[m["_gone"].isna()].drop(columns="_gone")
    return out.assign(metric="model_run")


def summarize(table: pd.DataFrame) -> pd.DataFrame:
    """Per (light method, method, dtype, arithmetic, projection, theta, lambda, k, metric):
    the max over scanlines, in intensity units, u and grey levels; "model_run" is "model"
    over the scanlines the method shaded (``model_where_run``)."""
    keys = ["light_method", "method", "dtype", "arithmetic", "projection", "theta", "lam", "k", "metric"]
    table = pd.concat([table, model_where_run(table)], ignore_index=True)
    g = table.groupby(keys, sort=True)
    s = g[["value", "value_u", "value_grey"]].max().reset_index()
    s["scanlines"] = g["scanline"].nunique().values
    return s


INTERPOLATES_L = ("lerp-L", "slerp-L", "two-rotations", "kuijk-blake")


def declared_order(light_method: str, projection: str, against: str = "lam"):
    """The derived exponent of the model error against lambda (``against="lam"``, at fixed k)
    or k (``"k"``, at fixed lambda); None where the model is exact (per-pixel, incremental)
    or follows no power law (``LightMethod.power_law`` False: kuijk-blake, its table step).

    Affine spans: ``LightMethod.model_order`` (paper/math.md sec. 6.3: O(lambda^2) for the
    methods interpolating L; incremental-newton (3/2) e^2 with e ~ lambda / k, so lambda^2
    and k^-2). The L-interpolating models do not depend on k (q = 0).

    Perspective spans: the exact direction is F(s) / |F(s)| with F(s) = (1 - s) zb (P - Xa)
    + s za (P - Xb) (sec. 6.3's homogeneous form), the nlerp of L(0), L(1) with weights
    (1 - s) zb |P - Xa| and s za |P - Xb|: interpolating L with the weights (1 - s), s (or at
    a uniform angle in s) reparametrizes s by s'/(1 - s') = rho s/(1 - s), rho = za |P - Xb| /
    (zb |P - Xa|) -> za / zb, and errs by the angle swept (~ lambda) times |s' - s| ~ |rho - 1|:
    order 1 in lambda unless za = zb. Newton's seed changes by e ~ |dF| / (k |F|), dominated
    by the depth's change (za - zb) / zb, not lambda: order 0 in lambda, still k^-2."""
    lm = pl.LIGHT_METHODS[light_method.partition(":")[0]]
    if lm.model_order is None:
        return None
    if against == "k":
        return -2.0 if lm.newton else 0.0
    if projection == "perspective":
        return 0.0 if lm.newton else 1.0
    return lm.model_order


def _pivot(sub: pd.DataFrame, axis: str) -> pd.DataFrame:
    """(axis value) x (theta, scanline) of the max error: the scanlines of every theta are
    the fit's samples (``fit_exponent`` resamples them)."""
    return sub.groupby([axis, "theta", "scanline"])["value"].max().unstack(["theta", "scanline"]).sort_index()


def exponents(table: pd.DataFrame) -> pd.DataFrame:
    """The model-error laws: least-squares exponent p of max model error ~ lambda^p over
    lambda <= LAW_LAMBDA_MAX at each k, and q of ~ k^q at each lambda (k >= 4), with 95%
    bootstrap intervals over scanlines (``_report.fit_exponent``, the drift study's fit);
    points with a model error under MODEL_ZERO are left out, and a method whose model
    error is under it everywhere is marked ``exact``; so are the scanlines the method refused
    (``model_where_run``)."""
    from ._report import fit_exponent

    t = model_where_run(table)
    out = []
    for (lm, m, dt, proj), g in t.groupby(["light_method", "method", "dtype", "projection"], sort=True):
        for axis, other, sel in (("lam", "k", g[g.lam <= LAW_LAMBDA_MAX]), ("k", "lam", g[g.k >= 4])):
            for at, h in sel.groupby(other, sort=True):
                piv = _pivot(h, axis)
                if len(piv) < 3:
                    continue
                p, lo, hi, npts = fit_exponent(piv.index.values, piv.values, floor=MODEL_ZERO)
                out.append({"light_method": lm, "method": m, "dtype": dt, "projection": proj, "against": axis,
                            "at": float(at), "exponent": p, "ci_lo": lo, "ci_hi": hi, "points": npts,
                            "declared_order": np.nan if (d := declared_order(lm, proj, axis)) is None else d,
                            "max_model_error": float(h.value.max()),
                            "exact": bool(h.value.max() <= MODEL_ZERO),
                            "range_lo": float(piv.index.min()), "range_hi": float(piv.index.max()),
                            "scanlines": piv.shape[1]})
    return pd.DataFrame(out)


def _largest(values, ok):
    """The largest grid value up to which ``ok`` holds at every value (0: not at the first)."""
    if not ok[0]:
        return 0.0
    bad = np.flatnonzero(~ok)
    return float(values[bad[0] - 1]) if len(bad) else float(values[-1])


def _from(values, ok):
    """The least grid value from which ``ok`` holds at every larger one (NaN: not at the last)."""
    if not ok[-1]:
        return float("nan")
    bad = np.flatnonzero(~ok)
    return float(values[bad[-1] + 1]) if len(bad) else float(values[0])


def limits(summary: pd.DataFrame) -> pd.DataFrame:
    """Per (light method, method, dtype, arithmetic, projection) and each k: the closest
    light (largest lambda of the grid) with the total error (max over scanlines and
    theta) within one grey level at every lambda up to it, and within 2x the error of
    per-pixel shading with the same normal method, format and arithmetic; per lambda, the
    largest k likewise; ``within_grey_from``: the least grid value from which it stays within
    one grey level at every larger one (incremental-newton's error falls with k).
    ``within_half_grey``: as ``within_grey`` for half a grey level (the total error), and
    ``model_half_grey`` for the model error alone (|model - exact|, no rounding: where the
    interpolated light direction stays under half a grey level, issue 14). ``at`` is the k
    (rows ``limit == 'lambda'``) or the lambda (``limit == 'k'``) the limit holds at."""
    t = summary[summary.metric == "total"]
    keys = ["light_method", "method", "dtype", "arithmetic", "projection"]
    worst = t.groupby(keys + ["lam", "k"])["value"].max()
    model = summary[summary.metric == "model"].groupby(
        ["light_method", "method", "dtype", "projection", "lam", "k"])["value"].max()
    ref = worst.xs("per-pixel", level="light_method")
    out = []
    for key_, g in worst.groupby(level=keys, sort=True):
        lm, m, dt, ar, proj = key_
        g = g.droplevel(keys)
        r = ref.loc[(m, dt, ar, proj)] if (m, dt, ar, proj) in ref.index.droplevel(["lam", "k"]) else None
        mod = model.loc[(lm, m, dt, proj)] if (lm, m, dt, proj) in model.index.droplevel(["lam", "k"]) else None
        for limit, axis, other in (("lambda", "lam", "k"), ("k", "k", "lam")):
            for at, h in g.groupby(level=other, sort=True):
                h = h.droplevel(other).sort_index()
                vals = h.index.values.astype(np.float64)
                e = h.values
                row = {"light_method": lm, "method": m, "dtype": dt, "arithmetic": ar, "projection": proj,
                       "limit": limit, "at": float(at), "within_grey": _largest(vals, e <= GREY),
                       "within_half_grey": _largest(vals, e <= GREY / 2),
                       "grid_max": float(vals[-1]), "worst_total": float(e.max()),
                       "within_grey_from": _from(vals, e <= GREY)}
                if mod is not None:
                    me = mod.xs(at, level=other).reindex(h.index).values
                    row["model_half_grey"] = _largest(vals, me <= GREY / 2)
                if r is not None:
                    rr = r.xs(at, level=other).reindex(h.index).values
                    row["within_2x_per_pixel"] = _largest(vals, e <= 2 * rr)
                out.append(row)
    return pd.DataFrame(out)


def affine_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Per (dtype, lambda, k): the largest exact intensity change of the affine shortcut
    (``affine`` rows: exact per-pixel shading at the affine t = s against the perspective-
    correct t(s)), the largest over normal methods, theta and scanlines (the report sets it
    beside per-pixel shading's total error)."""
    a = summary[summary.metric == "affine"].groupby(["dtype", "method", "lam", "k"])["value"].max()
    a = a.rename("affine_change").reset_index()
    return a.groupby(["dtype", "lam", "k"])["affine_change"].max().reset_index()
