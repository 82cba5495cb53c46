"""The point-light study's report: its tables under results/, its figures, paper/point_light.md.

Rendering only: every number comes from the study's table (``point_light_tables.summarize``,
``exponents``, ``limits``, ``affine_table``, and the per-pixel costs its rows carry,
counted from the jaxpr), so nothing here changes a value (the code hash leaves it out, as
it leaves out the part of ``point_light.py`` below its report marker).
"""

from __future__ import annotations

import pandas as pd

from .. import point_light as pl
from .point_light import (BETA_RANGE, COST_COLUMNS, DEPTH_RATIO, GREY, LAW_LAMBDA_MAX, MODEL_ZERO, NAME, PAPER, affine_table, declared_order,
                          STRONG, depth_classes, exponents, limits, summarize)

LAMBDA_AT = 2.0 ** -4       # the light's closeness at which the k limits are quoted (16 span lengths away)
MAIN = "demoivre"           # the normal method of the headline tables (the paper's)
BREAKS_METHODS = (MAIN, "phong")   # the limits table's normal methods (all are in the limits table file)
LAW_TOL = 0.01              # a law's interval "misses" its declared order by more than this


def costs(table: pd.DataFrame) -> pd.DataFrame:
    """One row per (light method, method, dtype, projection): the per-pixel operations its rows carry."""
    cols = [f"cost_{c}" for c in COST_COLUMNS]
    c = table.groupby(["light_method", "method", "dtype", "projection"], sort=True)[cols].first().reset_index()
    return c.rename(columns={f"cost_{x}": x for x in COST_COLUMNS})


def _ratio(v) -> str:
    """A depth ratio: 1/n where it is one, else its value."""
    return f"1/{round(1 / v)}" if v < 1 and abs(1 / v - round(1 / v)) < 1e-9 else f"{v:g}"


def _scanlines_per_case(table) -> str:
    """Scanlines a case, per projection where they differ (perspective adds the strong ones)."""
    n = table.groupby("projection", observed=True)["scanlines"].max()
    vals = {str(p): int(v) for p, v in n.items()}
    if len(set(vals.values())) == 1:
        return str(next(iter(vals.values())))
    return ", ".join(f"{v} {p}" for p, v in sorted(vals.items()))


def _strong(table) -> str:
    """The strong-perspective scanlines (the full grid's ``strong_depths``), in words, or nothing."""
    if "depth_ratio" not in table:
        return ""
    import numpy as np

    r = table.depth_ratio.dropna()
    r = sorted({float(np.round(v, 12)) for v in r if v < DEPTH_RATIO[0] * (1 - 1e-9) or v > DEPTH_RATIO[1] * (1 + 1e-9)})
    return "" if not r else f", and scanlines at zb / za = {', '.join(_ratio(v) for v in r)}"


def _directional_cost(dts) -> str:
    from .. import opcount

    c = opcount.per_pixel(MAIN, "float32" if "float32" in dts else dts[0])
    return " + ".join(f"{c[x]:g} {x}" for x in COST_COLUMNS if c.get(x))


def _pow2(v) -> str:
    """2^e for a power of two, else its value."""
    import math

    e = math.log2(v)
    return f"2^{int(e)}" if e == int(e) else f"{v:.3g}"


def _lam(v) -> str:
    """lambda as a power of two where it is one (1/64, 2), else its value."""
    import math

    if v == 0:
        return "0 (never)"
    e = math.log2(v)
    if e == int(e):
        return str(int(v)) if e >= 0 else f"1/{int(2 ** -e)}"
    return f"{v:.3g}"


