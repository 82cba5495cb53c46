"""Bounds: the derived rounding-error bound (``accuracy.analysis``) against the measured error.

For every method, format and arithmetic, on the corner designs of ``accuracy.samples``
(random scanlines; theta log-uniform from 4u to 30 sqrt(u); theta within 64u of pi; the
light along the tangent Nt), seeded apart from every seed a bound was ever looked at with,
and k from 1 up, each scanline's computed intensities are compared with
``accuracy.truth`` and with the per-pixel bound. Per scanline it records

- ``over``: samples where the measured error exceeds the bound (soundness: must be 0);
- ``max_err``, ``max_bound``: the largest measured error and the largest bound;
- ``tightness``: max bound / max error (how far the worst case is from what happens);
- ``finite``: whether the bound is finite at every sample (an infinite bound is sound
  and useless: the report counts them);
- ``closed``: the method's closed-form a-priori bound (``Method.bound``, at the angle of
  the rounded normals), ``closed_over`` (1 where the measured error exceeds it: must be
  0) and ``closed_vs_analysis`` (closed form / per-pixel bound, both at their max over n).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import analysis, shade
from ..dtypes import resolve as resolve_dtype
from ..methods import METHODS
from ..samples import CORNERS, corners, rounded_theta, views
from ..sweep.grid import Block, Grid
from ._measure import truth_prec

NAME = "bounds"
PROBABILITY = 1 - 1e-6       # the probabilistic closed form's confidence, per scanline


def grid(quick: bool = False) -> Grid:
    if quick:
        dtypes, ks, n, seeds = ["float32", "float16"], [1, 8, 64], 6, [1000]
        adv = dict(ks=[8], population=12, generations=6)
    else:
        # 14 methods x 4 formats x 2 arithmetics x 4 designs x 700 scanlines x 5 k: 1,568,000 cases
        dtypes, ks, n, seeds = ["float16", "bfloat16", "float32", "float64"], [1, 2, 8, 64, 512], 700, [1000]
        adv = dict(ks=[1, 2, 4, 8], population=32, generations=20)
    main = Block("bounds", {"method": list(METHODS), "dtype": dtypes, "design": list(CORNERS), "seed": seeds,
                            "arithmetic": ["numpy", "jax"]},
                 chunk_by=("method", "dtype", "design", "seed"), fixed={"scanlines": n, "ks": ks})
    blocks = [main]
    if not quick:
        # the long scanlines, in the formats that reach them (the 16-bit ones pass 0.05 first)
        blocks.append(Block("long", {"method": list(METHODS), "dtype": ["float32", "float64"],
                                     "design": list(CORNERS), "seed": [2000], "arithmetic": ["numpy", "jax"]},
                            chunk_by=("method", "dtype", "design", "seed"),
                            fixed={"scanlines": 4, "ks": [4096, 65536]}))
    # the Blinn term max(0, H.N)^s (``analysis.bound`` with view and shininess): every corner
    # design, views uniform and a third with H near a normal facing the light (the highlight,
    # ``samples.views``), exponents every format holds; no closed form covers it, so only the
    # per-pixel bound is measured
    if quick:
        spec = dict(dtypes=dtypes, designs=["random", "small"], n=6, ks=[8], shininess=[16.0])
    else:
        # 14 methods x 4 formats x 2 arithmetics x 4 designs x 200 scanlines x 3 k x 3 s: 806,400 cases
        spec = dict(dtypes=dtypes, designs=list(CORNERS), n=200, ks=[1, 8, 64], shininess=[4.0, 32.0, 512.0])
    blocks.append(Block("specular", {"method": list(METHODS), "dtype": spec["dtypes"], "design": spec["designs"],
                                     "seed": [4000], "arithmetic": ["numpy", "jax"]},
                        chunk_by=("method", "dtype", "design", "seed"),
                        fixed={"scanlines": spec["n"], "ks": spec["ks"], "shininess": spec["shininess"]}))
    blocks.append(Block("adversarial", {"method": list(METHODS), "dtype": dtypes, "seed": [3000],
                                        "arithmetic": ["numpy", "jax"]},
                        chunk_by=("method", "dtype", "seed"), fixed=adv))
    return Grid(NAME, tuple(blocks))


def chunk_cost(params) -> float:
    if params.get("block") == "adversarial":
        return float(params["population"] * params["generations"] * sum(params["ks"]))
    return float(params["scanlines"] * sum(params["ks"]) * len(params.get("shininess", [None])))


def run_adversarial(params) -> pd.DataFrame:
    """The adversarial block: ``studies.adversarial.search`` per (arithmetic, k)."""
    from .adversarial import search

    rows = []
    for arith in params["arithmetic"]:
        for k in params["ks"]:
            r = search(params["method"], params["dtype"], arith, int(k), seed=int(params["seed"]) + int(k),
                       population=int(params["population"]), generations=int(params["generations"]))
            base = dict(arithmetic=arith, k=int(k), scanline=0, theta=r["theta"])
            rows += [dict(base, metric=m, value=float(r[m])) for m in
                     ("worst_err", "closed", "score", "per_pixel", "per_pixel_score", "evaluated")]
    df = pd.DataFrame(rows, columns=["arithmetic", "k", "scanline", "theta", "metric", "value"])
    df.insert(0, "method", params["method"])
    df.insert(1, "dtype", params["dtype"])
    df.insert(2, "design", "adversarial")
    df["setup"] = "acos"
    df["seed"] = int(params["seed"])
    df["scanlines"] = int(params["population"])
    df["truth_prec"] = truth_prec(params["dtype"])
    df["unit_roundoff"] = resolve_dtype(params["dtype"]).unit_roundoff
    df["model"] = (f"evolution strategy, population {params['population']}, {params['generations']} generations "
                   "(accuracy.studies.adversarial)")
    return df


def run_specular(params, cache) -> pd.DataFrame:
    """The specular block: per scanline, k and exponent, the Blinn term's measured error
    against its per-pixel bound (``analysis.bound`` with ``view`` and ``shininess``)."""
    method, dtype, design = params["method"], params["dtype"], params["design"]
    seed = int(params["seed"]) + 17 * list(CORNERS).index(design)
    na, nb, light, theta = corners(dtype, design, int(params["scanlines"]), seed=seed)
    view, at_highlight = views(na, nb, light, seed=seed + 7)
    prec = truth_prec(dtype)
    rows = []
    for k in (int(k) for k in params["ks"]):
        for s in (float(s) for s in params["shininess"]):
            try:
                exact = cache.shade(method, na, nb, light, k, dtype=dtype, prec=prec, view=view, shininess=s)
            except ValueError:        # antipodal rounded normals, or a view opposite to the light
                continue
            for arith in params["arithmetic"]:
                kw = dict(dtype=dtype, backend=arith, view=view, shininess=s)
                try:
                    got = shade(method, na, nb, light, k, **kw).astype(np.float64)
                except ValueError:    # a non-finite result (refused by shade): no case
                    continue
                b = analysis.bound(method, na, nb, light, k, **kw)
                err = np.abs(got - exact)
                with np.errstate(divide="ignore", invalid="ignore"):
                    tight = np.where(err.max(axis=-1) > 0, b.max(axis=-1) / err.max(axis=-1), np.inf)
                for i in range(len(theta)):
                    base = dict(arithmetic=arith, k=k, scanline=i, theta=float(theta[i]), shininess=s)
                    rows += [dict(base, metric="over", value=float((err[i] > b[i]).sum())),
                             dict(base, metric="max_err", value=float(err[i].max())),
                             dict(base, metric="max_value", value=float(np.abs(exact[i]).max())),
                             dict(base, metric="highlight", value=float(at_highlight[i])),
                             dict(base, metric="max_bound", value=float(b[i].max())),
                             dict(base, metric="tightness", value=float(tight[i])),
                             dict(base, metric="finite", value=float(np.isfinite(b[i]).all()))]
    df = pd.DataFrame(rows, columns=["arithmetic", "k", "scanline", "theta", "shininess", "metric", "value"])
    return _provenance(df, params, seed, prec, term="specular")


def _provenance(df, params, seed, prec, term):
    """The columns every row of a per-pixel block carries."""
    from .. import libm

    dtype = params["dtype"]
    df.insert(0, "method", params["method"])
    df.insert(1, "dtype", dtype)
    df.insert(2, "design", params["design"])
    df["term"] = term
    df["setup"] = "acos"
    df["seed"] = seed
    df["scanlines"] = int(params["scanlines"])
    df["truth_prec"] = prec
    df["unit_roundoff"] = resolve_dtype(dtype).unit_roundoff
    df["model"] = "ball arithmetic, per-operation (1+d)+h, libm declared errors"
    # which declarations were in force, per arithmetic: measured, or the documented worst
    # cases where this machine's loops are not the ones measured (the bound is looser there)
    df["libm"] = df.arithmetic.map({a: libm.in_force(dtype, a) for a in ("numpy", "jax")})
    return df


def run_chunk(params, cache) -> pd.DataFrame:
    if params.get("block") == "adversarial":
        return run_adversarial(params)
    if params.get("block") == "specular":
        return run_specular(params, cache)
    method, dtype, design = params["method"], params["dtype"], params["design"]
    seed = int(params["seed"]) + 17 * list(CORNERS).index(design)
    na, nb, light, theta = corners(dtype, design, int(params["scanlines"]), seed=seed)
    prec = truth_prec(dtype)
    rows = []
    for k in (int(k) for k in params["ks"]):
        try:
            exact = cache.shade(method, na, nb, light, k, dtype=dtype, prec=prec)
        except ValueError:            # the rounded normals are antipodal: no slerp, no case
            continue
        for arith in params["arithmetic"]:
            try:
                got = shade(method, na, nb, light, k, dtype=dtype, backend=arith).astype(np.float64)
            except ValueError:        # a non-finite result (refused by shade): no case either
                continue
            b = analysis.bound(method, na, nb, light, k, dtype=dtype, backend=arith)
            th_r = rounded_theta(na, nb, dtype)
            closed = METHODS[method].bound(dtype, k, th_r, backend=arith)
            prob = METHODS[method].bound(dtype, k, th_r, backend=arith, probability=PROBABILITY)
            err = np.abs(got - exact)
            with np.errstate(divide="ignore", invalid="ignore"):
                tight = np.where(err.max(axis=-1) > 0, b.max(axis=-1) / err.max(axis=-1), np.inf)
                vs_analysis = closed / b.max(axis=-1)        # inf / inf where neither is finite: NaN
            for i in range(len(theta)):
                base = dict(arithmetic=arith, k=k, scanline=i, theta=float(theta[i]))
                rows += [dict(base, metric="over", value=float((err[i] > b[i]).sum())),
                         dict(base, metric="max_err", value=float(err[i].max())),
                         dict(base, metric="max_bound", value=float(b[i].max())),
                         dict(base, metric="tightness", value=float(tight[i])),
                         dict(base, metric="finite", value=float(np.isfinite(b[i]).all())),
                         dict(base, metric="closed", value=float(closed[i])),
                         dict(base, metric="closed_over", value=float(err[i].max() > closed[i])),
                         dict(base, metric="closed_vs_analysis", value=float(vs_analysis[i])),
                         dict(base, metric="prob", value=float(prob[i])),
                         dict(base, metric="prob_over", value=float(err[i].max() > prob[i]))]
    df = pd.DataFrame(rows, columns=["arithmetic", "k", "scanline", "theta", "metric", "value"])
    return _provenance(df, params, seed, prec, term="diffuse")


# -- report ---------------------------------------------------------------------------

PAPER = "bounds.md"          # the report section, under paper/
FIGURES = ("bounds_tightness", "bounds_over_theta")


def diffuse(table: pd.DataFrame) -> pd.DataFrame:
    """The diffuse term's per-pixel rows: the adversarial and specular blocks left out (a
    table from before the specular block has no ``term`` column: all of it is diffuse)."""
    keep = table.design != "adversarial"
    if "term" in table:
        keep &= table.term.fillna("diffuse") != "specular"
    return table[keep]


def specular(table: pd.DataFrame) -> pd.DataFrame:
    """The specular block's rows (none in a table from before it)."""
    return table[table.term == "specular"] if "term" in table else table.iloc[:0]


