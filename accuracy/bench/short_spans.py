"""The short-span study (issue 12): when does the paper's per-scanline setup pay for itself?

``run_short_spans`` times, in one run: every angle setup alone (``spans.setup_times``),
every method against span length (``spans.span_sweep``), the torus's real spans as whole
frames (``frames``); then fits a + b n to each method's cost a scanline
(``fits.fit_line``), finds each method's break-even span length against Phong
(``fits.break_even``), the cheapest trig-free setup whose worst setup error is within
``targets.TARGETS['accurate_setup']`` of atan2's (the trig-free study's Pareto table), and
judges the short-span target (``targets.TARGETS['short_span']``).
"""

from __future__ import annotations

from pathlib import Path

from . import frames, machine, spans
from .fits import break_even, fit_line
from .targets import TARGETS

FIGURE2 = (48, 24)       # the tessellation of Figure 2 (experiments/torus.py)


def pareto_table(path=None):
    """The trig-free study's full-grid Pareto table (None where it is not there)."""
    from .. import provenance

    path = Path(path) if path else provenance.PACKAGE.parent / TARGETS["accurate_setup"].params["table"]
    if not path.exists():
        return None
    import pandas as pd

    return pd.read_parquet(path)


def accurate_setups(table, setups) -> dict:
    """{setup: its worst setup error and ratio to atan2's} for the target's format and arithmetic."""
    t = TARGETS["accurate_setup"].params
    if table is None:
        return {}
    rows = table[(table.dtype == t["dtype"]) & (table.arithmetic == t["arithmetic"])].set_index("setup")
    ref = float(rows.loc[t["against"], t["column"]])
    out = {}
    for s in setups:
        if s in rows.index:
            v = float(rows.loc[s, t["column"]])
            out[s] = {"worst_setup_k_le_16": v, "error_ratio_atan2": v / ref,
                      "accurate": bool(TARGETS["accurate_setup"].met(v / ref)),
                      "counted_cost": int(rows.loc[s, "cost"])}
    return out


def cheapest_setup(setup_recs, accuracy: dict) -> dict | None:
    """The fastest accurate setup (timed alone, the target's format, jax-jit), with acos and atan2."""
    t = TARGETS["accurate_setup"].params
    timed = {r["setup"]: r for r in setup_recs if r["dtype"] == t["dtype"] and r["arithmetic"] == "jax-jit"}
    ok = [s for s, a in accuracy.items() if a["accurate"] and s in timed]
    if not ok:
        return None
    best = min(ok, key=lambda s: timed[s]["ns_per_scanline"])
    trig_free = [s for s in ok if timed[s]["trig_free"]]
    best_tf = min(trig_free, key=lambda s: timed[s]["ns_per_scanline"]) if trig_free else None
    pick = lambda s: None if s is None else {  # noqa: E731
        "setup": s, "ns_per_scanline": timed[s]["ns_per_scanline"], "ratio_acos": timed[s].get("ratio_acos"),
        "ratio_atan2": timed[s].get("ratio_atan2"), **accuracy[s]}
    return {"cheapest": pick(best), "cheapest_trig_free": pick(best_tf),
            "acos_ns_per_scanline": timed["acos"]["ns_per_scanline"] if "acos" in timed else None,
            "atan2_ns_per_scanline": timed["atan2"]["ns_per_scanline"] if "atan2" in timed else None,
            "accurate": sorted(ok, key=lambda s: timed[s]["ns_per_scanline"]), "dtype": t["dtype"],
            "arithmetic": "jax-jit"}


