"""The short-span sections of paper/performance.md (issue 12), from ``result['short_spans']``."""

from __future__ import annotations

import math

from .targets import TARGETS

FIGURE = "figures/bench_ns_per_pixel.png"


def _f(v, fmt="{:.2f}"):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt.format(v)


def _be(r) -> str:
    if r["how"] == "always":
        return "always (cheaper at every length)"
    if r["how"] == "never":
        return "never"
    side = "above" if r["how"] == "above" else "below"
    return f"{side} k = {r['k']:.1f}"


def uses_setup(method: str) -> bool:
    """Whether ``method``'s kernel reads the angle setup's output (Phong and Gouraud do not)."""
    from ..methods import METHODS

    angles = {"theta", "phi", "cos_phi", "sin_phi", "sin_half_phi"}
    return bool(angles & set(METHODS[method].inputs)) if method in METHODS else True


def _st(m, st):
    return st if (st and uses_setup(m)) else "-"


def _label(m, st):
    return f"{m} ({st})" if uses_setup(m) else m


def sections(short: dict) -> list:
    from .report import header

    c, env = short["config"], short["environment"]
    L = ["## Short spans: when does the per-scanline setup pay for itself?", ""]
    L += header(env)
    L += [f"- arithmetic: jax-jit (`shading.pipeline`, compiled; recurrences as "
          f"{'native kernels' if (env.get('native') or {}).get('native') else 'XLA loops'}); "
          f"seed {c['seed']}; median of {c['span_repeats']} interleaved rounds (fault-free where some runs faulted)",
          f"- span sweep: k = {', '.join(map(str, c['span_k']))} at about {c['span_pixels']:,} samples a run "
          "(scanlines = samples / (k + 1)); every candidate of one format, and the floor (a jitted `full` of the "
          "same output) at every k, in the same rounds",
          f"- setups alone: {c['setup_scanlines']:,} scanlines a run; torus: {', '.join('x'.join(map(str, m)) for m in c['torus_meshes'])} "
          f"(n_major x n_minor; Figure 2 is {c['figure2']}), {c['torus_size']} x {c['torus_size']} pixels, "
          f"{c['frame_repeats']} rounds", ""]
    L += _targets(short)
    L += _span_tables(short)
    L += _break_even(short)
    L += _setups(short)
    L += _torus(short)
    return L


def _targets(short) -> list:
    L = ["### Targets", "", "| what | target | measured | |", "|---|---|---|---|"]
    t = short.get("target")
    tt = TARGETS["short_span"]
    if t:
        L.append(f"| {t['method']} ({t['setup']}, the cheapest accurate setup), {t['arithmetic']}, {t['dtype']}: "
                 f"ns/pixel at k = {t['k']} | {tt.what} | {t['ratio']:.2f} x ({t['ns_per_pixel']:.2f} against "
                 f"{t['ns_per_pixel_ref']:.2f} ns/pixel, same rounds) | {'met' if t['met'] else 'not met'} |")
    ch = short.get("cheapest_setup")
    ta = TARGETS["accurate_setup"]
    if ch and ch.get("cheapest_trig_free"):
        b = ch["cheapest_trig_free"]
        L.append(f"| cheapest trig-free setup with {ta.what} ({ta.params['column']}, {ta.params['dtype']}, "
                 f"{ta.params['arithmetic']}) | cheaper than acos and atan2 | {b['setup']}: "
                 f"{b['ns_per_scanline']:.1f} ns a scanline, {b['ratio_acos']:.2f} x acos, {b['ratio_atan2']:.2f} x "
                 f"atan2 in time; error {b['error_ratio_atan2']:.2f} x atan2's | "
                 f"{'met' if b['ratio_acos'] < 1 and b['ratio_atan2'] < 1 else 'not met'} |")
    L.append("")
    if t:
        per = lambda key: "-" if t.get(key) is None else f"{t[key]:.1f}"  # noqa: E731
        L += [f"What a scanline of k = {t['k']} ({t['k'] + 1} pixels) costs, ns (the parts timed alone in the same "
              f"run): the pipeline {per('pipeline_ns_per_scanline')} (one program: the values and the flags); "
              f"before the kernel (normalization, geometry, the setup `{t['setup']}`, the dot products, writing the "
              f"kernel's parameters instead of the samples) {per('fields_ns_per_scanline')}; the kernel alone "
              f"{per('kernel_ns_per_scanline')} (it alone is {_f(t.get('kernel_ratio'))} x its own ns/pixel at "
              f"k = {t['k_ref']}); the rest (the pipeline less those two: one launch less, the parameters "
              f"not written and read back) {per('rest_ns_per_scanline')}; the flags beside the values (the "
              f"pipeline less its values compiled alone) {per('flags_ns_per_scanline')}. Timed in programs of their "
              f"own: the setup `{t['setup']}` {per('setup_ns_per_scanline')}, the geometry "
              f"{per('geometry_ns_per_scanline')}. Writing the output alone (the floor) costs "
              f"{per('floor_ns_per_scanline')}; the target allows {per('budget_ns_per_scanline')} "
              f"({TARGETS['short_span'].limit:g} x {t['ns_per_pixel_ref']:.2f} ns x {t['k'] + 1} pixels).", ""]
        L += _what_bounds_it(t)
    return L


