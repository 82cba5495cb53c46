"""paper/performance.md, generated from a benchmark's JSON: no number typed in, the
targets read from ``bench.targets``."""

from __future__ import annotations

from . import allocator
from .harness import FAULTED
from .targets import TARGETS


def _judged(r, key):
    """The fault-free ratio where there is one (see harness.stats), else the plain one."""
    ff = r.get(f"{key}_fault_free")
    return (ff, "fault-free") if ff is not None else (r.get(key), "all runs")


def _cell(r, prefix, faulted):
    inter, how = _judged(r, f"{prefix}floor_ratio")
    hot, how_hot = _judged(r, f"{prefix}floor_ratio_hot")
    hot_s = "-" if hot is None else f"{hot:.2f} x ({how_hot})"
    return inter, (f"{inter:.2f} x ({how}; all runs {r[f'{prefix}floor_ratio']:.2f} x, "
                   f"{faulted}/{r['runs']} runs faulted); back to back {hot_s}")


def _verdict(ok) -> str:
    if isinstance(ok, str):
        return ok
    return "-" if ok is None else ("met" if ok else "not met")


def target_rows(result: dict) -> list:
    """(what, target, measured, verdict) for every target the run measured."""
    from ..methods import METHODS

    by = {(r["method"], r["backend"], r["dtype"]): r for r in result["records"]}
    rows = []

    def add(what, target, value, ok):
        rows.append((what, target, value, _verdict(ok)))

    def mm(r):
        return f"; min/min {r['floor_ratio_of_minima']:.2f}" if r.get("floor_ratio_of_minima") else ""

    def kernel_rows(m, t):
        r = by.get((m, t.params["backend"], t.params["dtype"]))
        if not r:
            return
        v, text = _cell(r, "", r.get("runs_faulted"))
        add(f"{m}, jax, float32: pipeline", t.what, f"{text}{mm(r)}", t.met(v))
        if r.get("kernel_floor_ratio") is not None:
            v, text = _cell(r, "kernel_", r.get("kernel_runs_faulted"))
            add(f"{m}, jax, float32: kernel alone", t.what, text, t.met(v))

    for m in TARGETS["demoivre_floor_ratio"].params["methods"]:
        kernel_rows(m, TARGETS["demoivre_floor_ratio"])
    for m, meth in METHODS.items():
        if meth.recurrence and m not in TARGETS["demoivre_floor_ratio"].params["methods"]:
            kernel_rows(m, TARGETS["recurrence_floor_ratio"])
    for m in TARGETS["reported_floor_ratio"].params["methods"]:
        kernel_rows(m, TARGETS["reported_floor_ratio"])
    door = TARGETS["shade_door"]
    if result.get("door"):         # measured in the same rounds, at both sizes (bench.door)
        from .door import door_rows

        for what, target, value, ok in door_rows(result["door"]):
            add(what, target, value + _other_run(result["door"], result), ok)
    for m in () if result.get("door") else door.params["methods"]:
        r = by.get((m, door.params["backend"], door.params["dtype"]))
        if r and r.get("seconds_shade"):
            ratio = r["seconds_shade"] / r["seconds"]
            add(f"{m}, jax, float32: `shade` end to end over its pipeline", door.what,
                f"{ratio:.2f} x ({r['seconds_shade'] * 1e3:.2f} ms against {r['seconds'] * 1e3:.2f} ms; "
                "medians of separate rounds)", door.met(ratio))
    if result.get("analysis"):     # the rounding-error analysis against its kernel (bench.analysis)
        from .analysis import analysis_rows

        for what, target, value, ok in analysis_rows(result["analysis"]):
            add(what, target, value + _other_run(result["analysis"], result), ok)
    t = TARGETS["truth_rate"]
    for tr in result.get("truth", []):
        if tr["fast"]:
            rate = tr.get("pixels_per_cpu_second", tr["pixels_per_second"])
            per = tr.get("pixels_per_cpu_second_runs") or [rate]
            add(f"truth {tr['method']}, {tr['digits']} digits", t.what,
                f"{rate:,.0f} px per CPU second, median of {len(per)} (runs {min(per):,.0f} - {max(per):,.0f}; "
                f"{tr['pixels_per_second']:,.0f} px/s wall)", t.met(rate))
    lin, expo = TARGETS["scaling_linear"], TARGETS["scaling_exponent"]
    for s in result.get("scaling", {}).values():
        if "max_rel_residual" in s:
            add(f"{s['method']} cost vs {s['axis']}", lin.what,
                f"a + b {s['axis']}: a = {s['fixed_seconds'] * 1e3:.3f} ms, b = {s['seconds_per_unit'] * 1e9:.1f} ns, "
                f"worst miss {100 * s['max_rel_residual']:.0f} %; power-law exponent {s['exponent']:.2f} "
                f"(upper half {s['exponent_upper_half']:.2f})",
                s["seconds_per_unit"] > 0 and lin.met(s["max_rel_residual"]))
        else:
            add(f"{s['method']} cost vs {s['axis']}", expo.what,
                f"{s['exponent']:.2f} (upper half {s['exponent_upper_half']:.2f})", expo.met(abs(s["exponent"] - 1)))
    mem = result.get("memory", [])
    if len(mem) >= 2:
        a, b = mem[0], mem[-1]
        grow = b["peak_rss_bytes"] / a["peak_rss_bytes"]
        add("streamed sweep peak memory", TARGETS["memory_flat"].what,
            f"x{grow:.2f} for x{b['scanlines'] / a['scanlines']:.0f} the scanlines", TARGETS["memory_flat"].met(grow))
    return rows


