"""A short demonstration: every method's rounding error against mpmath truth.

For seeded random scanlines (theta uniform in (0.001, pi - 0.001), light uniform on the
sphere), each method x format x arithmetic (``--methods``, ``--dtypes``: a selection of
them) is shaded and compared with ``accuracy.truth``; the table gives the max absolute
error in units of the format's unit roundoff u (the headline) and in 8-bit grey levels,
the max absolute error itself, the max ulps over the samples ``metrics.far_from_zero``
only (value and truth of one sign, both >= ``metrics.ULPS_FLOOR`` in magnitude: near
zero an ulp count measures the smallness, not the error) and the share of 8-bit display
values that change.
"""

from __future__ import annotations

import argparse
import math
import time


from . import DTYPES, METHODS, metrics, samples, shade, truth


def selection(methods=None, dtypes=None) -> tuple:
    """(methods, dtypes) the demo runs: the comma-separated names given (each once, in the
    order given), each checked against the registry (``ValueError`` naming the argument),
    or all of them."""
    out = []
    for arg, given, known in (("methods", methods, METHODS), ("dtypes", dtypes, DTYPES)):
        names = list(known) if given is None else [n.strip() for n in given.split(",") if n.strip()]
        bad = [n for n in names if n not in known]
        if not names:
            raise ValueError(f"{arg}: empty selection; valid: {', '.join(known)}")
        if bad:
            raise ValueError(f"{arg}: unknown {', '.join(map(repr, bad))}; valid: {', '.join(known)}")
        out.append(tuple(dict.fromkeys(names)))
    return tuple(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="accuracy demo")
    p.add_argument("--k", type=int, default=256)
    p.add_argument("--scanlines", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--methods", help="comma-separated (default: every registered method)")
    p.add_argument("--dtypes", help="comma-separated (default: all four)")
    args = p.parse_args(argv)
    methods, dtypes = selection(args.methods, args.dtypes)
    na, nb, light, _ = samples.scanlines(args.scanlines, seed=args.seed)
    print(f"# {args.scanlines} random scanlines (seed {args.seed}), k = {args.k}; truth: mpmath "
          f"at max(4p, 128) bits on the inputs rounded to each format")
    print(f"# err/u: max |x - truth| / u, u = 2^-p of the format; grey: 255 max |x - truth| (8-bit "
          f"levels); max ulps: over samples with |value|, |truth| >= {metrics.ULPS_FLOOR:g}, one sign, "
          f"only (- if none)")
    print(f"{'method':16s} {'dtype':9s} {'arith':6s} {'err/u':>9s} {'grey':>9s} {'max abs err':>12s} "
          f"{'max ulps':>9s} {'8-bit changed':>13s}")
    t0 = time.perf_counter()
    for dt in dtypes:
        for name in methods:
            exact = truth.shade(name, na, nb, light, args.k, dtype=dt)
            for be in ("numpy", "jax"):
                got = shade(name, na, nb, light, args.k, dtype=dt, backend=be)
                s = metrics.summary(got, exact, dt)
                mu = "-" if math.isnan(s["max_ulps"]) else f"{s['max_ulps']:.0f}"
                print(f"{name:16s} {dt:9s} {be:6s} {s['max_abs_u']:9.1f} {s['max_grey']:9.3g} "
                      f"{s['max_abs']:12.3e} {mu:>9s} {100 * s['display_changed']:12.2f}%")
    print(f"# {time.perf_counter() - t0:.1f} s")
    return 0
