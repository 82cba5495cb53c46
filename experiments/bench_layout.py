"""Where a recurrence's time goes in XLA on the CPU: the layouts behind ``backends._jax_recur``.

    python experiments/bench_layout.py [--scanlines 4096] [--k 1024] [--rounds 9]

Times De Moivre's pipeline (``shading.pipeline``) with the plain ``lax.scan`` recurrence
(ys stacked (k, S), moved to (S, k+1) by a whole-output transpose) and with the tiled
one the library uses (16 steps into a (16, S) tile, transposed in cache), beside the
floor (a jitted ``full`` of the output) and Phong, in interleaved rounds; checks that
the two recurrences agree bitwise; writes results/bench_layout.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Config:
    scanlines: int = 4096
    k: int = 1024
    rounds: int = 9
    out: str = "results/bench_layout.json"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for f, d in asdict(Config()).items():
        ap.add_argument(f"--{f}", type=type(d), default=d)
    cfg = Config(**vars(ap.parse_args(argv)))
    import jax
    import jax.numpy as jnp

    from accuracy import backends, bench, samples, shading

    sets = [samples.scanlines(cfg.scanlines, seed=j)[:3] for j in range(2)]
    cands, outs = {}, {}

    def add(name, method):
        pipes = [shading.pipeline(method, *s, cfg.k) for s in sets]
        state = {"i": 0}

        def once():
            state["i"] += 1
            run, args = pipes[state["i"] % 2]
            return jax.block_until_ready(run(*args))
        outs[name] = np.asarray(once()[0])
        once()
        cands[name] = (once, [])

    full = jax.jit(lambda x: jnp.full((1, cfg.scanlines, cfg.k + 1), x, jnp.float32))
    cands["floor (jitted full, fresh buffer)"] = (lambda: jax.block_until_ready(full(1.0)), [])
    add("phong", "phong")
    add("demoivre, tiled recurrence", "demoivre")
    saved = backends._jax_recur
    try:
        backends._jax_recur = backends._jax_scan_recur
        shading._jitted.cache_clear()
        add("demoivre, lax.scan + transpose", "demoivre")
    finally:
        backends._jax_recur = saved
        shading._jitted.cache_clear()
    for _ in range(cfg.rounds):
        for once, times in cands.values():
            t0 = time.perf_counter()
            once()
            times.append(time.perf_counter() - t0)
    floor = float(np.median(cands["floor (jitted full, fresh buffer)"][1]))
    rows = []
    for name, (_, times) in cands.items():
        med = float(np.median(times))
        rows.append({"variant": name, "seconds": med, "seconds_min": float(min(times)),
                     "floor_ratio": med / floor})
        print(f"{name:<36} {med * 1e3:8.2f} ms   floor x{med / floor:6.2f}")
    same = bool(np.array_equal(outs["demoivre, tiled recurrence"], outs["demoivre, lax.scan + transpose"]))
    print(f"tiled and scan recurrences bitwise equal: {same}")
    path = Path(cfg.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"environment": bench.environment(), "config": asdict(cfg), "rows": rows,
                                "bitwise_equal": same}, indent=1))
    print(f"wrote {path}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