def _other_run(section: dict, result: dict) -> str:
    """Where a section was measured in another run than the table's (``--only``): which."""
    e, main = section.get("environment") or {}, result.get("environment") or {}
    if (e.get("git_commit"), e.get("date")) == (main.get("git_commit"), main.get("date")):
        return ""
    cpu = (e.get("machine") or {}).get("cpu", "machine not recorded")
    return f"; another run: commit {str(e.get('git_commit'))[:7]}, {e.get('date')}, {cpu}"


def targets_table(result: dict) -> list:
    """The targets, each with the measured value beside it (met or not)."""
    rows = target_rows(result)
    if not rows:
        return []
    c = result["config"]
    note = ["Ratios over the floor timed in the same rounds. A target is judged on the medians of the "
            "runs whose output did not fault in (both sides; see `bench.harness.stats`: this machine pages out "
            "memory left untouched, so any program's fresh output, the floor's included, sometimes "
            "faults in page by page); the median of all runs and the count of faulted runs are beside it. "
            "The targets are data, `accuracy/bench/targets.py`.", ""]
    return ([f"## The targets ({c['scanlines']} x {c['k'] + 1}, this machine, this run; a row measured in "
             "another run names it)", ""] + note +
            ["| what | target | measured | |", "|---|---|---|---|"] +
            [f"| {a} | {b} | {v} | {ok} |" for a, b, v, ok in rows] + [""])


def native_words(env) -> str:
    n = env.get("native") or {}
    if n.get("native"):
        formats = ", ".join(n.get("dtypes") or ("float32", "float64", "bfloat16"))
        return (f"native kernels in {formats} (`accuracy.native`, {n.get('compiler')}, `{n.get('flags')}`; "
                "bitwise the XLA program's values, within a few ulps where XLA itself fuses "
                "differently: `tests/test_native.py`)")
    return f"XLA loops ({n.get('reason', 'native kernels not recorded')})"


def header(env: dict) -> list:
    """The machine, versions, commit and flags of a run, as the report's bullet lines."""
    m = env["machine"]
    return [f"- machine: {m['cpu']}, {m['cores']} cores "
            f"(SIMD: {', '.join(m['simd']) or 'unknown'}); load average at start "
            f"{', '.join(f'{x:.2f}' for x in (m.get('load_average') or []))}, at the end "
            f"{', '.join(f'{x:.2f}' for x in (m.get('load_average_end') or []))} "
            "(1, 5, 15 min; above the core count the machine was shared and every time is inflated)",
            "- versions: " + ", ".join(f"{k} {v}" for k, v in env["versions"].items()),
            f"- commit {env.get('git_commit')}, {env['date']}; XLA_FLAGS='{env.get('xla_flags', '')}'; "
            f"allocator: {allocator.words(env)}"]