def line_fits(span_recs) -> list:
    """a + b n through each (method, setup, dtype)'s cost a scanline (n = k + 1 samples)."""
    groups = {}
    for r in span_recs:
        if r["timed"] == "jitted full":
            continue
        groups.setdefault((r["method"], r["setup"], r["dtype"], r["timed"]), []).append(r)
    out = []
    for (m, st, d, timed), rs in groups.items():
        rs = sorted(rs, key=lambda r: r["k"])
        fit = fit_line([r["samples"] for r in rs], [r["seconds"] / r["scanlines"] for r in rs])
        out.append({"method": m, "setup": st, "dtype": d, "arithmetic": "jax-jit", "timed": timed,
                    "k": [r["k"] for r in rs], **fit,
                    "setup_ns": 1e9 * fit["setup_seconds"], "pixel_ns": 1e9 * fit["pixel_seconds"]})
    return out


def break_evens(fits, distribution=None) -> list:
    """Each method's span length above which it is cheaper a scanline than Phong, per format."""
    by = {(f["method"], f["setup"], f["dtype"]): f for f in fits if f["timed"] == "shading.pipeline"}
    out = []
    for (m, st, d), f in by.items():
        ref = by.get(("phong", "acos", d))
        if ref is None or m == "phong":
            continue
        be = break_even(f, ref)
        rec = {"method": m, "setup": st, "dtype": d, "arithmetic": "jax-jit", **be,
               "setup_ns": f["setup_ns"], "pixel_ns": f["pixel_ns"],
               "phong_setup_ns": ref["setup_ns"], "phong_pixel_ns": ref["pixel_ns"]}
        if distribution is not None:
            if be["how"] in ("always", "never"):
                share = 1.0 if be["how"] == "always" else 0.0
            else:
                share = frames.span_share(distribution["histogram"], lambda px: px > be["samples"]
                                          if be["how"] == "above" else px < be["samples"])
            rec["torus_share_cheaper"] = share        # of Figure 2's spans, those where this method is cheaper
        out.append(rec)
    return out


def short_span_target(span_recs, setup_recs, cheapest) -> dict | None:
    """The target at k = 7 against k = 1024, and what its cost a scanline is made of."""
    t = TARGETS["short_span"]
    p = t.params
    if cheapest is None:
        return None
    st = cheapest["cheapest"]["setup"]
    by = {(r["method"], r["setup"], r["k"]): r for r in span_recs if r["dtype"] == p["dtype"]}
    short, long_ = by.get((p["method"], st, p["k"])), by.get((p["method"], st, p["k_ref"]))
    if short is None or long_ is None:
        return None
    ratio = short["ns_per_pixel"] / long_["ns_per_pixel"]
    kern = by.get((p["method"], "kernel", p["k"]))
    kern_ref = by.get((p["method"], "kernel", p["k_ref"]))
    floor = by.get(("floor", None, p["k"]))
    # the pipeline's parts (spans.PARTS) where they were timed with this setup
    part = lambda name: next((r for r in span_recs if r["dtype"] == p["dtype"] and r["method"] == p["method"]  # noqa: E731
                              and r["setup"] == name and r["k"] == p["k"] and r.get("parts_setup") == st), None)
    values, fields = part("values"), part("fields")
    alone = {r["setup"]: r for r in setup_recs if r["dtype"] == p["dtype"] and r["arithmetic"] == "jax-jit"}
    px = p["k"] + 1
    parts = {"pipeline_ns_per_scanline": short["ns_per_scanline"],
             "kernel_ns_per_scanline": kern["ns_per_scanline"] if kern else None,
             "setup_ns_per_scanline": alone[st]["ns_per_scanline"] if st in alone else None,
             "geometry_ns_per_scanline": alone["geometry"]["ns_per_scanline"] if "geometry" in alone else None,
             "floor_ns_per_scanline": floor["ns_per_scanline"] if floor else None,
             "values_ns_per_scanline": values["ns_per_scanline"] if values else None,
             "fields_ns_per_scanline": fields["ns_per_scanline"] if fields else None,
             "budget_ns_per_scanline": t.limit * long_["ns_per_pixel"] * px}
    if values:       # what the flags add in the one program (pipeline less its values alone)
        parts["flags_ns_per_scanline"] = short["ns_per_scanline"] - values["ns_per_scanline"]
    if parts["kernel_ns_per_scanline"] is not None and fields:
        # the pipeline less what happens before the kernel and less the kernel alone
        parts["rest_ns_per_scanline"] = (short["ns_per_scanline"] - parts["kernel_ns_per_scanline"]
                                         - fields["ns_per_scanline"])
    return {"method": p["method"], "setup": st, "dtype": p["dtype"], "arithmetic": "jax-jit", "k": p["k"],
            "k_ref": p["k_ref"], "ns_per_pixel": short["ns_per_pixel"], "ns_per_pixel_ref": long_["ns_per_pixel"],
            "ratio": ratio, "limit": t.limit, "met": t.met(ratio),
            "kernel_ratio": (kern["ns_per_pixel"] / kern_ref["ns_per_pixel"]) if kern and kern_ref else None,
            "scanlines": short["scanlines"], "scanlines_ref": long_["scanlines"], **parts}


