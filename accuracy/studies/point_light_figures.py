"""The point-light study's three figures: the model error against lambda, the total error
against k, and what the affine shortcut t = s costs under perspective.

Rendering only: every point is read from the study's tables (``point_light_tables.summarize``
and ``affine_table``), as in ``point_light_report``.
"""

from __future__ import annotations

import numpy as np

from .. import point_light as pl
from .point_light_tables import GREY, LAW_LAMBDA_MAX, MODEL_ZERO, declared_order

LAMBDA_AT = 2.0 ** -4       # the light's closeness at which the k limits are quoted (16 span lengths away)
MAIN = "demoivre"           # the normal method of the headline tables and figures (the paper's)


def _lam(v) -> str:
    """lambda as a power of two where it is one (1/64, 2), else its value."""
    import math

    if v == 0:
        return "0 (never)"
    e = math.log2(v)
    if e == int(e):
        return str(int(v)) if e >= 0 else f"1/{int(2 ** -e)}"
    return f"{v:.3g}"


def figures(summ, aff, figures_dir, note: str, mark: str) -> list:
    """The three figures under ``figures_dir`` from the summary and affine tables; ``note``
    (the provenance line) and ``mark`` (the report stamp) go into each one's metadata."""
    from ._report import figure, save

    paths = []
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
    return paths
