"""Point lights: model error and rounding error of every light method against exact
per-pixel shading (issue 14; paper/math.md sec. 6.3).

For seeded random scanlines - normals at the angle theta, a span of length 1 between
Xa = -D/2 and Xb = D/2 (D a random unit vector), a light at distance r from the span's
midpoint along a random direction at an angle beta in [30, 150] degrees to the span
(never on its line), so that

    lambda = |Xb - Xa| / |P - (Xa + Xb) / 2| = 1 / r,

and, under perspective, eye-space depths za, zb with zb / za log-uniform in [1/3, 3] -
every light method (``accuracy.point_light.LIGHT_METHODS``) with the normal methods it
combines with, in each format and arithmetic, for each theta, lambda and k, measures
per scanline (max over the k + 1 pixels):

- ``model``: the method's exact model (``point_light.truth.model``: its kernel on mpmath
  from the same rounded inputs) against exact per-pixel shading (``truth.exact``: exact
  slerp normal, exact L): the normal method's and the light method's model error together;
- ``rounding``: the computed values against the method's exact model;
- ``total``: the computed values against exact per-pixel shading;
- ``affine`` (perspective only): exact per-pixel shading with the perspective-correct
  surface point against the affine one (t = s): what the affine shortcut costs
  (``point_light.affine_error``).

The same directions are used at every lambda (only the light's distance changes) and
every k, so the fits of the model-error laws (model error ~ lambda^p, ~ k^q) compare
like with like. Every value is absolute (intensity units), with its value in units of
the format's u and in 8-bit grey levels (x 255) beside it; the per-pixel cost of each
(light method, normal method, format, projection) is counted from its jaxpr
(``point_light.cost.per_pixel``) and carried by its rows.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import point_light as pl
from ..dtypes import resolve as resolve_dtype
from ..samples import sphere
from ..sweep.cache import key as truth_key
from ..sweep.grid import Block, Grid
from ._measure import abs_err, truth_prec
from .point_light_tables import DEPTH_RATIO, GREY  # zb / za under perspective; one grey level

NAME = "point-light"
BETA_RANGE = (float(np.pi) / 6, 5 * float(np.pi) / 6)     # light direction against the span
# the full grid's strong-perspective scanlines (zb / za fixed, beyond DEPTH_RATIO): F0 + s F1
# cancels as zb / za grows (paper/math.md sec. 6.3), so incremental loses accuracy there.
# float16 stops at 10: from zb / za ~ 30 the incremental methods' |F|^2 is not finite in it
# (measured, lambda 1/64 .. 2, k 1024), which the sweep would refuse, not record
STRONG_DEPTHS = (10.0, 100.0, 0.1, 0.01)
STRONG_DEPTHS_FLOAT16 = (10.0, 0.1, 0.01)
NORMALS = ("demoivre", "slerp", "phong", "chebyshev", "singleton")
QUICK_NORMALS = ("demoivre", "phong")
PROJECTIONS = ("affine", "perspective")
COST_COLUMNS = pl.cost.COLUMNS          # arithmetic, table reads, selects: counted from the jaxpr


def lambdas(quick: bool) -> list:
    """lambda = span length / light distance, log-spaced: 1/64 .. 2."""
    exps = (-6, -4, -2, 0, 1) if quick else range(-6, 2)
    return [float(2.0 ** e) for e in exps]


def combines(light_method: str, method: str) -> bool:
    """Whether the pair is admissible (``point_light.check_pair`` does not refuse it)."""
    try:
        pl.check_pair(light_method, method)
    except ValueError:
        return False
    return True


def grid(quick: bool = False) -> Grid:
    if quick:
        normals, ks, thetas, n = QUICK_NORMALS, [4, 16, 64], [1.0], 3
        formats = {"float32": ["numpy", "jax"], "float16": ["numpy"]}
    else:
        normals, ks, thetas, n = NORMALS, [1, 4, 16, 64, 256, 1024], [0.25, 1.0, 2.5], 4
        formats = {dt: ["numpy", "jax"] for dt in ("float16", "bfloat16", "float32", "float64")}
    blocks = []
    for dtype, arith in formats.items():
        blocks.append(Block(
            f"methods-{dtype}",
            {"light_method": list(pl.LIGHT_METHODS), "method": list(normals), "dtype": [dtype],
             "projection": list(PROJECTIONS), "seed": [0], "arithmetic": arith, "theta": thetas,
             "lam": lambdas(quick), "k": ks},
            chunk_by=("light_method", "method", "dtype", "projection", "seed"),
            fixed={"scanlines": n, **({} if quick else {"strong_depths": list(
                STRONG_DEPTHS_FLOAT16 if dtype == "float16" else STRONG_DEPTHS)})},
            where=lambda p: combines(p["light_method"], p["method"])))
    return Grid(NAME, tuple(blocks))


def chunk_cost(params) -> float:
    return float(sum(int(k) + 1 for k in params["k"])) * len(params["lam"]) * len(params["theta"])


def directions(n: int, seed: int, strong_depths=()):
    """Per scanline (float64): na, the unit tangent, the span direction D, the light's unit
    direction w from the midpoint (at beta to D), beta, and the depths (za, zb); with
    ``strong_depths``, one scanline more for each, zb / za that value (their directions from
    their own stream, so the first n scanlines are the same with or without them)."""
    if len(strong_depths):
        a = directions(n, seed)
        b = directions(len(strong_depths), [seed, 1])
        b = b[:-1] + (b[-2] * np.asarray(strong_depths, np.float64),)
        return tuple(np.concatenate([u, v]) for u, v in zip(a, b))
    rng = np.random.default_rng(seed)
    na = sphere(rng, n)
    r = rng.standard_normal((n, 3))
    tangent = r - (r * na).sum(-1, keepdims=True) * na
    tangent /= np.linalg.norm(tangent, axis=-1, keepdims=True)
    d = sphere(rng, n)
    q = rng.standard_normal((n, 3))
    e = q - (q * d).sum(-1, keepdims=True) * d
    e /= np.linalg.norm(e, axis=-1, keepdims=True)
    beta = rng.uniform(*BETA_RANGE, n)
    w = np.cos(beta)[:, None] * d + np.sin(beta)[:, None] * e
    za = rng.uniform(1.0, 4.0, n)
    zb = za * np.exp(rng.uniform(np.log(DEPTH_RATIO[0]), np.log(DEPTH_RATIO[1]), n))
    return na, tangent, d, w, beta, za, zb


def inputs(thetas, lams, n: int, seed: int, projection: str, strong_depths=()) -> dict:
    """The scanlines of every (theta, lambda) case, flat (C * n', ...), case-major: the
    normals, the light's position and span ends, depths (or None), and per row its
    theta, lambda, scanline and beta; under perspective n' = n + len(strong_depths)
    (``directions``), affine n' = n."""
    na0, tangent, d, w, beta, za0, zb0 = directions(n, seed, strong_depths if projection == "perspective" else ())
    n = len(za0)
    cols = {k: [] for k in ("na", "nb", "p", "xa", "xb", "za", "zb", "theta", "lam", "scanline", "beta")}
    for theta in thetas:
        for lam in lams:
            cols["na"].append(na0)
            cols["nb"].append(np.cos(theta) * na0 + np.sin(theta) * tangent)
            cols["xa"].append(-0.5 * d)
            cols["xb"].append(0.5 * d)
            cols["p"].append(w / lam)
            cols["za"].append(za0)
            cols["zb"].append(zb0)
            cols["theta"].append(np.full(n, float(theta)))
            cols["lam"].append(np.full(n, float(lam)))
            cols["scanline"].append(np.arange(n))
            cols["beta"].append(beta)
    out = {k: np.concatenate(v) for k, v in cols.items()}
    if projection == "affine":
        out["za"] = out["zb"] = None
    return out


def light_of(x: dict, tile: int = 1) -> "pl.PointLight":
    rep = lambda a: None if a is None else np.tile(a, (tile,) + (1,) * (a.ndim - 1))   # noqa: E731
    return pl.PointLight(rep(x["p"]), rep(x["xa"]), rep(x["xb"]), rep(x["za"]), rep(x["zb"]))


def references(cache, x: dict, method: str, light_method: str, dtype: str, k: int, prec: int):
    """(model, exact, exact with the affine surface point or None): (rows, k + 1) float64,
    cached by their rounded inputs (``accuracy.sweep.cache``)."""
    arrs = (x["na"], x["nb"], x["p"], x["xa"], x["xb"], x["za"], x["zb"])
    light = light_of(x)
    model = cache.get(truth_key("point-light-model", arrs, dtype, code=cache.code, method=method,
                                light_method=light_method, k=int(k), prec=prec),
                      lambda: pl.truth.model(method, x["na"], x["nb"], light, int(k), light_method=light_method,
                                             dtype=dtype, prec=prec))

    def exact(xx):
        a = (xx["na"], xx["nb"], xx["p"], xx["xa"], xx["xb"], xx["za"], xx["zb"])
        return cache.get(truth_key("point-light-exact", a, dtype, code=cache.code, k=int(k), prec=prec),
                         lambda: pl.truth.exact(xx["na"], xx["nb"], light_of(xx), int(k), dtype=dtype, prec=prec))

    flat = None if x["za"] is None else exact({**x, "za": None, "zb": None})
    return model, exact(x), flat


def model_errors(cache, light_method, method, dtype, projection, thetas, lams, ks, n, seed) -> pd.DataFrame:
    """The ``model`` rows alone (no computed values): what the laws are fitted on."""
    x = inputs(thetas, lams, n, seed, projection)
    prec = truth_prec(dtype)
    rows = []
    for k in ks:
        model, exact, _ = references(cache, x, method, light_method, dtype, k, prec)
        err = np.abs(model - exact).max(axis=-1)
        rows += [dict(k=int(k), theta=float(x["theta"][i]), lam=float(x["lam"][i]), scanline=int(x["scanline"][i]),
                      value=float(err[i])) for i in range(len(err))]
    return pd.DataFrame(rows).assign(light_method=light_method, method=method, dtype=dtype, projection=projection,
                                     seed=int(seed), truth_prec=prec)


def shade_rows(method, na, nb, light, k, *, light_method, dtype, backend):
    """``point_light.shade`` of every row, and which rows it refused.

    One call for the whole batch; where it refuses (a non-finite intermediate: the strong
    perspectives of float16 and of incremental-newton, ``pipeline.shade_terms``), each row
    alone, so that a refused scanline costs its own rows and not the chunk's. Returns
    (values, refused): values NaN on a refused row, refused None where nothing was."""
    try:
        return pl.shade(method, na, nb, light, k, light_method=light_method, dtype=dtype, backend=backend), None
    except ValueError:
        pass
    k = np.asarray(k, np.int64)
    out = np.full((len(na), int(k.max()) + 1), np.nan)
    refused = np.zeros(len(na), bool)
    for i in range(len(na)):
        one = pl.PointLight(*(None if v is None else np.asarray(v)[i:i + 1] for v in
                              (light.position, light.xa, light.xb, light.za, light.zb)))
        try:
            out[i, : k[i] + 1] = pl.shade(method, na[i:i + 1], nb[i:i + 1], one, int(k[i]), light_method=light_method,
                                          dtype=dtype, backend=backend)[0]
        except ValueError:
            refused[i] = True
    return out, refused


def run_chunk(params, cache) -> pd.DataFrame:
    lm, method, dtype, projection = params["light_method"], params["method"], params["dtype"], params["projection"]
    seed, n = int(params["seed"]), int(params["scanlines"])
    ks = [int(k) for k in params["k"]]
    fmt = resolve_dtype(dtype)
    u = fmt.unit_roundoff
    prec = truth_prec(dtype)
    x = inputs(params["theta"], params["lam"], n, seed, projection, params.get("strong_depths", ()))
    rows_per_k = len(x["theta"])
    refs = {k: references(cache, x, method, lm, dtype, k, prec) for k in ks}
    # every k in one call: k per scanline (one compiled kernel for the chunk)
    kk = np.repeat(np.asarray(ks, np.int64), rows_per_k)
    tile = lambda a: np.tile(a, (len(ks), 1))       # noqa: E731
    light = light_of(x, len(ks))
    depth_ratio = np.nan if x["za"] is None else x["zb"] / x["za"]
    out = []

    def add(arith, k, metric, values):
        v = np.asarray(values, np.float64)
        out.append(pd.DataFrame({"arithmetic": arith, "k": k, "theta": x["theta"], "lam": x["lam"],
                                 "scanline": x["scanline"], "beta": x["beta"], "depth_ratio": depth_ratio,
                                 "metric": metric, "value": v}))

    for k in ks:
        model, exact, flat = refs[k]
        add("exact", k, "model", np.abs(model - exact).max(axis=-1))
        if flat is not None:
            add("exact", k, "affine", np.abs(exact - flat).max(axis=-1))
    for arith in params["arithmetic"]:
        got_all, refused = shade_rows(method, tile(x["na"]), tile(x["nb"]), light, kk, light_method=lm,
                                      dtype=dtype, backend=arith)
        for j, k in enumerate(ks):
            rows = slice(j * rows_per_k, (j + 1) * rows_per_k)
            got = got_all[rows, : k + 1]
            model, exact, _ = refs[k]
            # a refused scanline (NaN values) has an infinite error: no usable value there,
            # so no limit passes it; its "refused" row counts it
            add(arith, k, "rounding", abs_err(got, model).max(axis=-1))
            add(arith, k, "total", abs_err(got, exact).max(axis=-1))
            if refused is not None:
                add(arith, k, "refused", refused[rows])
    df = pd.concat(out, ignore_index=True)
    df["value_u"] = df["value"] / u
    df["value_grey"] = df["value"] / GREY
    df.insert(0, "light_method", lm)
    df.insert(1, "method", method)
    df.insert(2, "dtype", dtype)
    df.insert(3, "projection", projection)
    df["setup"] = "acos"
    df["seed"] = seed
    df["scanlines"] = int(x["scanline"].max()) + 1
    df["truth_prec"] = prec
    df["unit_roundoff"] = u
    cost = pl.cost.per_pixel(lm, method, dtype, perspective=projection == "perspective")
    for c in COST_COLUMNS:
        df[f"cost_{c}"] = float(cost[c])
    return df


# -- report ---------------------------------------------------------------------------

PAPER = "point_light.md"
FIGURES = ("point_light_model_error", "point_light_total_error", "point_light_affine")

# the tables the report is made of (summary, laws, limits, the affine shortcut) are
# point_light_tables', importable from here
from .point_light_tables import (ERRORS, INTERPOLATES_L, LAW_LAMBDA_MAX, MODEL_ZERO, SCANLINE_KEYS, STRONG,  # noqa: E402,F401
                                 affine_table, declared_order, depth_classes, exponents, limits, model_where_run,
                                 summarize)



from ._report import rendered_by  # noqa: E402

report = rendered_by(".point_light_report")
