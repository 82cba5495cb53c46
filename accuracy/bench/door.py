"""The front door (issue 11): ``accuracy.shade`` end to end against its compiled pipeline.

``shade`` adds to ``shading.pipeline`` everything a user's call pays for: the argument
checks, the rounding to the format, the checks compiled beside the values
(``accuracy.checked``: finite, non-zero inputs, their scaling, opposite normals, the
usability prefilter, one sum a row for the non-finite check), the host's reading of
them and the copy of the values to the host. Both are timed here in the same
interleaved rounds, each run on the next of the input sets, at the sizes
``BenchConfig.door_sizes`` (4096 scanlines x k = 1024, and the short spans' 16,384 x
k = 7), and the target (``targets.TARGETS['shade_door']``) is their ratio.

Beside them, in the same rounds, the door's parts alone (``door_parts``): the argument
checks and rounding (``shading._configure``), the compiled checks of the inputs
(``checked.prologue``) and of the values (``checked.epilogue``), each on prepared
arguments, so that a record says where the door's time goes (what the parts do not
cover is the dispatches and the host's reading of their results).
"""

from __future__ import annotations

from . import machine
from .harness import against_pipeline, inputs, section_result
from .targets import TARGETS


def time_door(cfg, methods_, log, env=None) -> dict:
    """One record a (method, size): the medians of ``shade`` and of its pipeline, same rounds."""
    from .. import shading

    t = TARGETS["shade_door"]
    dtype, backend = t.params["dtype"], t.params["backend"]
    env = dict(env) if env else machine.environment()
    recs = []
    for S, k in cfg.door_sizes:
        sets = inputs(cfg.seed, S, cfg.input_sets)
        for m in methods_:
            p, s, parts = against_pipeline(m, sets, k, dtype, backend, "shade",
                                           lambda *a: shading.shade(*a, dtype=dtype, backend=backend),
                                           cfg.door_repeats, parts=door_parts(m, sets, k, dtype, backend))
            rec = {"method": m, "backend": backend, "dtype": dtype, "scanlines": S, "k": k,
                   "seconds_pipeline": p["seconds"], "seconds_shade": s["seconds"],
                   "seconds_pipeline_min": p["seconds_min"], "seconds_shade_min": s["seconds_min"],
                   "ratio": s["seconds"] / p["seconds"], "ratio_of_minima": s["seconds_min"] / p["seconds_min"],
                   **{f"seconds_{part}": v["seconds"] for part, v in parts.items()},
                   "runs": p["runs"], "limit": t.limit, "met": t.met(s["seconds"] / p["seconds"])}
            recs.append(rec)
            log(f"  door {m:<16} {S:>6} x {k + 1:<5} shade {rec['seconds_shade'] * 1e3:7.3f} ms  pipeline "
                f"{rec['seconds_pipeline'] * 1e3:7.3f} ms  x {rec['ratio']:.2f} (min/min x {rec['ratio_of_minima']:.2f})")
    return section_result(env, cfg, cfg.door_sizes, cfg.door_repeats, dtype, backend, methods_, recs)


PARTS = ("configure", "prologue", "epilogue")     # door_parts' names, in the door's order