def _what_bounds_it(t) -> list:
    """The short-span target's verdict in numbers: each part of a scanline's cost against the
    budget, and which part alone exceeds it (where one does)."""
    b = t.get("budget_ns_per_scanline")
    parts = [("before the kernel", t.get("fields_ns_per_scanline")), ("the kernel alone", t.get("kernel_ns_per_scanline")),
             ("the floor", t.get("floor_ns_per_scanline"))]
    parts = [(n, v) for n, v in parts if v is not None]
    if not b or not parts or t.get("met"):
        return []
    line = (f"What bounds it, against the budget of {b:.1f} ns a scanline: "
            + ", ".join(f"{n} {v:.1f} ns ({v / b:.2f} x)" for n, v in parts) + ".")
    alone = [n for n, v in parts if v > b]
    if "before the kernel" in alone:
        line += (f" The work before the kernel (the normalization, the geometry, the setup `{t['setup']}`, the dot "
                 "products) alone exceeds the whole budget, so no kernel can meet the target on this machine with "
                 "this arithmetic: the per-scanline work before the recurrence is enough to miss it"
                 + ("; the kernel alone exceeds it too." if "the kernel alone" in alone else "."))
    elif "the kernel alone" in alone:
        line += " The kernel alone exceeds the whole budget: the recurrence's own cost on short rows bounds it."
    else:
        line += " No part alone exceeds the budget; their sum does."
    return [line, ""]


def _span_tables(short) -> list:
    fits = {(f["method"], f["setup"], f["dtype"], f["timed"]): f for f in short["fits"]}
    ks = short["config"]["span_k"]
    L = ["### Cost against span length", "",
         f"ns per pixel (sample), jax-jit; in brackets the ratio to the floor at that k in the same rounds. "
         "`a`, `b`: the line a + b n through the cost of a scanline of n = k + 1 samples (`bench.fit_line`, "
         "relative residuals): a the per-scanline setup, b the per-pixel cost; a/b the span at which the setup "
         f"costs what the pixels do. Figure: [`{FIGURE}`](../{FIGURE}).", ""]
    for d in short["config"]["dtypes"]:
        recs = [r for r in short["spans"] if r["dtype"] == d]
        if not recs:
            continue
        keys = []
        for r in recs:
            key = (r["method"], r["setup"], r["timed"])
            if key not in keys:
                keys.append(key)
        L += [f"#### {d}", "",
              "| method | setup | timed | " + " | ".join(f"k={k}" for k in ks) + " | a (ns) | b (ns) | a/b | worst miss |",
              "|---|---|---|" + "---|" * (len(ks) + 4)]
        by = {(r["method"], r["setup"], r["timed"], r["k"]): r for r in recs}
        for key in keys:
            cells = []
            for k in ks:
                r = by.get(key + (k,))
                cells.append("-" if r is None else (f"{r['ns_per_pixel']:.2f}" if key[2] == "jitted full"
                                                     else f"{r['ns_per_pixel']:.2f} ({r['floor_ratio']:.1f})"))
            f = fits.get((key[0], key[1], d, key[2]))
            tail = ("- | - | - | -" if f is None else
                    f"{f['setup_ns']:.1f} | {f['pixel_ns']:.2f} | {_f(f['setup_in_pixels'], '{:.0f}')} | "
                    f"{100 * f['max_rel_residual']:.0f} %")
            setup = key[1] if key[2] != "shading.pipeline" else _st(key[0], key[1])
            L.append(f"| {key[0]} | {setup or '-'} | {key[2]} | " + " | ".join(cells) + f" | {tail} |")
        L.append("")
    return L


