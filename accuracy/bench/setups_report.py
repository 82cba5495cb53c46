"""The short-span section's angle setups timed alone (paper/performance.md, issue 12): the
table, the cheapest accurate setup, what each costs an operation, and what numpy charges
for in each format; from ``result['short_spans']``."""

from __future__ import annotations

from .spans_report import _f
from .targets import TARGETS


def setups(short) -> list:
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
    return L + _accuracy_scope() + _vectorized(short) + numpy_costs(short)


def _accuracy_scope() -> list:
    t = TARGETS["accurate_setup"].params
    return [f"'Accurate' is judged in {t['dtype']} ({t['arithmetic']}) only, the format of the trig-free study's "
            f"`{t['column']}`; the other formats' columns time the same setups without that judgment.", ""]


def _vectorized(short) -> list:
    """Whether a setup's compiled cost is its arithmetic or something fixable: ns an operation."""
    ops = next((r["float_ops"] for r in short.get("numpy_ops") or [] if r["dtype"] == "float32"), None)
    jx = {r["setup"]: r for r in short["setups"] if r["dtype"] == "float32" and r["arithmetic"] == "jax-jit"}
    if not ops or not jx:
        return []
    per = ", ".join(f"{s} {jx[s]['ns_per_scanline'] / n:.2f}" for s, n in ops.items() if s in jx and n)
    lib = [s for s in ("acos", "atan2") if s in jx]
    return ["Every setup runs vectorized across the scanlines, traced once into the compiled program (no Python "
            "loop a scanline: `accuracy.setup`). Its float32 jax-jit time over "
            f"its operations (`ops` below), ns an operation: {per}. "
            + (f"The {' and '.join(lib)} setups' few operations include their library calls (acos or atan2, then "
               "sin and cos), whose own arithmetic is their cost; the table setups pay a gather for their lookup; "
               "the polynomial and halving setups run near the vector units' rate. " if lib else "")
            + "Nothing was changed for speed: no setup's cost is a Python loop; the table setups' gather is their "
              "method (a lookup), and the halving setups' divides (s' = s / (2 c')) are in their recurrence, "
              "where a reciprocal would round differently.", ""]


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