def report(table: pd.DataFrame, *, results_dir, figures_dir, paper_dir, quick=False, select=None) -> list:
    """Tables under ``results_dir``, figures under ``figures_dir``, ``paper_dir/point_light.md``;
    a quick report refuses to overwrite a full-grid one, a report of part of the grid one of
    the whole grid (``_report.refuse_quick_over_full``)."""
    from pathlib import Path

    import numpy as np

    from ._report import (figure, fmt_num, full_tables, full_tables_note, markdown, partial_note, provenance_line,
                          refuse_quick_over_full, save, selection, selection_args, stamp, stamp_line,
                          table_provenance, table_tag, write_csv_and_parquet)

    tag = "quick" if quick else "full"
    ttag = table_tag(quick, select)
    refuse_quick_over_full("accuracy.studies.point_light", figures_dir, paper_dir, quick, select)
    mark = stamp(NAME, quick, select)
    classed = depth_classes(table)       # the strong perspectives apart from the random ones
    summ = summarize(classed)
    expo = exponents(classed)
    lim = limits(summ)
    aff = affine_table(summ)
    cost = costs(table)
    paths = []
    for name, df in (("summary", summ), ("exponents", expo), ("limits", lim), ("affine", aff), ("cost", cost)):
        paths += write_csv_and_parquet(df, results_dir, f"point_light_{name}_{ttag}", study=NAME,
                                       **table_provenance(table, quick, select))
    note = f"point-light, {tag} grid{f' (selected: {selection(select)})' if select else ''}; {provenance_line(table)}"
    lms = [m for m in pl.LIGHT_METHODS if m in set(summ.light_method)]
    kmax, lams = int(summ.k.max()), sorted(set(summ.lam))
    dts = [d for d in ("float16", "bfloat16", "float32", "float64") if d in set(summ.dtype)]

    # model error against lambda (exact arithmetic: the models themselves)
    plt, path = figure(figures_dir, "point_light_model_error")
    projs = [p for p in ("affine", "perspective") if p in set(summ.projection)]
    fig, axes = plt.subplots(1, len(projs), figsize=(5 * len(projs), 3.8), squeeze=False)
    mod = summ[(summ.metric == "model") & (summ.k == kmax) & (summ.method == MAIN)]
    dt0 = "float64" if "float64" in dts else dts[-1]
    for j, proj in enumerate(projs):
        ax = axes[0, j]
        for lm in lms:
            g = mod[(mod.light_method == lm) & (mod.projection == proj) & (mod.dtype == dt0)]
            g = g.groupby("lam")["value"].max()
            g = g[g > MODEL_ZERO]
            if len(g):
                ax.loglog(g.index, g.values, "o-", ms=3, label=lm)
        anchor = mod[(mod.light_method == "lerp-L") & (mod.projection == proj) & (mod.dtype == dt0)]
        order = declared_order("lerp-L", proj)
        if len(anchor) and order:
            x = np.array([lams[0], LAW_LAMBDA_MAX])
            y0 = anchor[anchor.lam == lams[0]].value.max() / 3
            ax.loglog(x, y0 * (x / x[0]) ** order, "k--", lw=0.7, label=f"slope {order:g} (derived, lerp-L)")
        ax.axhline(GREY, color="k", ls=":", lw=0.8)
        ax.set_title(f"model error, {MAIN} normals, {proj}, k = {kmax} ({dt0} inputs)", fontsize=8)
        ax.set_xlabel("lambda = span length / light distance")
        ax.set_ylabel("max |model - exact per-pixel|")
    axes[0, 0].legend(fontsize=6)
    paths.append(save(plt, fig, path, note + "; dotted: one 8-bit grey level; per-pixel and incremental: model "
                      "error 0, not drawn", mark))

    # total error against k at lambda = LAMBDA_AT, per format and arithmetic
    plt, path = figure(figures_dir, "point_light_total_error")
    ariths = [a for a in ("numpy", "jax") if a in set(summ.arithmetic)]
    fig, axes = plt.subplots(len(ariths), len(dts), figsize=(4.2 * len(dts), 3.4 * len(ariths)), squeeze=False)
    tot = summ[(summ.metric == "total") & (summ.method == MAIN) & (summ.projection == projs[-1])
               & np.isclose(summ.lam, LAMBDA_AT)]
    for i, ar in enumerate(ariths):
        for j, dt in enumerate(dts):
            ax = axes[i, j]
            for lm in lms:
                g = tot[(tot.light_method == lm) & (tot.dtype == dt) & (tot.arithmetic == ar)]
                g = g.groupby("k")["value"].max()
                if len(g):
                    ax.loglog(g.index, g.values, "o-", ms=3, label=lm)
            ax.axhline(GREY, color="k", ls=":", lw=0.8)
            ax.set_title(f"{dt}, {ar}, lambda = {_lam(LAMBDA_AT)}, {projs[-1]}", fontsize=8)
            ax.set_xlabel("k")
            ax.set_ylabel("max |I - exact per-pixel|")
    axes[0, 0].legend(fontsize=6)
    paths.append(save(plt, fig, path, note + f"; {MAIN} normals; dotted: one 8-bit grey level", mark))

    # the affine shortcut's change against lambda
    plt, path = figure(figures_dir, "point_light_affine")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    a0 = aff[aff.dtype == dts[-1]]
    for k, g in a0.groupby("k"):
        ax.loglog(g.lam, g.affine_change, "o-", ms=3, label=f"k = {int(k)}")
    ax.axhline(GREY, color="k", ls=":", lw=0.8)
    ax.set_xlabel("lambda = span length / light distance")
    ax.set_ylabel("max |I(t(s)) - I(s)|, exact")
    ax.set_title(f"what t = s costs under perspective ({dts[-1]} inputs)", fontsize=8)
    ax.legend(fontsize=6)
    paths.append(save(plt, fig, path, note + "; dotted: one 8-bit grey level", mark))

    md = [f"# Point lights: the paper's third open problem\n",
          f"_Generated by `accuracy sweep point-light{' --quick' if quick else ''}{selection_args(select)}` from "
          f"the results tables (`results/point_light_*_{ttag}.csv`); every number below is read from them. "
          f"{note}._\n",
          partial_note(quick, select),
          intro(table, summ),
          extends(summ, cost, expo),
          "## Cost per pixel\n",
          "Operations per pixel, counted from the jaxpr of the whole pipeline (`point_light.cost.per_pixel`: "
          "the marginal count between two scanline lengths, the per-scanline setup cancelled; a 1/sqrt counts "
          "one `sqrt` and one `div`), with the paper's De Moivre recurrence for the normal, float32. A "
          f"directional light costs De Moivre {_directional_cost(dts)} a pixel, counted the same way "
          "(`accuracy.opcount.per_pixel`, the directional pipeline: the recurrence and I = Re Z_n Ia + Im Z_n It; "
          "the paper's eq. 23 counts the intensity recurrence alone).\n",
          markdown(cost[(cost.method == MAIN) & (cost.dtype == ("float32" if "float32" in dts else dts[0]))]
                   .sort_values(["projection", "light_method"]),
                   ["light_method", "projection"] + list(COST_COLUMNS)),
          "\n## Where each method breaks\n",
          f"Total error (computed against exact per-pixel shading), the largest over theta and scanlines. "
          f"`lambda_grey`: the closest light (largest lambda of the grid, up to {_lam(lams[-1])}) at which the "
          f"error stays within one 8-bit grey level (1/255) at every lambda up to it, for k = {kmax}; "
          f"`lambda_half_grey`: the same within half a grey level (an 8-bit value rounded right); "
          f"`lambda_model_half_grey`: the model error alone (the exact model against exact per-pixel shading, "
          f"no rounding) within half a grey level, the limit of interpolating the light direction (the exact "
          f"per-pixel shading has the exact slerp normal, so this includes a normal method's own model error: "
          f"Phong's normalized lerp, bfloat16's drift); "
          f"`lambda_2x`: within 2x the error of per-pixel shading with the same normal method, format and "
          f"arithmetic; `k_grey`, `k_2x`: the largest k of the grid (up to {kmax}) likewise, at lambda = "
          f"{_lam(LAMBDA_AT)}; `k_grey_from`: the least k from which it stays within one grey level at every "
          f"larger k of the grid (- : not at k = {kmax}; incremental-newton's error falls with k). 0: not even "
          f"at the first grid value.\n",
          breaks_table(lim, markdown, kmax),
          refused_note(table),
          "\n## Model-error laws\n",
          f"Least-squares exponent p of the max model error (exact model against exact per-pixel shading) "
          f"~ lambda^p over lambda <= {_lam(LAW_LAMBDA_MAX)}, at k = {kmax}, and q of ~ k^q at the smallest "
          f"lambda, with 95% bootstrap intervals over scanlines (the drift study's fit); `declared_order`: the "
          f"order derived in paper/math.md sec. 6.3 (`point_light.declared_order`: affine spans "
          f"`LightMethod.model_order`, perspective spans one less for the methods interpolating L and 0 for "
          f"incremental-newton, whose seed error is the depth's change, not lambda's; - where "
          f"the model is exact; `no power law` where `LightMethod.power_law` is False: kuijk-blake's model "
          f"error is slerp-L's plus a step of its cosine table, which does not shrink with lambda). `exact`: "
          f"model error under {_pow2(MODEL_ZERO)} everywhere (the truths run at >= 128 bits).\n",
          laws_table(expo, markdown, kmax, min(lams)),
          "\n## Rounding error\n",
          "Computed values against each method's own exact model (mpmath, the same rounded inputs), the largest "
          "over the grid per projection class, in units of the format's u.\n",
          rounding_table(summ, markdown),
          "\n## Affine against perspective\n",
          "Under a pinhole camera the pixel at screen parameter s shows the surface point X(t(s)), "
          f"t(s) = s za / ((1 - s) zb + s za) (hyperbolic interpolation), with zb / za log-uniform in "
          f"[{_ratio(DEPTH_RATIO[0])}, {_ratio(DEPTH_RATIO[1])}] here{_strong(table)}. "
          "`affine_change`: the largest change of exact per-pixel shading between t(s) and the affine t = s "
          "(what interpolating the surface point linearly in screen space costs), against the total error of "
          "per-pixel shading with the perspective-correct point.\n",
          affine_section(aff, summ, markdown, fmt_num),
          "\n![model error](../figures/point_light_model_error.png)\n"
          "![total error](../figures/point_light_total_error.png)\n"
          "![affine](../figures/point_light_affine.png)\n"]
    full = full_tables(results_dir, [f"point_light_{n}" for n in ("summary", "exponents", "limits")]) if quick else None
    if full is not None:
        (fs, fe, fl), where = full[0].values(), full[1]
        md.insert(6, f"## The same on the full grid (k to {int(fs.k.max())})\n\n"
                     f"_From `point_light_*_full.parquet` in {where} (`accuracy sweep point-light`)._\n\n"
                     + full_tables_note(full) + "\n" + breaks_table(fl, markdown, int(fs.k.max())) + "\n")
    Path(paper_dir).mkdir(parents=True, exist_ok=True)
    p = Path(paper_dir) / PAPER
    p.write_text(stamp_line(NAME, quick, select) + "\n" + "\n".join(md))
    paths.append(p)
    return paths