def _break_even(short) -> list:
    recs = short["break_even"]
    if not recs:
        return []
    dts = [d for d in short["config"]["dtypes"] if any(r["dtype"] == d for r in recs)]
    L = ["### Break-even span length against Phong", "",
         "The span length k above which a method costs less a scanline than Phong (jax-jit, from the two fitted "
         "lines; 'below' where it is cheaper only for shorter spans); in brackets the share of Figure 2's torus "
         "spans on which it is the cheaper; 'measured': the smallest k of the grid from which it was cheaper a "
         "pixel at every longer k, in the same rounds (no fit). Where the two lines' pixel costs b are close the "
         "fitted break-even moves far with noise; the measured one and the frames below are the firmer answer.", "",
         "| method | setup | " + " | ".join(dts) + " |", "|---|---|" + "---|" * len(dts)]
    by = {(r["method"], r["setup"], r["dtype"]): r for r in recs}
    keys = []
    for r in recs:
        if (r["method"], r["setup"]) not in keys:
            keys.append((r["method"], r["setup"]))
    for m, st in keys:
        cells = []
        for d in dts:
            r = by.get((m, st, d))
            cells.append("-" if r is None else f"{_be(r)} ({100 * r.get('torus_share_cheaper', float('nan')):.0f} %); "
                         f"measured: {measured_crossover(short['spans'], m, st, d)}")
        L.append(f"| {m} | {_st(m, st)} | " + " | ".join(cells) + " |")
    return L + [""] + _paper_method_verdict(short, by, dts)


def _paper_method_verdict(short, by, dts) -> list:
    """Per format: the span length above which De Moivre with the cheapest accurate setup beats
    Phong, and whether Figure 2's torus spans are above it (the issue's question, in one place)."""
    ch = (short.get("cheapest_setup") or {}).get("cheapest")
    dist = short.get("distribution", {}).get(short["config"].get("figure2"))
    if not ch or dist is None:
        return []
    st = ch["setup"]
    L = [f"De Moivre with the cheapest accurate setup (`{st}`) against Phong, per format; Figure 2's torus has "
         f"a median span of {dist['median']:.0f} pixels ({100 * dist['share_le_8']:.0f} % of its spans 8 pixels "
         "or fewer):", ""]
    for d in dts:
        r = by.get(("demoivre", st, d))
        if r is None:
            continue
        share = r.get("torus_share_cheaper")
        when = {"always": "at every span length", "never": "at no span length"}.get(r["how"], _be(r))
        L.append(f"- {d}: cheaper {when} by the fitted lines (measured: "
                 f"{measured_crossover(short['spans'], 'demoivre', st, d)}); "
                 f"on {_f(None if share is None else 100 * share, '{:.0f}')} % of the torus's spans it is the cheaper.")
    return L + [""]


def measured_crossover(span_recs, method, setup, dtype) -> str:
    """The smallest k of the grid from which ``method`` was cheaper a pixel than Phong at every
    longer k of the grid, in the same rounds (no fit)."""
    mine = {r["k"]: r["ns_per_pixel"] for r in span_recs if (r["method"], r["setup"], r["dtype"], r["timed"])
            == (method, setup, dtype, "shading.pipeline")}
    ref = {r["k"]: r["ns_per_pixel"] for r in span_recs if (r["method"], r["dtype"], r["timed"])
           == ("phong", dtype, "shading.pipeline")}
    ks = sorted(set(mine) & set(ref))
    start = None
    for k in reversed(ks):
        if mine[k] < ref[k]:
            start = k
        else:
            break
    return "never in the grid" if start is None else f"from k = {start}"