def door_parts(method, sets, k, dtype: str, backend: str) -> dict:
    """{part: once}: each part of ``shade``'s door alone, rotating over ``sets`` as the
    pipeline does (``PARTS``): ``configure`` from the caller's float64 arrays, ``prologue``
    on the rounded inputs, ``epilogue`` on the pipeline's own results. jax only (the
    compiled checks are jax's); {} for another backend."""
    if backend != "jax":
        return {}
    from .. import backends, checked, shading, usability
    from .harness import block, rotating

    kw = dict(dtype=dtype, backend=backend, setup="acos", eps=0.0, fallback="constant", view=None,
              shininess=None, normalize=True)
    conf = [shading._configure(method, *s, k, **kw, check_values=False) for s in sets]
    cfg, _, eps, shininess, fmt = conf[0]
    lohi = usability.prefilter(cfg.method, fmt, backend, cfg.setup, eps, cfg.steps)

    def epilogue_args(batch):        # the pipeline's results on the prologue's, as checked.run has them
        na, nb, light, view, kk, issue = checked.run_prologue(cfg, batch, fmt, lohi)
        with backends.precision_scope(fmt):
            out, flags = shading._jitted(cfg)(na, nb, light, view, kk, eps, shininess)
        return out, flags, issue, kk

    return {"configure": rotating(lambda *a: shading._configure(method, *a, k, **kw, check_values=False),
                                  sets, block_on=False),
            "prologue": rotating(lambda b: block(checked.run_prologue(cfg, b, fmt, lohi)),
                                 [(c[1],) for c in conf], block_on=False),
            "epilogue": rotating(lambda *a: checked.run_epilogue(cfg, fmt, *a),
                                 [epilogue_args(c[1]) for c in conf])}


def door_rows(door: dict) -> list:
    """(what, target, measured, met) for the targets table: the target's methods at every size."""
    t = TARGETS["shade_door"]
    rows = []
    for r in door.get("records", []):
        if r["method"] in t.params["methods"]:
            rows.append((f"{r['method']}, {r['backend']}, {r['dtype']}, {r['scanlines']} x {r['k'] + 1}: "
                         "`shade` end to end over its pipeline", t.what,
                         f"{r['ratio']:.2f} x ({r['seconds_shade'] * 1e3:.3f} ms against "
                         f"{r['seconds_pipeline'] * 1e3:.3f} ms, same rounds; min/min {r['ratio_of_minima']:.2f}; "
                         "section 'The front door')", t.met(r["ratio"])))
    return rows


def section(door: dict) -> list:
    """The report's section: every method at every size."""
    from .report import header

    c = door["config"]
    L = ["## The front door: `shade` end to end against its pipeline", "",
         f"`accuracy bench --only door` (issue 11); {c['backend']}, {c['dtype']}; medians of {c['repeats']} "
         f"interleaved rounds, inputs rotating over {c['input_sets']} sets, seed {c['seed']}. `shade` adds the "
         "argument checks, the rounding, the checks compiled beside the values (`accuracy.checked`), their "
         "reading on the host and the copy of the values; the target is "
         f"{TARGETS['shade_door'].what} ({', '.join(TARGETS['shade_door'].params['methods'])}).", ""]
    L += header(door["environment"]) + [""]
    has_parts = any(f"seconds_{p}" in r for r in door["records"] for p in PARTS)
    if has_parts:
        L += ["Beside them, in the same rounds, the door's parts alone, each on prepared arguments "
              "(`bench.door.door_parts`): the argument checks and rounding (`configure`), the compiled "
              "checks of the inputs (`prologue`) and of the values (`epilogue`); the rest, shade - pipeline - "
              "parts, is the dispatches and the host's reading of the results (below zero where the "
              "pipeline's own spread from round to round is larger than the door: the slowest pipelines).", ""]
    cols = ["method", "scanlines x samples", "shade ms", "pipeline ms", "ratio", "min/min"]
    if has_parts:
        cols += [f"{p} ms" for p in PARTS] + ["rest ms"]
    L += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in door["records"]:
        row = [r["method"], f"{r['scanlines']} x {r['k'] + 1}", f"{r['seconds_shade'] * 1e3:.3f}",
               f"{r['seconds_pipeline'] * 1e3:.3f}", f"{r['ratio']:.2f}", f"{r['ratio_of_minima']:.2f}"]
        if has_parts:
            got = [r.get(f"seconds_{p}") for p in PARTS]
            row += ["-" if v is None else f"{v * 1e3:.3f}" for v in got]
            rest = None if None in got else r["seconds_shade"] - r["seconds_pipeline"] - sum(got)
            row.append("-" if rest is None else f"{rest * 1e3:.3f}")
        L.append("| " + " | ".join(row) + " |")
    return L + [""]