def _ms(st):
    return "-" if st is None else f"{st['seconds'] * 1e3:.3f} ms ({st['seconds_min'] * 1e3:.3f})"


def markdown(result: dict) -> str:
    """paper/performance.md, generated from a benchmark's JSON: no number typed in."""
    from . import spans_report

    L = ["# Performance", "",
         f"Generated by `accuracy bench` from `{result.get('json_path', 'its JSON')}`; do not edit by hand.", ""]
    if result.get("records"):
        L += _long_spans(result)
    if result.get("short_spans"):
        L += spans_report.sections(result["short_spans"])
    if result.get("door"):
        from .door import section

        L += section(result["door"])
    if result.get("point_light"):      # its own environment: maybe another machine (bench.point_light)
        from .point_light import section as point_light_section

        L += point_light_section(result["point_light"], result)
    if result.get("analysis"):
        from .analysis import section as analysis_section

        L += analysis_section(result["analysis"])
    L.append("")
    return "\n".join(L)


def _long_spans(result: dict) -> list:
    env, c = result["environment"], result["config"]
    L = header(env) + [
        f"- grid: {c['scanlines']} scanlines x {c['k'] + 1} samples; median of {c['repeats']} interleaved "
        f"rounds (jax), {c['numpy_repeats']} (numpy), inputs rotating over {c['input_sets']} sets, seed {c['seed']}",
        "- timed: `shading.pipeline` (setup + kernel + fallback, compiled); `shade` adds input checks,",
        "  the non-finite check and the host copy (column e2e)", ""]
    L += targets_table(result)
    L += ["## Floors: writing the output once", "",
          "Median (fastest) of the runs.", "",
          "| dtype | jitted, fresh buffer, interleaved | the same, back to back (hot) | donated buffer, "
          f"back to back (warm) | cold (after {c['cold_bytes'] // 2 ** 20} MB traffic) | numpy fill |",
          "|---|---|---|---|---|---|"]
    for d, f in result["floors"].items():
        L.append(f"| {d} | {_ms(f['fresh'])} | {_ms(f.get('hot'))} | {_ms(f['warm'])} | {_ms(f['cold'])} | "
                 f"{_ms(f['numpy'])} |")
    L += ["", "These standalone floors are for reference. Each method's `floor_ratio` is over the fresh-"
          "buffer floor timed again as one more candidate of the method's own interleaved rounds "
          "(the kernels write fresh outputs too), so that both went through the same traffic; `hot` "
          "is the method's runs back to back over that floor's runs back to back. Numpy-backend "
          "ratios are over numpy's fill. Float64's output passes 32 MB, glibc's largest mmap "
          "threshold, so its fresh buffers are new pages each call, the floor's as the methods'.", ""]
    L += ["## Methods", "",
          "Medians; `min/min` is the fastest run over the fastest floor run, less moved by a shared machine. "
          "Recurrences on the jax backend ran as " + native_words(env) + ".", "",
          "`kernel` is a recurrence's kernel alone (`bench.kernel_program`: no setup), interleaved with the rest.",
          "",
          "`faulted`: runs (of the interleaved rounds) whose output faulted in (more than "
          f"{FAULTED} page faults; see `bench.harness.stats`), and the ratio of the fault-free medians.", "",
          "`XLA loop ms`: the same pipeline with the recurrence as an XLA loop (`ACCURACY_NATIVE=0`), in "
          "the same rounds; `speedup` is its fault-free median over the native one's.", "",
          "| method | backend | dtype | ms | e2e ms | Mpx/s | floor_ratio | cold | min/min | hot ms | hot ratio | "
          "kernel ms | kernel ratio | faulted | fault-free ratio | XLA loop ms | speedup |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["records"]:
        fr = lambda key: "-" if r.get(key) is None else f"{r[key]:.2f}"  # noqa: E731
        ms = lambda key: "-" if r.get(key) is None else f"{r[key] * 1e3:.2f}"  # noqa: E731
        faults = "-" if r.get("runs_faulted") is None else f"{r['runs_faulted']}/{r['runs']}"
        L.append(f"| {r['method']} | {r['backend']} | {r['dtype']} | {r['seconds'] * 1e3:.2f} | "
                 f"{r.get('seconds_shade', float('nan')) * 1e3:.1f} | {r['pixels_per_second'] / 1e6:.1f} | "
                 f"{fr('floor_ratio')} | {fr('floor_ratio_cold')} | {fr('floor_ratio_of_minima')} | "
                 f"{ms('seconds_hot')} | {fr('floor_ratio_hot')} | {ms('kernel_seconds')} | "
                 f"{fr('kernel_floor_ratio')} | {faults} | {fr('floor_ratio_fault_free')} | "
                 f"{ms('xla_loop_seconds')} | {fr('native_speedup')} |")
    L += ["", "## The paper's inner-loop argument, measured", "",
          "| backend | dtype | De Moivre ms | Phong ms | De Moivre / Phong | faster |", "|---|---|---|---|---|---|"]
    for r in result["inner_loop"]:
        L.append(f"| {r['backend']} | {r['dtype']} | {r['demoivre_seconds'] * 1e3:.2f} | "
                 f"{r['phong_seconds'] * 1e3:.2f} | {r['demoivre_over_phong']:.2f} | {r['faster']} |")
    L += ["", "## Scaling (jax, float32)", "",
          "Fault-free medians (see `bench.harness.stats`). `a`, `b`: the straight line a + b size through the "
          "times (`bench.fit_exponent`); the power-law exponent is below 1 where the fixed part a "
          "(the per-scanline setup, when k varies) is a large share.", "",
          "| method | axis | values | ms | exponent | upper half | a (ms) | b (ns a unit) | worst miss |",
          "|---|---|---|---|---|---|---|---|---|"]
    for s in result["scaling"].values():
        line = (f"| {s['method']} | {s['axis']} | {', '.join(map(str, s['values']))} | "
                f"{', '.join(f'{t * 1e3:.2f}' for t in s['seconds'])} | {s['exponent']:.3f} | "
                f"{s['exponent_upper_half']:.3f} | ")
        if "fixed_seconds" in s:
            line += (f"{s['fixed_seconds'] * 1e3:.3f} | {s['seconds_per_unit'] * 1e9:.1f} | "
                     f"{100 * s['max_rel_residual']:.0f} % |")
        else:
            line += "- | - | - |"
        L.append(line)
    L += ["", "## Ground truth, one core", "",
          "Medians of the runs (`bench.time_truth`); the slowest and fastest run's px per CPU second beside.", "",
          "| method | path | digits | scanlines x k | runs | px/s (wall) | px per CPU second | range |",
          "|---|---|---|---|---|---|---|---|"]
    for r in result["truth"]:
        cpu = r.get("pixels_per_cpu_second")
        per = r.get("pixels_per_cpu_second_runs") or []
        span = f"{min(per):,.0f} - {max(per):,.0f}" if per else "-"
        L.append(f"| {r['method']} | {'fast (truth_fast)' if r['fast'] else 'plain mpmath'} | {r['digits']} | "
                 f"{r['scanlines']} x {r['k']} | {r.get('runs', 1)} | {r['pixels_per_second']:,.0f} | "
                 f"{'-' if cpu is None else f'{cpu:,.0f}'} | {span} |")
    if result.get("memory"):
        L += ["", "## Memory of a streamed sweep (each size in a fresh process)", "",
              "| method | scanlines | chunk | k | peak RSS | whole output if held |", "|---|---|---|---|---|---|"]
        for r in result["memory"]:
            L.append(f"| {r['method']} | {r['scanlines']} | {r['chunk']} | {r['k']} | "
                     f"{r['peak_rss_bytes'] / 2 ** 20:.0f} MiB | {r['output_bytes_if_held'] / 2 ** 20:.0f} MiB |")
    return L