def run_short_spans(cfg, methods_, log, env=None) -> dict:
    """The whole short-span study; see the module docstring."""
    env = dict(env) if env else machine.environment()
    cases = [(m, "acos") for m in methods_]
    if "demoivre" in methods_:
        cases += [("demoivre", s) for s in cfg.span_setups if s != "acos"]
    setup_recs, span_recs, frame_recs = [], [], []
    for d in cfg.dtypes:
        for b in cfg.backends:
            setup_recs += spans.setup_times(cfg, d, b, log)
    numpy_ops = [spans.numpy_op_costs(cfg, d, log) for d in cfg.dtypes] if "numpy" in cfg.backends else []
    accuracy = accurate_setups(pareto_table(), cfg.span_setups)
    cheapest = cheapest_setup(setup_recs, accuracy)
    parts_setup = cheapest["cheapest"]["setup"] if cheapest else "acos"     # the target's breakdown
    for d in cfg.dtypes:
        span_recs += spans.span_sweep(cfg, cases, d, log, kernel_method="demoivre" if "demoivre" in methods_ else None,
                                      parts_setup=parts_setup)
    meshes = {f"{a}x{b}": frames.torus_spans(a, b, cfg.torus_size) for a, b in cfg.torus_meshes}
    dist = {name: frames.distribution(m[2], m[3]) for name, m in meshes.items()}
    for d in cfg.dtypes:
        frame_recs += frames.time_frames(cfg, cases, d, meshes, log)
    fits = line_fits(span_recs)
    fig2 = f"{FIGURE2[0]}x{FIGURE2[1]}"
    target = short_span_target(span_recs, setup_recs, cheapest)
    ref = []
    if fig2 in meshes and "phong" in methods_ and "demoivre" in methods_:
        mesh, camera, _, _ = meshes[fig2]
        ref = [frames.renderer_reference(mesh, camera, m, "float32") for m in ("demoivre", "phong")]
    env["machine"]["load_average_end"] = machine.load_average()
    if target:
        log(f"  target: {target['method']}/{target['setup']} {target['dtype']} k={target['k']}: "
            f"{target['ratio']:.2f} x its ns/pixel at k={target['k_ref']} (limit {target['limit']})")
    return {"environment": env,
            "config": {"span_k": list(cfg.span_k), "span_pixels": cfg.span_pixels, "span_repeats": cfg.span_repeats,
                       "setups": list(cfg.span_setups), "setup_scanlines": cfg.setup_scanlines,
                       "torus_meshes": [list(m) for m in cfg.torus_meshes], "torus_size": cfg.torus_size,
                       "frame_repeats": cfg.frame_repeats, "dtypes": list(cfg.dtypes), "backends": list(cfg.backends),
                       "methods": list(methods_), "seed": cfg.seed, "figure2": fig2},
            "setups": setup_recs, "numpy_ops": numpy_ops, "spans": span_recs, "fits": fits,
            "break_even": break_evens(fits, dist.get(fig2)), "distribution": dist, "frames": frame_recs,
            "renderer": ref, "setup_accuracy": accuracy, "cheapest_setup": cheapest, "target": target}
