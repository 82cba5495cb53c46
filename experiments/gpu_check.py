"""Check the kernels on a GPU against the CPU, and time the benchmark's grid there.

    python experiments/gpu_check.py [--scanlines 4096] [--k 1024] [--repeats 9] [--out results/gpu]

For every method and dtype the same ``accuracy.shade`` pipeline runs on the GPU and on
the CPU (jax both): the script reports the largest difference in units of the format's
u and the largest error of each against ground truth on a small seeded set (GPU and CPU
fuse differently, so bitwise equality is not expected; both must stay within the
method's declared bound). Then it times ``shading.pipeline`` on the GPU on the full grid,
interleaved rounds, beside a jitted ``full`` of the same shape (the GPU's floor), and
writes one JSON file of tidy records with the machine and versions.

It needs nothing but jax with a GPU backend; with none it says so and exits 0, so that
it may sit in a CI tree. The library sets no global state; this script only picks devices.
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
    repeats: int = 9
    check_scanlines: int = 64
    check_k: int = 256
    dtypes: tuple = ("float32", "float64", "float16", "bfloat16")
    seed: int = 0
    out: str = "results/gpu"


def _gpu():
    import jax

    try:
        gpus = jax.devices("gpu")
    except RuntimeError:
        return None
    return gpus[0] if gpus else None


def check(cfg: Config, gpu, cpu) -> list:
    """GPU against CPU and both against truth, per method and dtype."""
    import jax

    from accuracy import METHODS, samples, shade, truth
    from accuracy.dtypes import resolve

    na, nb, light, theta = samples.scanlines(cfg.check_scanlines, seed=cfg.seed)
    rows = []
    for dtype in cfg.dtypes:
        u = resolve(dtype).unit_roundoff
        for name, m in METHODS.items():
            if cfg.check_k > m.bound.k_max(dtype):
                continue
            exact = truth.shade(name, na, nb, light, cfg.check_k, dtype=dtype)
            got = {}
            for label, dev in (("gpu", gpu), ("cpu", cpu)):
                with jax.default_device(dev):
                    got[label] = shade(name, na, nb, light, cfg.check_k, dtype=dtype).astype(np.float64)
            bound = m.bound(dtype, cfg.check_k, theta)
            err = {lab: np.abs(v - exact).max(axis=-1) for lab, v in got.items()}
            rows.append({"method": name, "dtype": dtype, "k": cfg.check_k,
                         "gpu_minus_cpu_u": float(np.abs(got["gpu"] - got["cpu"]).max() / u),
                         "bitwise_equal": bool(np.array_equal(got["gpu"], got["cpu"])),
                         "gpu_max_error_u": float(err["gpu"].max() / u),
                         "cpu_max_error_u": float(err["cpu"].max() / u),
                         "gpu_within_bound": bool((err["gpu"] <= bound).all()),
                         "cpu_within_bound": bool((err["cpu"] <= bound).all())})
            r = rows[-1]
            print(f"  {name:<17} {dtype:<9} gpu-cpu {r['gpu_minus_cpu_u']:9.2f} u   error gpu "
                  f"{r['gpu_max_error_u']:9.2f} u cpu {r['cpu_max_error_u']:9.2f} u   "
                  f"{'ok' if r['gpu_within_bound'] else 'OVER BOUND'}")
    return rows


def timings(cfg: Config, gpu) -> list:
    import jax
    import jax.numpy as jnp

    from accuracy import METHODS, backends, samples, shading
    from accuracy.dtypes import resolve

    sets = [samples.scanlines(cfg.scanlines, seed=cfg.seed + j)[:3] for j in range(3)]
    rows = []
    for dtype in cfg.dtypes:
        fmt = resolve(dtype)
        cands = {}
        with jax.default_device(gpu):
            with backends.precision_scope(fmt):
                full = jax.jit(lambda x: jnp.full((1, cfg.scanlines, cfg.k + 1), x, fmt.np_dtype))
                vals = [jnp.asarray(v, fmt.np_dtype) for v in (1.0, 2.0, 3.0)]
            cands["floor"] = [lambda i: full(vals[i % 3])]
            for name in METHODS:
                pipes = [shading.pipeline(name, *s, cfg.k, dtype=dtype) for s in sets]
                cands[name] = [lambda i, p=pipes: p[i % 3][0](*p[i % 3][1])]
            times = {n: [] for n in cands}
            for n, (f,) in cands.items():            # compile and warm
                jax.block_until_ready(f(0))
                jax.block_until_ready(f(1))
            for r in range(cfg.repeats):
                for n, (f,) in cands.items():
                    t0 = time.perf_counter()
                    jax.block_until_ready(f(r))
                    times[n].append(time.perf_counter() - t0)
        floor = float(np.median(times["floor"]))
        for n, t in times.items():
            med = float(np.median(t))
            rows.append({"method": n, "backend": "jax-gpu", "dtype": dtype, "scanlines": cfg.scanlines,
                         "k": cfg.k, "seconds": med, "seconds_min": float(min(t)),
                         "pixels_per_second": cfg.scanlines * (cfg.k + 1) / med,
                         "floor_ratio": med / floor})
            print(f"  {n:<17} {dtype:<9} {med * 1e3:9.3f} ms  floor x{med / floor:7.2f}")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for f, default in asdict(Config()).items():
        if isinstance(default, tuple):
            ap.add_argument(f"--{f}", default=",".join(default))
        else:
            ap.add_argument(f"--{f}", type=type(default), default=default)
    a = vars(ap.parse_args(argv))
    a["dtypes"] = tuple(x for x in a["dtypes"].split(",") if x)
    cfg = Config(**a)
    import jax

    gpu = _gpu()
    if gpu is None:
        print("gpu_check: no GPU backend in this jax; nothing to check")
        return 0
    cpu = jax.devices("cpu")[0]
    from accuracy import bench

    env = bench.environment()
    env["gpu"] = str(gpu)
    print(f"# GPU check on {gpu} against {cpu}")
    result = {"environment": env, "config": {k: list(v) if isinstance(v, tuple) else v
                                             for k, v in asdict(cfg).items()}}
    result["check"] = check(cfg, gpu, cpu)
    result["records"] = timings(cfg, gpu)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "gpu_check.json"
    path.write_text(json.dumps(result, indent=1))
    print(f"wrote {path}")
    bad = [r for r in result["check"] if not r["gpu_within_bound"]]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
