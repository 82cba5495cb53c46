"""The cost of the rounding-error analysis (issue 10): ``accuracy.analysis.bound`` against
the plain kernel it analyses, as a ratio in the same run.

The analysis runs the pipeline's own code on balls (``accuracy.analysis.ball``: a centre
and two radii a value), by each engine of ``BenchConfig.analysis_engines``: "jit", the
balls traced into one compiled XLA program and a recurrence one scan
(``accuracy.analysis.compiled``), and "numpy", every operation a numpy pass and a Python
loop a recurrence step. The kernel is the compiled pipeline (``shading.pipeline``,
jax-jit). At ``BenchConfig.analysis_sizes`` (the issue's 4096 scanlines x 1025 samples,
float32), on rotating inputs, the kernel is timed back to back first (its fastest run is
the ratio's denominator), then each engine in interleaved rounds with the kernel (its median there
kept beside it), medians, the compilation left in the warm-up call; the target
(``targets.TARGETS['analysis_speed']``) is the ratio of the "jit" engine.
"""

from __future__ import annotations

from . import machine
from .harness import against_pipeline, back_to_back, inputs, rotating, section_result
from .targets import TARGETS

TARGET_ENGINE = "jit"        # the engine a user runs for speed; results before it was recorded were numpy's


def time_analysis(cfg, methods_, log, env=None) -> dict:
    """One record a (method, engine, size): the medians of the analysis and of the kernel (back
    to back, and in the analysis's rounds), in the same run."""
    from .. import analysis, shading

    t = TARGETS["analysis_speed"]
    dtype, backend = t.params["dtype"], t.params["backend"]
    env = dict(env) if env else machine.environment()
    recs = []
    for S, k in cfg.analysis_sizes:
        sets = inputs(cfg.seed, S, cfg.input_sets)
        for m in methods_:
            # the ratio's kernel: its fastest of back-to-back runs, once for both engines, before
            # any analysis ran (right after one, with its buffers just freed and the caches full
            # of its balls, the kernel took up to 9x its own time on 2026-12-25, and this VM's
            # medians move 2-5x with the load): a ratio no smaller than the kernel's own. The
            # interleaved median is kept beside it
            pipes = [shading.pipeline(m, *s, k, dtype=dtype, backend=backend) for s in sets]
            hot = back_to_back(rotating(pipes[0][0], [q[1] for q in pipes]), max(cfg.analysis_repeats, 10))
            for engine in cfg.analysis_engines:
                p, a, _ = against_pipeline(
                    m, sets, k, dtype, backend, "analysis",
                    lambda *a, engine=engine: analysis.bound(*a, dtype=dtype, backend=backend, engine=engine),
                    cfg.analysis_repeats)
                ratio = a["seconds"] / hot["seconds_min"]
                rec = {"method": m, "engine": engine, "backend": backend, "dtype": dtype, "scanlines": S, "k": k,
                       "seconds_kernel": hot["seconds_min"], "seconds_kernel_interleaved": p["seconds"],
                       "seconds_analysis": a["seconds"], "ratio": ratio,
                       "ratio_interleaved": a["seconds"] / p["seconds"],
                       # the first call: the compilation (jit), or a numpy run with cold caches
                       "seconds_first_call": a["seconds_first_call"],
                       "ns_per_pixel_analysis": a["seconds"] / (S * (k + 1)) * 1e9,
                       "runs": a["runs"], "limit": t.limit, "met": t.met(ratio)}
                recs.append(rec)
                log(f"  analysis {m:<16} {engine:<5} {S:>6} x {k + 1:<5} bound {rec['seconds_analysis'] * 1e3:9.1f} ms"
                    f"  kernel {rec['seconds_kernel'] * 1e3:7.3f} ms  x {ratio:.0f}"
                    f"  first call {rec['seconds_first_call']:.1f} s")
    out = section_result(env, cfg, cfg.analysis_sizes, cfg.analysis_repeats, dtype, backend, methods_, recs)
    out["config"]["engines"] = list(cfg.analysis_engines)
    return out


def analysis_rows(result: dict) -> list:
    """(what, target, measured, met) for the targets table: the target's methods."""
    t = TARGETS["analysis_speed"]
    rows = []
    records = result.get("records", [])
    # the target's engine where it was measured (records from before the engines: numpy's)
    engine = TARGET_ENGINE if any(r.get("engine") == TARGET_ENGINE for r in records) else "numpy"
    for r in records:
        if r["method"] in t.params["methods"] and r.get("engine", "numpy") == engine:
            rows.append((f"{r['method']}, {r['dtype']}, {r['scanlines']} x {r['k'] + 1}: `analysis.bound` "
                         f"(engine {r.get('engine', 'numpy')}) over "
                         f"the {r['backend']} kernel", t.what,
                         f"{r['ratio']:.0f} x ({r['seconds_analysis'] * 1e3:.0f} ms against "
                         f"{r['seconds_kernel'] * 1e3:.2f} ms, the kernel back to back in the same run; section "
                         "'The cost of the analysis')",
                         t.met(r["ratio"])))
    return rows


def section(result: dict) -> list:
    """The report's section: every method timed."""
    from .report import header

    c = result["config"]
    t = TARGETS["analysis_speed"]
    L = ["## The cost of the analysis: `analysis.bound` against its kernel", "",
         f"`accuracy bench --only analysis` (issue 10); the bound's rounding model for {c['backend']}, "
         f"{c['dtype']}; medians of {c['repeats']} interleaved rounds, inputs rotating over {c['input_sets']} "
         f"sets, seed {c['seed']}. The analysis runs the pipeline's own code on balls (a centre and two "
         "float64 radii a value), by two engines: `jit` traces it into one compiled XLA program, a recurrence "
         "one scan (`accuracy.analysis.compiled`; its compilation is in the first call, timed apart and "
         "left out of the medians), and `numpy` "
         "runs every operation as numpy passes and a recurrence step as a Python loop (the reference). The "
         "kernel is the compiled pipeline, timed for the ratio back to back in the same run before the "
         "analyses, its fastest run (run right after an analysis, with its buffers just freed and the caches full of its balls, "
         "it took up to 9 times its own time), and in the analysis's rounds (`seconds_kernel_interleaved`). "
         f"The target is {t.what} ({', '.join(t.params['methods'])}, engine "
         f"{TARGET_ENGINE}). A ball operation is about ten float64 operations where the kernel's is one "
         "float32 one, and a recurrence's step also carries its deviation in a norm beside the radii, one "
         "step after another.", ""]
    L += header(result["environment"]) + [""]
    L += ["| method | engine | scanlines x samples | analysis ms | kernel ms | ratio | kernel ms, interleaved "
          "| analysis ns/pixel | first call s |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in result["records"]:
        first, inter = r.get("seconds_first_call"), r.get("seconds_kernel_interleaved")
        L.append(f"| {r['method']} | {r.get('engine', 'numpy')} | {r['scanlines']} x {r['k'] + 1} | "
                 f"{r['seconds_analysis'] * 1e3:.0f} | "
                 f"{r['seconds_kernel'] * 1e3:.3f} | {r['ratio']:.0f} | "
                 f"{'-' if inter is None else f'{inter * 1e3:.3f}'} | {r['ns_per_pixel_analysis']:.0f} | "
                 f"{'-' if first is None else f'{first:.1f}'} |")
    return L + [""]
