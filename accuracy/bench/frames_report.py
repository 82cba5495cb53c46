"""The short-span section's torus frames (paper/performance.md, issue 12): the span
distribution, the frames of every method and setup against Phong's, what a frame computes,
and per format which method is fastest and by how much; from ``result['short_spans']``."""

from __future__ import annotations

import math

from .spans_report import _f, _label, _st, uses_setup


def _label_acc(acc, r) -> str:
    """A frame's method and setup, with the setup's worst error over atan2's where it was measured
    (the fastest setup is not always an accurate one)."""
    a = acc.get(r["setup"]) if uses_setup(r["method"]) else None
    if a is None:
        return _label(r["method"], r["setup"])
    return f"{r['method']} ({r['setup']}, its float32 setup error {a['error_ratio_atan2']:.3g} x atan2's)"


def _fastest_accurate(ranked, acc) -> str:
    """The fastest method whose angle setup is an accurate one (within the setup target of
    atan2's error), with its ratio to Phong's frame."""
    c = next((r for r in ranked if uses_setup(r["method"]) and (acc.get(r["setup"]) or {}).get("accurate")), None)
    if c is None or c is ranked[0]:
        return ""
    return f"; with an accurate setup, {_label_acc(acc, c)}, {c['seconds'] * 1e3:.2f} ms, {_f(c.get('ratio_phong'))} x Phong's frame"


def _fastest_cosine(ranked, acc) -> str:
    """Where the fastest method interpolates the intensity (Gouraud, which loses the highlight
    inside a face), the fastest that interpolates the cosine, and its ratio to Phong."""
    from ..methods import METHODS

    def cosine(r):
        return r["method"] not in METHODS or METHODS[r["method"]].interpolates != "intensity"

    if cosine(ranked[0]):
        return ""
    c = next((r for r in ranked if cosine(r)), None)
    if c is None:
        return ""
    return (f"; of the methods that shade each pixel from an interpolated normal (all but Gouraud, which "
            f"interpolates the intensity), "
            f"{_label_acc(acc, c)}, {c['seconds'] * 1e3:.2f} ms, {_f(c.get('ratio_phong'))} x Phong's frame")


def _frame_accounting(rs, span_recs=()) -> list:
    """What a frame computes (samples against span pixels) and how far its runs spread."""
    ph = next((r for r in rs if r["method"] == "phong" and r["dtype"] == "float32"), None) or \
        next((r for r in rs if r["method"] == "phong"), None)
    spread = sorted((r["seconds"] - r["seconds_min"]) / r["seconds"] for r in rs if r.get("seconds_min"))
    at7 = next((r["ns_per_pixel"] for r in span_recs if ph and (r["method"], r["dtype"], r["k"], r["timed"])
                == ("phong", ph["dtype"], 7, "shading.pipeline")), None)
    out = [""]
    if ph and ph.get("samples_computed"):
        out.append(f"Phong's {ph['dtype']} frame computes {ph['samples_computed']:,} samples for "
                   f"{ph['span_pixels']:,} span pixels ({ph['samples_computed'] / ph['span_pixels']:.1f} a pixel: "
                   "diffuse and specular, each batch of spans padded to its bucket's length, "
                   f"`render.batch`), {ph['ns_per_span_pixel']:.1f} ns a span pixel"
                   + ("" if at7 is None else
                      f"; at the sweep's cost of a sample at k = 7 ({at7:.2f} ns) those samples would cost "
                      f"{at7 * ph['samples_computed'] / ph['span_pixels']:.1f} ns, the rest is the frame's "
                      "batches: their launches and host work") + ".")
    if spread:
        out.append(f"The runs' spread: a frame's median is {100 * spread[len(spread) // 2]:.0f} % above its "
                   f"fastest run (the median over this mesh's frames; up to {100 * spread[-1]:.0f} %), so "
                   "frames closer than that are level.")
    return out + [""]


def torus(short) -> list:
    L = ["### The torus, per frame", "",
         "Spans of the renderer's walk (`accuracy.render.raster.walk`, every span, visible or not: what `render` "
         "shades), covered pixels a span:", "",
         "| mesh | spans | span pixels | visible pixels | mean | median | p90 | p99 | max | spans of <= 8 px |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for name, d in short["distribution"].items():
        p = d["percentiles"]
        L.append(f"| {name} | {d['spans']:,} | {d['span_pixels']:,} | {d['visible_pixels']:,} | {d['mean']:.1f} | "
                 f"{d['median']:.0f} | {p['p90']:.0f} | {p['p99']:.0f} | {d['max']} | {100 * d['share_le_8']:.0f} % |")
    recs = short["frames"]
    dts = [d for d in short["config"]["dtypes"] if any(r["dtype"] == d for r in recs)]
    L += ["", "ms a frame (diffuse and Blinn specular of every span, batched as `render.batch` batches them: "
          "`bench.frames`), jax-jit; in brackets the ratio to Phong's frame in the same rounds. Fastest first "
          "(by float32 where there).", ""]
    for mesh in short["distribution"]:
        rs = [r for r in recs if r["mesh"] == mesh]
        if not rs:
            continue
        by = {(r["method"], r["setup"], r["dtype"]): r for r in rs}
        keys = []
        for r in rs:
            if (r["method"], r["setup"]) not in keys:
                keys.append((r["method"], r["setup"]))
        sort_d = "float32" if "float32" in dts else dts[0]
        keys.sort(key=lambda k: by.get(k + (sort_d,), {"seconds": math.inf})["seconds"])
        L += [f"#### {mesh}{' (Figure 2)' if mesh == short['config']['figure2'] else ''}", "",
              "| method | setup | " + " | ".join(dts) + " |", "|---|---|" + "---|" * len(dts)]
        for m, st in keys:
            cells = []
            for d in dts:
                r = by.get((m, st, d))
                cells.append("-" if r is None else f"{r['seconds'] * 1e3:.2f} ({_f(r['ratio_phong'])})")
            L.append(f"| {m} | {_st(m, st)} | " + " | ".join(cells) + " |")
        L += _frame_accounting(rs, short["spans"])
        for d in dts:
            ranked = sorted((r for r in rs if r["dtype"] == d), key=lambda r: r["seconds"])
            if len(ranked) >= 2:
                a, b = ranked[0], ranked[1]
                acc = short.get("setup_accuracy") or {}
                L.append(f"- {d}: fastest {_label_acc(acc, a)}, {a['seconds'] * 1e3:.2f} ms, "
                         f"{b['seconds'] / a['seconds']:.2f} x faster than the next ({_label_acc(acc, b)})"
                         f" and {_f(1 / a['ratio_phong'] if a['ratio_phong'] else None)} x Phong's speed"
                         + _fastest_cosine(ranked, acc) + _fastest_accurate(ranked, acc) + ".")
        L.append("")
    if short.get("renderer"):
        L += ["The whole renderer for reference (`render`, float32, jax-jit, Figure 2's mesh, after a compiling "
              "frame; seconds a stage, `shade` through `shade_terms` with its checks and host copies):", "",
              "| method | walk | z-buffer | span ends | shade | compose | total |", "|---|---|---|---|---|---|---|"]
        for r in short["renderer"]:
            L.append(f"| {r['method']} | " + " | ".join(
                f"{r.get(k + '_seconds', float('nan')) * 1e3:.1f} ms"
                for k in ("walk", "zbuffer", "ends", "shade", "compose", "total")) + " |")
        L.append("")
    return L
