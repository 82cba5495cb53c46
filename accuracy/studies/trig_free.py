"""Trig-free setups, the paper's first open problem: cost against worst error.

For every setup (the exact ``acos`` and ``atan2``, and the trig-free ``maclaurin:N``,
``maclaurin-half:N``, ``halving:N``, ``table:N`` of ``accuracy.setup``), every format
and k in [1, 4096], De Moivre is run on seeded scanlines at angles over [0, pi) and
compared with the exact slerp curve of the rounded inputs (what the viewer gets:
truncation + rounding), and the setup's own outputs with the exact angles. The report
counts each setup's operations per scanline from its jaxpr (as ``accuracy.opcount``
does per pixel) and draws cost against worst error: a Pareto front.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import shade
from ..dtypes import resolve as resolve_dtype
from ..samples import scanlines
from ..setup import SETUPS, parse
from ..sweep.grid import Block, Grid
from . import _pipeline
from ._exact import exact_angles
from ._measure import abs_err, truth_prec
from .small_angle import _rows_by_theta, opposite, safe

NAME = "trig_free"
SIN_MIN = 0.05
TRIG_WEIGHT = 20   # one trig call counted as 20 arithmetic operations in the cost axis


def thetas(quick: bool):
    small = np.logspace(-7, 0, 8 if quick else 15)
    mid = [1.3, 1.8, 2.3, 2.8] if quick else [1.2, 1.5, 1.8, 2.1, 2.4, 2.7, 3.0]
    near_pi = np.pi - np.array([1e-2, 1e-4, 1e-6])
    return [0.0] + [float(t) for t in small] + mid + [float(t) for t in near_pi]


def setups(quick: bool):
    if quick:
        return ["acos", "atan2", "maclaurin:4", "maclaurin:8", "maclaurin:16", "maclaurin-half:4",
                "maclaurin-half:8", "maclaurin-half:16", "halving:1", "halving:2", "halving:3", "halving:4",
                "halving:6", "table:16", "table:64", "table:256"]
    return (["acos", "atan2"] + [f"maclaurin:{n}" for n in (2, 4, 6, 8, 12, 16, 24, 32)]
            + [f"maclaurin-half:{n}" for n in (2, 4, 6, 8, 12, 16, 24, 32)]
            + [f"halving:{n}" for n in (1, 2, 3, 4, 5, 6, 8)]
            + [f"table:{n}" for n in (8, 16, 32, 64, 128, 256, 1024, 4096)])


def grid(quick: bool = False) -> Grid:
    if quick:
        ks, dtypes, arith, n = [1, 2, 3, 16, 64, 256, 1024, 4096], ["float32", "float16"], ["numpy"], 4
    else:
        ks = [1, 2, 3, 5, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096]
        dtypes, arith, n = ["float16", "bfloat16", "float32", "float64"], ["numpy", "jax"], 8
    b = Block("setups", {"dtype": dtypes, "k": ks, "setup": setups(quick), "arithmetic": arith},
              chunk_by=("dtype", "k"), fixed={"scanlines": n, "seed": 0, "theta": thetas(quick)})
    return Grid(NAME, (b,))


def chunk_cost(params) -> float:
    return float(params["k"]) + 50.0


def run_chunk(params, cache) -> pd.DataFrame:
    dtype, k = params["dtype"], int(params["k"])
    th = np.repeat(np.asarray(params["theta"], np.float64), params["scanlines"])
    na, nb, light, _ = scanlines(len(th), th, seed=params["seed"])
    n = len(th)
    prec = truth_prec(dtype)
    skip = opposite(na, nb, k, dtype)
    ideal = safe(lambda i: cache.ideal("slerp", na[i], nb[i], light[i], k, dtype=dtype, prec=prec), n, k, skip)
    undefined = ~np.isfinite(ideal).all(axis=1)
    ex_t, ex_c, ex_s = exact_angles(na, nb, k, dtype, prec)
    rows = []
    for setup in params["setup"]:
        for arith in params["arithmetic"]:
            base = {"setup": setup, "arithmetic": arith}
            got = safe(lambda i: shade("demoivre", na[i], nb[i], light[i], k, dtype=dtype, backend=arith,
                                       setup=setup), n, k, skip)
            rows += _rows_by_theta(th, abs_err(got, ideal).max(axis=1), base, "vs_ideal")
            f = _pipeline.fields(na, nb, light, k, dtype=dtype, backend=arith, setup=setup)
            for metric, ref, val in (("theta_abs", ex_t, f["theta"]), ("cos_phi_abs", ex_c, f["cos_phi"]),
                                     ("sin_phi_abs", ex_s, f["sin_phi"])):
                e = np.abs(np.asarray(val, np.float64) - ref)
                rows += _rows_by_theta(th, np.where(undefined, np.nan, e), base, metric)
    df = pd.DataFrame(rows)
    df.insert(0, "method", "demoivre")
    df.insert(1, "dtype", dtype)
    df.insert(2, "k", k)
    df["trig_free"] = df["setup"].map(lambda s: parse(s).setup.trig_free)
    df["seed"] = int(params["seed"])
    df["scanlines"] = int(params["scanlines"])
    df["truth_prec"] = prec
    df["unit_roundoff"] = resolve_dtype(dtype).unit_roundoff
    return df


# -- cost ---------------------------------------------------------------------------

def setup_cost(spec: str, dtype: str = "float32") -> dict:
    """Operations per scanline of the angle setup alone, counted from its jaxpr: the
    geometry (c, Nt, s) both share is traced separately and subtracted."""
    import jax
    import jax.numpy as jnp

    from .. import backends
    from .. import setup as setup_mod
    from ..ops import ArrayOps
    from ..opcount import categorize, count_jaxpr

    fmt = resolve_dtype(dtype)
    ops = ArrayOps(jnp)
    bk = backends.jax_backend()
    choice = parse(spec)

    def geo_only(na, nb, k):
        return setup_mod.geometry(na, nb, ops)

    def full(na, nb, k):
        geo = setup_mod.geometry(na, nb, ops)
        return geo, choice.angles(geo, k, ops, lambda a, b: bk.exact_ratio(a, b, fmt))

    args = (jax.ShapeDtypeStruct((1, 3), fmt.np_dtype), jax.ShapeDtypeStruct((1, 3), fmt.np_dtype),
            jax.ShapeDtypeStruct((1,), jnp.int32))
    with backends.precision_scope(fmt):
        cf = count_jaxpr(jax.make_jaxpr(full)(*args))
        cg = count_jaxpr(jax.make_jaxpr(geo_only)(*args))
    diff = {key: cf.get(key, 0) - cg.get(key, 0) for key in set(cf) | set(cg)}
    cat = categorize(diff)
    cat["lookup"] = diff.get("gather", 0) + diff.get("dynamic_slice", 0)
    cat["select"] = sum(v for key, v in diff.items() if key in ("select_n", "lt", "gt", "le", "ge", "floor",
                                                               "clamp", "max", "min", "abs"))
    cat["cost"] = cat["mul"] + cat["add"] + cat["div"] + cat["sqrt"] + cat["lookup"] + TRIG_WEIGHT * cat["trig"]
    return cat


# -- report ---------------------------------------------------------------------------

def worst(table: pd.DataFrame) -> pd.DataFrame:
    """Per (setup, dtype, arithmetic): worst error over theta and k, with and without the
    angles near pi (where the tangent's conditioning, not the setup, decides)."""
    t = table[table.metric == "vs_ideal"]
    rows = []
    for key, g in t.groupby(["setup", "dtype", "arithmetic"]):
        inner = g[np.sin(g.theta) >= SIN_MIN]
        away = g[g.theta <= np.pi - SIN_MIN]
        w = away.sort_values("value").iloc[-1]
        rows.append({"setup": key[0], "dtype": key[1], "arithmetic": key[2],
                     "trig_free": bool(g.trig_free.iloc[0]),
                     "worst": away.value.max(), "worst_theta": w.theta, "worst_k": int(w.k),
                     "worst_sin_ge_0.05": inner.value.max(), "worst_all_theta": g.value.max(),
                     "theta_abs_max": table[(table.metric == "theta_abs") & (table.setup == key[0])
                                            & (table.dtype == key[1]) & (table.arithmetic == key[2])
                                            & (table.theta <= np.pi - SIN_MIN)].value.max()})
    return pd.DataFrame(rows)


def report(table: pd.DataFrame, *, results_dir="results", figures_dir="figures", paper_dir="paper",
           quick=False) -> list:
    from pathlib import Path

    from ._report import figure, fmt_num, markdown, provenance_line, save, write_csv_and_parquet

    tag = "quick" if quick else "full"
    w = worst(table)
    costs = pd.DataFrame([{"setup": s, **setup_cost(s)} for s in sorted(set(table.setup))])
    w = w.merge(costs, on="setup", how="left")
    ref = w[w.setup.isin(["acos", "atan2"])].set_index(["setup", "dtype", "arithmetic"])["worst"]
    w["ratio_to_acos"] = [r.worst / ref.get(("acos", r.dtype, r.arithmetic), np.nan) for r in w.itertuples()]
    w["ratio_to_atan2"] = [r.worst / ref.get(("atan2", r.dtype, r.arithmetic), np.nan) for r in w.itertuples()]
    paths = write_csv_and_parquet(w, results_dir, f"trig_free_pareto_{tag}", study="trig_free", grid=tag)
    note = f"trig_free, {tag} grid; {provenance_line(table)}; numpy arithmetic"
    dts = [d for d in ("float16", "bfloat16", "float32", "float64") if d in set(w.dtype)]

    plt, path = figure(figures_dir, "trig_free_pareto")
    fig, axes = plt.subplots(1, len(dts), figsize=(5 * len(dts), 4.2), squeeze=False)
    for j, dt in enumerate(dts):
        ax = axes[0, j]
        g = w[(w.dtype == dt) & (w.arithmetic == "numpy")]
        for fam, gg in g.groupby(g.setup.str.split(":").str[0]):
            gg = gg.sort_values("cost")
            ax.loglog(gg.cost, np.maximum(gg.worst, 1e-18), "o-" if fam not in ("acos", "atan2") else "*",
                      ms=5 if fam not in ("acos", "atan2") else 12, label=fam)
            for r in gg.itertuples():
                ax.annotate(r.setup.split(":")[-1] if ":" in r.setup else "", (r.cost, max(r.worst, 1e-18)),
                            fontsize=5)
        pts = g.sort_values("cost")
        best, front = np.inf, []
        for r in pts.itertuples():
            if r.worst < best:
                best = r.worst
                front.append((r.cost, r.worst))
        if front:
            ax.step(*zip(*front), where="post", color="0.6", lw=0.8, zorder=0)
        ax.set_title(f"{dt}: worst |I - exact slerp|, theta <= pi - 0.05, k <= {int(table.k.max())}", fontsize=8)
        ax.set_xlabel(f"operations per scanline (trig call = {TRIG_WEIGHT})")
    axes[0, 0].legend(fontsize=6)
    paths.append(save(plt, fig, path, note))

    plt, path = figure(figures_dir, "trig_free_error_vs_theta")
    fig, axes = plt.subplots(1, len(dts), figsize=(4.6 * len(dts), 3.8), squeeze=False)
    t = table[(table.metric == "vs_ideal") & (table.arithmetic == "numpy")]
    for j, dt in enumerate(dts):
        ax = axes[0, j]
        g = t[t.dtype == dt].groupby(["setup", "theta"])["value"].max().reset_index()
        best = w[(w.dtype == dt) & (w.arithmetic == "numpy")].sort_values("worst")
        show = ["acos", "atan2"] + [s for s in best.setup if parse(s).setup.trig_free][:4]
        for s_name in show:
            gg = g[(g.setup == s_name) & (g.theta > 0)].sort_values("theta")
            ax.loglog(gg.theta, np.maximum(gg.value, 1e-18), "o-", ms=3, label=s_name)
        ax.set_title(f"{dt}: worst over k", fontsize=9)
        ax.set_xlabel("theta")
    axes[0, 0].legend(fontsize=6)
    paths.append(save(plt, fig, path, note))

    lines = ["# Trig-free setups: the paper's open problem\n",
             f"_Generated by `accuracy sweep trig-free{' --quick' if quick else ''}` from "
             f"`results/trig_free_pareto_{tag}.csv`; numbers are read from the table. {note}._\n",
             "De Moivre on random scanlines at angles over [0, pi) and k in "
             f"{sorted(set(int(k) for k in table.k))}; worst |I - exact slerp| over theta <= pi - 0.05 "
             "(near pi the tangent's conditioning, u / sin(theta), is the same for every setup; the column "
             "`worst_all_theta` includes it). Costs: operations of the angle setup alone per scanline, from "
             f"its jaxpr (float32); a trig call is counted as {TRIG_WEIGHT}.\n",
             "## Conclusions in numbers\n"]
    for dt in ("float32", "float16", "float64"):
        g = w[(w.dtype == dt) & (w.arithmetic == "numpy")]
        if not len(g):
            continue
        tf = g[g.trig_free].sort_values(["worst", "cost"])
        b = tf.iloc[0]
        acos_w = g[g.setup == "acos"].worst.iloc[0]
        atan_w = g[g.setup == "atan2"].worst.iloc[0]
        within = g[g.trig_free & (g.worst <= 2 * acos_w)].sort_values("cost")
        cheap = (f" The cheapest trig-free setup within 2x of acos is `{within.iloc[0].setup}` "
                 f"({fmt_num(within.iloc[0].cost)} operations, worst {fmt_num(within.iloc[0].worst)})."
                 if len(within) else " No trig-free setup here is within 2x of acos.")
        lines.append(f"- {dt}: the best trig-free setup is `{b.setup}` with worst error {fmt_num(b.worst)} "
                     f"({fmt_num(b.ratio_to_acos)}x the exact acos setup's {fmt_num(acos_w)}, "
                     f"{fmt_num(b.ratio_to_atan2)}x atan2's {fmt_num(atan_w)}), at {fmt_num(b.cost)} operations "
                     f"per scanline and no trigonometric call (acos: {fmt_num(g[g.setup == 'acos'].cost.iloc[0])})."
                     + cheap)
    lines += ["\n## Every setup\n",
              markdown(w[w.arithmetic == "numpy"].sort_values(["dtype", "setup"]),
                       ["setup", "dtype", "worst", "worst_theta", "worst_k", "worst_all_theta", "theta_abs_max",
                        "ratio_to_acos", "mul", "add", "div", "sqrt", "trig", "lookup", "cost"]),
              "\n![Pareto](../figures/trig_free_pareto.png)\n![error vs theta](../figures/trig_free_error_vs_theta.png)\n"]
    Path(paper_dir).mkdir(parents=True, exist_ok=True)
    p = Path(paper_dir) / "trig_free.md"
    p.write_text("\n".join(lines))
    paths.append(p)
    return paths