def per_case(table: pd.DataFrame) -> pd.DataFrame:
    """One row a case (method, dtype, arithmetic, design, seed, k, scanline), its metrics as
    columns; the adversarial and specular blocks left out."""
    return _cases(diffuse(table))


def _cases(table: pd.DataFrame, *extra) -> pd.DataFrame:
    """One row a case of ``table``'s rows (``extra``: index columns beside the scanline's)."""
    return table.pivot_table(index=["method", "dtype", "arithmetic", "design", "seed", "k", *extra, "scanline"],
                             columns="metric", values="value", aggfunc="first").reset_index()


def _counts(g: pd.DataFrame, fin: pd.DataFrame, dtype: str) -> dict:
    """A group of cases: how many, how many over the bound or with an infinite bound, the
    median and worst bound / measured over the cases ``fin``, the largest error in u."""
    return dict(cases=len(g), over=int((g.over > 0).sum()), infinite=int((g.finite == 0).sum()),
                median_tightness=float(fin.tightness.median()) if len(fin) else np.nan,
                worst_tightness=float(fin.tightness.max()) if len(fin) else np.nan,
                max_err_over_u=float(g.max_err.max() / resolve_dtype(dtype).unit_roundoff))


def finite_cases(cases: pd.DataFrame) -> pd.DataFrame:
    """The cases whose tightness means something: a finite bound and a nonzero error."""
    return cases[(cases.finite > 0) & (cases.max_err > 0)]