def intro(table, summ) -> str:
    import math

    lams = sorted(set(summ.lam))
    return (f"A point light at P lights each pixel from its own direction L = (P - X)/|P - X|; the paper shades "
            f"with a constant L and leaves this to future work. Seeded random scanlines (normals at theta = "
            f"{', '.join(f'{t:g}' for t in sorted(set(summ.theta)))}; a span of length 1; the light at distance "
            f"1/lambda from its midpoint, at {math.degrees(BETA_RANGE[0]):.0f}-{math.degrees(BETA_RANGE[1]):.0f} "
            f"degrees to it; lambda = {_lam(lams[0])} .. {_lam(lams[-1])}; "
            f"k = {', '.join(str(int(k)) for k in sorted(set(summ.k)))}; {_scanlines_per_case(table)} scanlines a "
            f"case; formats {', '.join(sorted(set(summ.dtype)))}; seed {', '.join(map(str, sorted(set(table.seed))))}), "
            "for each light method (`accuracy.point_light.LIGHT_METHODS`, paper/math.md sec. 6.3) with the normal "
            f"methods it combines with ({', '.join(sorted(set(summ.method)))}). Three errors a case, per scanline "
            "the max over its pixels: `model` (the method's exact model against exact per-pixel shading: exact "
            "slerp normal, exact L), `rounding` (computed against the exact model), `total` (computed against "
            "exact per-pixel shading); each also in u and grey levels in the tables.\n")


