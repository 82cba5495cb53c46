"""The short-span sections of paper/performance.md (issue 12), from ``result['short_spans']``."""

from __future__ import annotations

import math

import numpy as np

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
    from .frames_report import torus
    from .setups_report import setups

    L += setups(short)
    L += torus(short)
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


def _primitives(jaxpr) -> set:
    """Every primitive's name in a jaxpr, nested ones included."""
    names = set()
    for eqn in getattr(jaxpr, "jaxpr", jaxpr).eqns:
        names.add(eqn.primitive.name)
        for p in eqn.params.values():
            for sub in (p if isinstance(p, (tuple, list)) else (p,)):
                if hasattr(sub, "eqns") or hasattr(sub, "jaxpr"):
                    names |= _primitives(sub)
    return names


def native_methods(methods) -> tuple[list, list]:
    """(methods whose steps run as one native kernel, methods whose steps run as an XLA loop),
    read off each one's traced pipeline (a foreign-function call, or a while loop), float32."""
    import jax

    from .. import shading

    na, nb, light = np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]), np.array([[0.6, 0.8, 0.0]])
    native, loops = [], []
    for m in methods:
        run, args = shading.pipeline(m, na, nb, light, 4)
        prims = _primitives(jax.make_jaxpr(run)(*args))
        if any("ffi" in p or "custom_call" in p for p in prims):
            native.append(m)
        elif prims & {"while", "scan"}:
            loops.append(m)
    return native, loops


def _loops_note(short) -> list:
    """Why some recurrences cost several ns a pixel at every length: they run as XLA loops."""
    measured = list(dict.fromkeys(r["method"] for r in short["spans"] if r["timed"] == "shading.pipeline"))
    native, loops = native_methods(measured)
    if not loops:
        return []
    f16 = "float16" in short["config"]["dtypes"] and not _native_f16(short)
    return [f"Recurrences with a native kernel (`accuracy.native`: {', '.join(native)}) "
            f"run all their steps in one call; {', '.join(loops)} have none and run their steps as an XLA loop, "
            "about one small kernel launch a step, which is their cost a pixel at every span length (XLA "
            "inlines a loop of one step: hence their k = 1 column below the k = 2 one)"
            + ("; on this CPU (no AVX512-FP16) the native kernels have no float16, so in float16 every "
               "recurrence runs as an XLA loop" if f16 else "") + ".", ""]


def _native_f16(short) -> bool:
    """Whether the machine the section was measured on had AVX512-FP16 (the native float16 kernels)."""
    simd = short.get("environment", {}).get("machine", {}).get("simd") or []
    return "avx512_fp16" in simd


def _span_tables(short) -> list:
    fits = {(f["method"], f["setup"], f["dtype"], f["timed"]): f for f in short["fits"]}
    ks = short["config"]["span_k"]
    L = ["### Cost against span length", "",
         f"ns per pixel (sample), jax-jit; in brackets the ratio to the floor at that k in the same rounds. "
         "`a`, `b`: the line a + b n through the cost of a scanline of n = k + 1 samples (`bench.fit_line`, "
         "relative residuals): a the per-scanline setup, b the per-pixel cost; a/b the span at which the setup "
         f"costs what the pixels do. Figure: [`{FIGURE}`](../{FIGURE}).", ""] + _loops_note(short)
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
         "pixel at every longer k, in the same rounds (no fit), in brackets the share of the torus's spans at least "
         "that long. Where the two lines' pixel costs b are close the fitted break-even moves far with noise; "
         "'fit unreliable' where either line misses a point by more than 30 % or has a negative setup cost a. "
         "The measured one and the frames below are the firmer answer.", "",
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
            ms = measured_share(short, m, st, d)
            flag = " (fit unreliable)" if r is not None and fit_unreliable(short, m, st, d) else ""
            cells.append("-" if r is None else f"{_be(r)}{flag} ({100 * r.get('torus_share_cheaper', float('nan')):.0f} %); "
                         f"measured: {measured_crossover(short['spans'], m, st, d)}"
                         + ("" if ms is None else f" ({100 * ms:.0f} %)"))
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
        share = measured_share(short, "demoivre", st, d)
        when = {"always": "at every span length", "never": "at no span length"}.get(r["how"], _be(r))
        flag = ", a fit unreliable" if fit_unreliable(short, "demoivre", st, d) else ""
        mk = measured_k(short["spans"], "demoivre", st, d)
        L.append(f"- {d}: {'never cheaper in the grid' if mk is None else f'cheaper from k = {mk}'} as measured "
                 f"({when} by the fitted lines{flag}); the torus's spans as long: "
                 f"{_f(None if share is None else 100 * share, '{:.0f}')} %.")
    return L + [""]


def measured_k(span_recs, method, setup, dtype):
    """The smallest k of the grid from which ``method`` was cheaper a pixel than Phong at every
    longer k of the grid, in the same rounds (no fit); None where it was not at the longest."""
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
    return start


def measured_crossover(span_recs, method, setup, dtype) -> str:
    """``measured_k`` in words."""
    start = measured_k(span_recs, method, setup, dtype)
    return "never in the grid" if start is None else f"from k = {start}"


def measured_share(short, method, setup, dtype):
    """The share of Figure 2's torus spans at least as long as the measured crossing (spans of
    k + 1 pixels or more), None without a distribution."""
    dist = short.get("distribution", {}).get(short["config"].get("figure2"))
    if dist is None:
        return None
    from .frames import span_share

    start = measured_k(short["spans"], method, setup, dtype)
    return 0.0 if start is None else span_share(dist["histogram"], lambda px: px >= start + 1)


def fit_unreliable(short, method, setup, dtype, miss=0.3) -> bool:
    """Whether the fitted break-even rests on a poor fit: either line misses a point by more than
    ``miss``, or has a negative setup cost a."""
    fits = {(f["method"], f["setup"], f["dtype"]): f for f in short["fits"] if f["timed"] == "shading.pipeline"}
    pair = [fits.get((method, setup, dtype)), fits.get(("phong", "acos", dtype))]
    return any(f is None or f["max_rel_residual"] > miss or f["setup_ns"] < 0 for f in pair)