def _setups(short) -> list:
    recs = short["setups"]
    acc = short.get("setup_accuracy") or {}
    cols = []
    for r in recs:
        if (r["dtype"], r["arithmetic"]) not in cols:
            cols.append((r["dtype"], r["arithmetic"]))
    by = {(r["setup"], r["dtype"], r["arithmetic"]): r for r in recs}
    names = []
    for r in recs:
        if r["setup"] not in names:
            names.append(r["setup"])
    t = TARGETS["accurate_setup"].params
    L = ["### Angle setups alone", "",
         "ns a scanline (`bench.spans.setup_times`: theta, phi, cos and sin of phi and phi/2 from c, s, |Na x Nb|; "
         "`geometry` the c, s, tangent and |Na x Nb| before it), all setups of one format and arithmetic in the "
         f"same rounds; in brackets the ratio to acos there. `error / atan2`: worst setup error over k <= 16 "
         f"(`{t['column']}`, {t['dtype']}, {t['arithmetic']}, `{t['table']}`) over atan2's; "
         "`ops` the study's counted cost (a trig call 20).", "",
         "| setup | trig-free | error / atan2 | ops | " + " | ".join(f"{d} {a}" for d, a in cols) + " |",
         "|---|---|---|---|" + "---|" * len(cols)]
    for s in names:
        a = acc.get(s)
        tf = next((r["trig_free"] for r in recs if r["setup"] == s), None)
        cells = []
        for d, ar in cols:
            r = by.get((s, d, ar))
            cells.append("-" if r is None else f"{r['ns_per_scanline']:.1f} ({_f(r.get('ratio_acos'))})")
        err = "-" if a is None else f"{a['error_ratio_atan2']:.3g}"
        ops = "-" if a is None else a["counted_cost"]
        trig = "-" if tf is None else ("yes" if tf else "no")
        L.append(f"| {s} | {trig} | {err} | {ops} | " + " | ".join(cells) + " |")
    ch = short.get("cheapest_setup")
    L.append("")
    if ch and ch.get("cheapest"):
        b, tf = ch["cheapest"], ch.get("cheapest_trig_free")
        L += [f"Accurate (within {TARGETS['accurate_setup'].limit:g} x atan2's worst setup error), fastest first: "
              f"{', '.join(ch['accurate'])}. The cheapest is `{b['setup']}`, {b['ns_per_scanline']:.1f} ns a scanline "
              f"against acos {ch['acos_ns_per_scanline']:.1f} and atan2 {ch['atan2_ns_per_scanline']:.1f} "
              f"({ch['dtype']}, {ch['arithmetic']})"
              + (f"; the cheapest trig-free one `{tf['setup']}` ({tf['ns_per_scanline']:.1f} ns, "
                 f"{tf['ratio_acos']:.2f} x acos, {tf['ratio_atan2']:.2f} x atan2)." if tf else
                 "; no trig-free setup is within the error tolerance."), ""]
    return L + numpy_costs(short)


def numpy_costs(short) -> list:
    """Why a setup's numpy time depends on the format: one multiply's cost an element, each
    setup's operations, and their product beside the measured time (``spans.numpy_op_costs``)."""
    ops = short.get("numpy_ops") or []
    if not ops:
        return []
    by = {(r["setup"], r["dtype"]): r for r in short["setups"] if r["arithmetic"] == "numpy"}
    per = ", ".join(f"{r['dtype']} {r['multiply_ns_per_element']:.2f} ns" for r in ops)
    L = ["What numpy charges for: one elementwise multiply costs, an element "
         f"({ops[0]['elements']:,} elements, median of the rounds), {per}. Numpy's float16 loops convert every "
         "element to float32 and back one at a time, its float32 and float64 loops are vectorized (bfloat16 is "
         "ml_dtypes' loops). A numpy setup is charged that for each of its operations, a library call (acos, "
         "atan2, sin, cos) one among them; `ops` counts a scanline's floating-point operations from the jaxpr "
         "of the same code (`bench.spans.float_ops`), `ops x multiply` is that count times one multiply's "
         "cost, beside the measured time:", "",
         "| setup | " + " | ".join(f"{r['dtype']} ops | ops x multiply | measured" for r in ops) + " |",
         "|---|" + "---|---|---|" * len(ops)]
    for s in ops[0]["float_ops"]:
        cells = []
        for r in ops:
            n = r["float_ops"].get(s)
            t = by.get((s, r["dtype"]))
            cells += ["-" if n is None else str(n),
                      "-" if n is None else f"{n * r['multiply_ns_per_element']:.1f}",
                      "-" if t is None else f"{t['ns_per_scanline']:.1f}"]
        L.append(f"| {s} | " + " | ".join(cells) + " |")
    return L + [""]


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
    return (f"; of the methods that interpolate the cosine (Gouraud interpolates the intensity), "
            f"{_label_acc(acc, c)}, {c['seconds'] * 1e3:.2f} ms, {_f(c.get('ratio_phong'))} x Phong's frame")


def _torus(short) -> list:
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
        L.append("")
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
