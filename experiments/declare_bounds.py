"""How the error bounds in accuracy/methods/__init__.py were declared.

For each format, the fixed design ``accuracy.samples.bound_set`` (seed 7: 24 regular
scanlines, 8 with theta in [1e-7, 1e-2], 8 with theta in pi - [16u, 1600u], 8 grazing)
is shaded by every method in both arithmetics at k = 1, 16, 256, 4096 and compared with
``accuracy.truth`` (mpmath, max(4p, 128) bits). Per method and format:

- k_max: the largest k whose worst error stays under 0.05 (about 13 grey levels);
- a: 3x the worst error of the method's base curve (slerp for the slerp family) on the
  regular and grazing scanlines, in units of u;
- c: 3x the worst of error / kappa(theta) on the edge scanlines;
- b: 3x the worst remaining error / (k^growth s(theta)).

Then each is rounded up to 1, 1.5, 2, 3, 4, 5, 6, 8 times a power of ten. Run:
``python experiments/declare_bounds.py`` (about 3 minutes on 2 cores); it prints the
table to paste, and the tests in tests/test_bounds.py hold the methods to it.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np

from accuracy import DTYPES, FORMATS, METHODS, samples, shade, truth


@dataclass(frozen=True)
class Config:
    ks: tuple = (1, 16, 256, 4096)
    seed: int = 7
    headroom: float = 3.0
    usable: float = 0.05


def round_up(x: float) -> float:
    if x <= 0:
        return 0
    e = 10 ** math.floor(math.log10(x))
    return next(float(f"{s * e:.3g}") for s in (1, 1.5, 2, 3, 4, 5, 6, 8, 10) if x / e <= s)


def measure(cfg: Config, dtype: str) -> tuple:
    na, nb, light, theta = samples.bound_set(dtype, seed=cfg.seed)
    u = FORMATS[dtype].unit_roundoff
    err = {}
    for k in cfg.ks:
        curves = {}
        for name, m in METHODS.items():
            key = m.ideal
            if key not in curves:
                curves[key] = truth.shade(key, na, nb, light, k, dtype=dtype)
            got = [shade(name, na, nb, light, k, dtype=dtype, backend=be).astype(np.float64)
                   for be in ("numpy", "jax")]
            err[name, k] = np.max([np.abs(g - curves[key]).max(-1) for g in got], axis=0) / u
    return theta, err


def declare(cfg: Config, dtype: str, theta, err) -> dict:
    p = FORMATS[dtype]
    out = {}
    regular = np.r_[0:24, 40:48]
    edge = np.r_[24:40]
    for name, m in METHODS.items():
        b_ = m.bound
        kappa = b_.kappa(theta)
        scale = 1 / theta if b_.growth_scale == "theta" else np.ones_like(theta)
        base = m.ideal
        k_max = cfg.ks[0]
        for k in cfg.ks[1:]:
            if err[name, k].max() * p.unit_roundoff > cfg.usable:
                break
            k_max = k
        ks = [k for k in cfg.ks if k <= k_max]
        a = cfg.headroom * max(err[base, k][regular].max() for k in ks)
        c = 0.0 if b_.conditioning == "none" else cfg.headroom * max(
            (err[base, k][edge] / kappa[edge]).max() for k in ks)
        b = 0.0
        if b_.growth > 0:
            b = cfg.headroom * max((np.maximum(err[name, k] - a - c * kappa, 0) / (k ** b_.growth * scale)).max()
                                   for k in ks)
        out[name] = (round_up(a), round_up(b), round_up(c), k_max)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dtypes", default=",".join(DTYPES))
    args = p.parse_args(argv)
    cfg = Config()
    for dtype in args.dtypes.split(","):
        theta, err = measure(cfg, dtype)
        for name, coef in declare(cfg, dtype, theta, err).items():
            print(f"{dtype:9s} {name:16s} (a, b, c, k_max) = {coef}   declared {METHODS[name].bound.coef[dtype]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