def extends(summ, cost, expo) -> str:
    """What carries over from the paper, in numbers read from the tables."""
    from ._report import fmt_num

    lines = ["## What extends from the paper\n"]
    m = summ[(summ.metric == "model") & (summ.method == MAIN)].groupby("light_method")["value"].max()
    c = cost[(cost.method == MAIN) & (cost.projection == "affine")].groupby("light_method").first()
    t = summ[(summ.metric == "total") & (summ.method == MAIN)]
    if "incremental" in m.index and "per-pixel" in m.index:
        lines.append(f"- Eq. (24), N(n) = Re Z_n Na + Im Z_n Nt, carries over: with it the numerator N . (P - X) "
                     f"is Re Z_n and Im Z_n against two weights linear in n, and |P - X|^2 a quadratic by forward "
                     f"differences (`incremental`). Its model is per-pixel shading's exactly (largest model error "
                     f"{fmt_num(m['incremental'])}, per-pixel's {fmt_num(m['per-pixel'])}), perspective included.")
    if {"incremental", "per-pixel"} <= set(c.index):
        ci, cp = c.loc["incremental"], c.loc["per-pixel"]
        lines.append(f"- The cost claim does not, for the exact methods: their pixel needs its own 1/sqrt "
                     f"(the approximate ones below avoid it). `incremental` costs "
                     f"{fmt_num(ci['mul'])} mul, {fmt_num(ci['add'])} add, {fmt_num(ci['div'])} div, "
                     f"{fmt_num(ci['sqrt'])} sqrt a pixel, per-pixel shading {fmt_num(cp['mul'])} mul, "
                     f"{fmt_num(cp['add'])} add, {fmt_num(cp['div'])} div, {fmt_num(cp['sqrt'])} sqrt.")
    for lm, text in (("two-rotations", "the product-to-sum identities turn slerp-L into two directional "
                                       "scanlines of the paper's kind, no square root, division or "
                                       "trigonometric call a pixel"),
                     ("incremental-newton", "one Newton step seeded with the previous pixel's 1/sqrt, no "
                                            "square root or division")):
        if lm in c.index and lm in m.index:
            r = c.loc[lm]
            run = summ[(summ.metric == "model_run") & (summ.method == MAIN) & (summ.light_method == lm)]
            refused = summ[(summ.metric == "refused") & (summ.method == MAIN) & (summ.light_method == lm)]
            share = (f"; it refused a scanline in {float((refused.value > 0).mean()):.0%} of the grid's cases "
                     f"(below)") if len(refused) and (refused.value > 0).any() else ""
            lines.append(f"- `{lm}`: {text} ({fmt_num(r['mul'])} mul, {fmt_num(r['add'])} add a pixel); "
                         f"largest model error over the scanlines it shades {fmt_num(run.value.max() if len(run) else m[lm])}"
                         f"{share}.")
    dt, kmax = law_format(expo), int(summ.k.max())
    rows = law_rows(expo, kmax, float(summ.lam.min())) if len(expo) else expo
    orders = {}
    for proj in ("affine", "perspective"):
        e = rows[(rows.against == "lam") & (rows.projection == proj) & ~rows.exact] if len(rows) else rows
        if not len(e):
            continue
        kk = kmax
        e = e.set_index("light_method")
        orders[proj] = e.exponent
        parts = [f"`{lm}` {fmt_num(r.exponent)} [{fmt_num(r.ci_lo)}, {fmt_num(r.ci_hi)}] ({_declared(lm, r)})"
                 for lm, r in e.iterrows()]
        lines.append(f"- {proj.capitalize()} spans, model error ~ lambda^p at k = {int(kk)} ({MAIN} normals, "
                     f"the exact model on {dt}-rounded inputs, as in the laws table): " + ", ".join(parts) + ".")
    if {"affine", "perspective"} <= set(orders):
        a, b = orders["affine"], orders["perspective"]
        both = [lm for lm in a.index.intersection(b.index) if pl.LIGHT_METHODS[lm].power_law
                and declared_order(lm, "affine") is not None]
        drop = [lm for lm in both if b[lm] < a[lm] - 0.5]
        if drop:
            lines.append(f"- Under perspective the fitted order drops ({', '.join(f'`{lm}`' for lm in drop)}): the "
                         "exact L is the nlerp of L(0), L(1) with weights (1 - s) zb |P - Xa| and s za |P - Xb|, so "
                         "interpolating with (1 - s), s reparametrizes s and errs by O(lambda |za / zb - 1|); "
                         "Newton's seed changes with the depth, not lambda (`point_light.declared_order`).")
    misses = outside(rows) if len(rows) else []
    if misses:
        lines.append(f"- Laws of the table whose 95% interval misses the derived order (by more than {LAW_TOL:g}; "
                     "the derived orders are asymptotic, the grid is not): " + "; ".join(misses) + ".")
    elif len(rows):
        lines.append(f"- Every law of the table has its derived order within its 95% interval (+- {LAW_TOL:g}).")
    return "\n".join(lines) + "\n"


