"""The torus's real spans: their distribution, and whole frames shaded by each method.

The renderer (``accuracy.render``) walks the torus of Figure 2 (``torus(1, 0.4, 48, 24)``
seen by ``Camera()``, 512 x 512; and a coarser and a finer tessellation) into spans.
A frame's shading is what ``render`` shades: every span of the walk (visible or not),
the calls ``frame.build_calls`` makes (diffuse and Blinn specular from one Z; Gouraud
two calls of lit intensities), batched as ``render.batch`` batches them (buckets of
span length, chunks of a fixed number of rows with a pin span). Timed here: those
chunks' compiled pipelines (``shading.pipeline``), all of one frame run and blocked on
together, interleaved over every method and setup of one format; not timed: the walk,
the z-buffer and the composition, which are the same float64 work for every method, and
``shade_terms``'s checks and host copies (``render``'s own timings give the whole
renderer for reference).
"""

from __future__ import annotations

import numpy as np

from .harness import Interleaved


def torus_spans(n_major: int, n_minor: int, size: int):
    """(mesh, camera, spans, visible pixel count) of the Figure 2 torus at this tessellation."""
    from ..render import Camera, raster, torus

    mesh = torus(1.0, 0.4, n_major, n_minor)
    camera = Camera(width=size, height=size)
    spans = raster.walk(mesh, camera)
    flat, _ = raster.visible(spans)
    return mesh, camera, spans, int(flat.size)


def distribution(spans, visible: int) -> dict:
    """The span lengths (covered pixels a span) of a walk."""
    px = np.asarray(spans.pixels, np.int64)
    q = np.percentile(px, [10, 25, 50, 75, 90, 99])
    return {"spans": int(px.size), "span_pixels": int(px.sum()), "visible_pixels": visible,
            "mean": float(px.mean()), "median": float(np.median(px)),
            "percentiles": dict(zip(("p10", "p25", "p50", "p75", "p90", "p99"), map(float, q))),
            "max": int(px.max()), "share_le_8": float((px <= 8).mean()),
            "histogram": {int(v): int(c) for v, c in zip(*np.unique(px, return_counts=True))}}


def span_share(histogram: dict, keep) -> float:
    """The share of a distribution's spans whose pixel count ``keep(px)`` accepts (the
    histogram's keys are ints, or their strings once read back from JSON)."""
    hist = {int(px): c for px, c in histogram.items()}
    return sum(c for px, c in hist.items() if keep(px)) / sum(hist.values())


def frame_calls(method, mesh, camera, spans):
    """The ``shade_terms`` calls ``render`` makes for ``spans`` (``render.frame.build_calls``)."""
    from ..render import Lighting
    from ..render.frame import build_calls

    k = np.maximum(spans.pixels - 1, 1)
    return build_calls(method, mesh, spans, k, Lighting(), camera.view_direction)


def frame_program(method, mesh, camera, spans, *, dtype, setup):
    """(once, samples computed) shading every span of one frame as ``render`` batches it."""
    from .. import shading
    from ..render.batch import chunks

    runs, computed = [], 0
    for call in frame_calls(method, mesh, camera, spans):
        S = call.k.size
        light = np.broadcast_to(np.asarray(call.light, np.float64), (S, 3))
        view = None if call.view is None else np.broadcast_to(np.asarray(call.view, np.float64), (S, 3))
        for steps, part, sel, kk in chunks(call.k):
            kw = dict(view=view[sel], shininess=call.shininess) if view is not None else {}
            runs.append(shading.pipeline(method, call.na[sel], call.nb[sel], light[sel], kk, dtype=dtype,
                                         setup=setup, normalize=call.normalize, **kw))
            computed += sel.size * (steps + 1) * (2 if view is not None else 1)

    def once():
        import jax

        jax.block_until_ready([run(*args)[0] for run, args in runs])
    return once, computed


def time_frames(cfg, cases, dtype: str, meshes: dict, log) -> list:
    """ms a frame of each (method, setup) on each mesh, in one format's interleaved rounds."""
    bench = Interleaved()
    computed = {}
    for name, (mesh, camera, spans, _) in meshes.items():
        for m, st in cases:
            once, n = frame_program(m, mesh, camera, spans, dtype=dtype, setup=st)
            bench.add((name, m, st), once)
            computed[(name, m, st)] = n
    got = bench.run(cfg.frame_repeats)
    recs = []
    for (name, m, st), res in got.items():
        sec = res.get("seconds_fault_free") or res["seconds"]
        phong = got.get((name, "phong", "acos"))
        ref = (phong.get("seconds_fault_free") or phong["seconds"]) if phong else None
        spans = meshes[name][2]
        recs.append({"mesh": name, "method": m, "setup": st, "dtype": dtype, "arithmetic": "jax-jit",
                     "spans": int(spans.pixels.size), "span_pixels": int(spans.pixels.sum()),
                     "samples_computed": computed[(name, m, st)], "seconds": sec, "seconds_min": res["seconds_min"],
                     "runs": res["runs"], "ratio_phong": sec / ref if ref else None,
                     "ns_per_span_pixel": 1e9 * sec / int(spans.pixels.sum())})
    for name in meshes:
        row = sorted((r for r in recs if r["mesh"] == name), key=lambda r: r["seconds"])
        log(f"  torus {name} {dtype}: " + ", ".join(
            f"{r['method']}/{r['setup']} {r['seconds'] * 1e3:.2f} ms" for r in row[:5]) + " ...")
    return recs


def renderer_reference(mesh, camera, method: str, dtype: str, setup: str = "acos") -> dict:
    """``render``'s own stage timings of one frame (after a first, compiling, frame)."""
    from ..render import render

    render(mesh, camera, method=method, dtype=dtype, setup=setup)
    frame = render(mesh, camera, method=method, dtype=dtype, setup=setup)
    return {"method": method, "dtype": dtype, "setup": setup, "arithmetic": "jax-jit",
            **{f"{k}_seconds": float(v) for k, v in frame.timings.items()}}