def summarize(table: pd.DataFrame) -> pd.DataFrame:
    """Per (method, dtype, arithmetic): scanline cases, cases over the bound, cases with an
    infinite bound, and the median and worst of bound / measured over the finite ones."""
    keys = ["method", "dtype", "arithmetic"]
    out = []
    for key, g in per_case(table).groupby(keys, sort=True):
        out.append(dict(zip(keys, key), **_counts(g, finite_cases(g), key[1]), **_closed_summary(g)))
    return pd.DataFrame(out)


def specular_summary(table: pd.DataFrame) -> pd.DataFrame:
    """The specular block per (method, dtype, arithmetic): cases (scanline x k x design x
    exponent), cases over the per-pixel bound, infinite ones, and bound / measured - its
    median and worst over the finite cases with an error whose exact value reaches the
    format's u somewhere (``visible``; below that the term is 0 in any grey level and the
    ratio of two tiny numbers, up to 1e14, says nothing), and its median over those at a
    highlight (``samples.views``) - the largest error in u, and the exponents."""
    t = specular(table)
    if not len(t):
        return pd.DataFrame()
    keys = ["method", "dtype", "arithmetic"]
    out = []
    for key, g in _cases(t, "shininess").groupby(keys, sort=True):
        fin = finite_cases(g)
        vis = fin[fin.max_value >= resolve_dtype(key[1]).unit_roundoff]
        hl = vis[vis.highlight > 0]
        out.append(dict(zip(keys, key), **_counts(g, vis, key[1]), visible=len(vis), highlights=len(hl),
                        highlight_median_tightness=float(hl.tightness.median()) if len(hl) else np.nan,
                        shininess=" ".join(f"{x:g}" for x in sorted(set(g.shininess)))))
    return pd.DataFrame(out)