def law_format(expo) -> str:
    """The format whose rounded inputs the laws table and the prose quote: float32 where the grid has it."""
    dts = sorted(set(expo.dtype)) if len(expo) else []
    return "float32" if "float32" in dts or not dts else dts[-1]


def law_rows(expo, kmax, lam_min):
    """The laws table's rows: De Moivre normals, law_format's inputs, against lambda at k = kmax and against
    k at the smallest lambda."""
    import numpy as np

    e = expo[(expo.method == MAIN) & (expo.dtype == law_format(expo))]
    return e[((e.against == "lam") & (e["at"] == kmax)) | ((e.against == "k") & np.isclose(e["at"], lam_min))]


def _declared(lm, r) -> str:
    law = pl.LIGHT_METHODS[lm.partition(":")[0]]
    if not law.power_law:
        return "no power law: " + law.law.partition(":")[0]
    return f"derived {_fmt(r.declared_order)}"


def _fmt(v) -> str:
    from ._report import fmt_num

    return "-" if v != v else fmt_num(v)


def outside(expo, tol=None) -> list:
    """Each fitted law (against lambda or k) whose 95% interval misses its declared order by more than
    ``tol`` (LAW_TOL: the fit's printed precision, so 2 [2, 2.02] against 2 is no miss), in words."""
    tol = LAW_TOL if tol is None else tol
    out = []
    for _, r in expo[~expo.exact & expo.declared_order.notna()].iterrows():
        if not (r.ci_lo - tol <= r.declared_order <= r.ci_hi + tol):
            ax = "lambda" if r.against == "lam" else "k"
            at = f"k = {int(r['at'])}" if r.against == "lam" else f"lambda = {_lam(r['at'])}"
            out.append(f"`{r.light_method}` {r.projection} against {ax} at {at}: {_fmt(r.exponent)} "
                       f"[{_fmt(r.ci_lo)}, {_fmt(r.ci_hi)}] vs derived {_fmt(r.declared_order)}")
    return out


def refused_note(table: pd.DataFrame) -> str:
    """Where ``point_light.shade`` refused a scanline (a non-finite intermediate), in words:
    those cases count as an infinite error above (no limit passes them)."""
    r = table[(table.metric == "refused") & (table.value > 0)]
    if r.empty:
        return "\n_No scanline of this grid was refused by `point_light.shade`._\n"
    cases = int((table.metric == "rounding").sum())
    parts = []
    for (lm, dt, ar), g in r.groupby(["light_method", "dtype", "arithmetic"], sort=True):
        ratios = sorted(set(float(v) for v in g.depth_ratio.dropna()))
        where = (f" at zb / za in {{{', '.join(_ratio(v) for v in ratios)}}}" if ratios else "")
        parts.append(f"`{lm}` {dt} ({ar}): {len(g)}{where}")
    return (f"\nRefused by `point_light.shade` (incremental-newton: where |P - X|^2 grows by "
            f"{pl.kernels.NEWTON_RATIO:g}x or more between neighbouring pixels, which its Newton step cannot "
            f"follow, at few pixels a span and near lights; the others: a non-finite intermediate, the strong "
            f"perspectives of paper/math.md sec. 6.3), counted above as an infinite error: {len(r)} of "
            f"{cases} scanline cases; "
            + "; ".join(parts) + ".\n")