def by_design(table: pd.DataFrame, methods, dtypes) -> pd.DataFrame:
    """Median bound / measured per (method, dtype, arithmetic) and design, over the finite
    cases of ``methods`` in ``dtypes``: where the worst case and the typical error part."""
    t = table[table.method.isin(methods) & table.dtype.isin(dtypes)]
    fin = finite_cases(per_case(t)) if len(t) else pd.DataFrame()
    if not len(fin):
        return pd.DataFrame()
    out = fin.pivot_table(index=["method", "dtype", "arithmetic"], columns="design", values="tightness",
                          aggfunc="median").reset_index()
    out.columns.name = None
    return out


def adversarial_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per (method, dtype, arithmetic, k): the worst error the search found, in u, and its
    ratio to the closed form and to the per-pixel bound at those inputs (FPTaylor's pair)."""
    t = table[table.design == "adversarial"]
    if not len(t):
        return pd.DataFrame()
    piv = t.pivot_table(index=["method", "dtype", "arithmetic", "k"], columns="metric", values="value",
                        aggfunc="first").reset_index()
    piv["worst_err_u"] = piv.worst_err / piv.dtype.map(lambda d: resolve_dtype(d).unit_roundoff)
    piv["closed_u"] = piv.closed / piv.dtype.map(lambda d: resolve_dtype(d).unit_roundoff)
    piv = piv.rename(columns={"score": "found_over_closed", "per_pixel_score": "found_over_per_pixel"})
    return piv[["method", "dtype", "arithmetic", "k", "evaluated", "worst_err_u", "closed_u",
                "found_over_closed", "found_over_per_pixel"]]


def _closed_summary(g) -> dict:
    if "closed" not in g:
        return {}
    fin = g[np.isfinite(g.closed) & (g.max_err > 0)]
    ratio = fin.closed / fin.max_err
    # closed form / per-pixel bound where both are finite (an infinite per-pixel bound says nothing
    # to compare: closed / inf = 0 would count as below it)
    both = (g.finite > 0) & np.isfinite(g.closed) & np.isfinite(g.closed_vs_analysis)
    cva = g.closed_vs_analysis[both]
    extra = {}
    if "prob" in g:
        pf = g[np.isfinite(g.prob) & (g.max_err > 0)]
        extra = dict(prob_over=int((g.prob_over > 0).sum()),
                     median_prob_tightness=float((pf.prob / pf.max_err).median()) if len(pf) else np.nan)
    return dict(**extra, closed_over=int((g.closed_over > 0).sum()),
                closed_infinite=int((~np.isfinite(g.closed)).sum()),
                median_closed_tightness=float(ratio.median()) if len(fin) else np.nan,
                worst_closed_tightness=float(ratio.max()) if len(fin) else np.nan,
                closed_below_analysis=int((cva < 1).sum()),
                min_closed_vs_analysis=float(cva.min()) if len(cva) else np.nan,
                median_closed_vs_analysis=float(cva.median()) if len(cva) else np.nan)


from ._report import rendered_by  # noqa: E402

report = rendered_by(".bounds_report")