def breaks_table(lim, markdown, kmax) -> str:
    import numpy as np

    keys = ["light_method", "method", "dtype", "arithmetic", "projection"]
    a = lim[(lim.limit == "lambda") & (lim["at"] == kmax)].set_index(keys)
    b = lim[(lim.limit == "k") & np.isclose(lim["at"], LAMBDA_AT)].set_index(keys)
    a, b = (x[x.index.get_level_values("method").isin(BREAKS_METHODS)] for x in (a, b))
    t = pd.DataFrame({"lambda_grey": a.within_grey, "lambda_half_grey": a.within_half_grey,
                      "lambda_model_half_grey": a.get("model_half_grey"), "lambda_2x": a.get("within_2x_per_pixel"),
                      "k_grey": b.within_grey, "k_grey_from": b.within_grey_from,
                      "k_2x": b.get("within_2x_per_pixel")}).reset_index()

    order = {m: i for i, m in enumerate(pl.LIGHT_METHODS)}
    t = t.sort_values(["projection", "dtype", "arithmetic", "method", "light_method"],
                      key=lambda s: s.map(order) if s.name == "light_method" else s)
    for c in ("lambda_grey", "lambda_half_grey", "lambda_model_half_grey", "lambda_2x"):
        t[c] = t[c].map(lambda v: "-" if v != v else _lam(v))
    return markdown(t, keys + ["lambda_grey", "lambda_half_grey", "lambda_model_half_grey", "lambda_2x", "k_grey",
                               "k_grey_from", "k_2x"]) + \
        (f"\n\n_`affine`: the surface point linear in screen space; `perspective`: the random perspective spans "
         f"(zb / za in [{_ratio(DEPTH_RATIO[0])}, {_ratio(DEPTH_RATIO[1])}]); `{STRONG}`: the scanlines at zb / za = "
         f"10, 100, 1/10, 1/100 (float16: not 100), where the grid has them, whose worst cases are the "
         f"cancellation of paper/math.md sec. 6.3 (4 scanlines a case: a limit there is theirs alone). "
         f"Normal methods {', '.join(BREAKS_METHODS)}; the others are in `results/point_light_limits_full.parquet`._\n")


def laws_table(expo, markdown, kmax, lam_min) -> str:
    if expo.empty:
        return "_No law to fit on this grid._\n"
    e = law_rows(expo, kmax, lam_min).copy()
    dt = law_format(expo)
    e["declared_order"] = [("no power law: " + pl.LIGHT_METHODS[lm.partition(":")[0]].law.partition(":")[0])
                           if not pl.LIGHT_METHODS[lm.partition(":")[0]].power_law else _fmt(d)
                           for lm, d in zip(e.light_method, e.declared_order)]
    e["against"] = e.against.map({"lam": "lambda", "k": "k"})
    order = {m: i for i, m in enumerate(pl.LIGHT_METHODS)}
    e = e.sort_values(["against", "projection", "light_method"],
                      key=lambda s: s.map(order) if s.name == "light_method" else s)
    return markdown(e, ["light_method", "projection", "against", "at", "exponent", "ci_lo", "ci_hi", "declared_order",
                        "exact", "max_model_error", "points"]) + f"\n\n_{MAIN} normals, {dt} inputs._\n"


def rounding_table(summ, markdown) -> str:
    import numpy as np

    r = summ[(summ.metric == "rounding") & (summ.method == MAIN)]
    r = r[np.isfinite(r.value_u)]          # a refused scanline's error is infinite: counted below
    t = r.groupby(["projection", "dtype", "arithmetic", "light_method"])["value_u"].max().unstack("light_method")
    t = t[[m for m in pl.LIGHT_METHODS if m in t.columns]].reset_index()
    return markdown(t) + (f"\n\n_{MAIN} normals, max over theta, lambda, k and the scanlines each method shaded "
                          f"(the refused ones are counted in the previous section), per projection class (the "
                          f"strong perspectives' are the cancellation of F0 + s F1, paper/math.md sec. 6.3); u = "
                          f"unit roundoff._\n")


def affine_section(aff, summ, markdown, fmt_num) -> str:
    kmax = int(summ.k.max())
    a = aff[aff.k == kmax]
    pp = summ[(summ.metric == "total") & (summ.light_method == "per-pixel") & (summ.method == MAIN)
              & (summ.projection == "perspective") & (summ.k == kmax)]
    pp = pp.groupby(["dtype", "lam"])["value"].max().rename("per_pixel_total").reset_index()
    t = a.merge(pp, on=["dtype", "lam"], how="left")
    t["lam"] = t.lam.map(_lam)
    return markdown(t, ["dtype", "lam", "k", "affine_change", "per_pixel_total"]) + \
        f"\n\n_k = {kmax}; per-pixel total error: {MAIN} normals, largest over both arithmetics._\n"
