"""The ``accuracy`` command line.

    accuracy methods [--json]                 the registry as a table
    accuracy shade --method demoivre --na 0,0,1 --nb 1,0,0 --light 0,0.6,0.8 --k 8
                   [--dtype float32] [--backend jax] [--setup acos] [--truth] [--json]
                   [--view X,Y,Z [--shininess S]]  (Blinn specular; S defaults to 32)
    accuracy demo [--methods M,..]            every method's error against truth

Further subcommands (reproduce, sweep, bench) live in their own modules, listed in
``EXTENSIONS``; each provides ``register(subparsers)``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

import numpy as np


EXTENSIONS = ("accuracy.sweep.cli", "accuracy.reproduce", "accuracy.bench")


def _vector(text: str):
    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected three comma-separated numbers, got {text!r}")
    if len(vals) != 3:
        raise argparse.ArgumentTypeError(f"expected three comma-separated numbers, got {text!r}")
    return vals


def _method(text: str) -> str:
    """A method name as ``accuracy.shade`` takes it: a registered method or a family's
    ``name:N`` (``angular:32``), refused here with the registry's own message."""
    from .methods import resolve

    try:
        resolve(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def registry_rows():
    from . import opcount
    from .methods import METHODS

    rows = []
    for name, m in METHODS.items():
        row = {"method": name, "source": m.source}
        row.update(opcount.per_pixel(name))
        row["growth"] = m.bound.law
        # the closed form at theta = 1, k = 64, float32 (both arithmetics), in u; k_max per format
        # (a method registered without one: "-", its bound is the per-pixel analysis)
        closed = float(m.bound('float32', 64, 1.0))
        row["bound_u_f32_k64"] = f"{closed / 2.0 ** -24:.4g}" if closed == closed else "-"
        row["k_max_f16/bf16/f32/f64"] = "/".join(str(m.bound.k_max(d)) if closed == closed else "-" for d in
                                                 ("float16", "bfloat16", "float32", "float64"))
        rows.append(row)
    return rows


def format_table(rows, columns) -> str:
    cells = [[str(r[c]) for c in columns] for r in rows]
    widths = [max(len(c), *(len(x[i]) for x in cells)) for i, c in enumerate(columns)]
    line = "  ".join(c.ljust(w) for c, w in zip(columns, widths))
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(x.ljust(w) for x, w in zip(row, widths)) for row in cells]
    return "\n".join(out)


def cmd_methods(args):
    rows = registry_rows()
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print("Per-pixel operations are measured from each kernel's jaxpr (float32).")
    print(format_table(rows, ["method", "mul", "add", "div", "sqrt", "trig", "growth", "bound_u_f32_k64",
                              "k_max_f16/bf16/f32/f64", "source"]))
    return 0


SHININESS_DEFAULT = 32.0     # `shade --view` without --shininess; printed in the output


def _cell(v, fmt):
    if v is None:
        return "-"
    return format(v, fmt) if isinstance(v, float) else str(v)


def cmd_shade(args):
    from . import FORMATS, metrics, shade, truth

    if args.shininess is not None and args.view is None:
        raise ValueError("--shininess: needs --view (the specular term's view direction); "
                         "without --view only the diffuse term is shaded")
    kw = dict(dtype=args.dtype, setup=args.setup, eps=args.eps, fallback=args.fallback)
    shininess_default = args.view is not None and args.shininess is None
    if args.view is not None:
        shininess = SHININESS_DEFAULT if shininess_default else args.shininess
        kw.update(view=args.view, shininess=shininess)
    values = shade(args.method, args.na, args.nb, args.light, args.k, backend=args.backend,
                   normalize=not args.as_given, **kw)
    rec = {"method": args.method, "dtype": args.dtype, "backend": args.backend, "setup": args.setup,
           "k": args.k}
    if args.view is not None:
        rec.update(view=list(args.view), shininess=kw["shininess"], shininess_default=shininess_default)
    rec.update(n=list(range(args.k + 1)), intensity=[float(v) for v in values])
    if args.truth:
        # with --eps, truth follows the branch the method took on this backend
        exact = truth.shade(args.method, args.na, args.nb, args.light, args.k,
                            normalize=not args.as_given, backend=args.backend, **kw)
        far = metrics.ulps_far(values, exact, args.dtype)
        rec["truth"] = [float(v) for v in exact]
        rec["abs_error"] = [float(v) for v in metrics.abs_error(values, exact)]
        rec["err_u"] = [float(v) for v in metrics.abs_error_u(values, exact, args.dtype)]
        rec["grey"] = [float(v) for v in metrics.grey_levels(values, exact)]
        rec["ulps"] = [None if np.isnan(v) else int(v) for v in far]
        rec["unit_roundoff"] = FORMATS[args.dtype].unit_roundoff
        rec["ulps_floor"] = metrics.ULPS_FLOOR
        rec["truth_precision_bits"] = truth.default_precision(FORMATS[args.dtype])
    if args.bound:
        from . import analysis

        att = analysis.attribute(args.method, args.na, args.nb, args.light, args.k, backend=args.backend,
                                 normalize=not args.as_given, **kw)
        b = att.bound
        rec["bound"] = [float(v) for v in b]
        rec["bound_u"] = [float(v) / FORMATS[args.dtype].unit_roundoff for v in b]
        # where the bound comes from: shares at the sample of the largest bound
        n_star = int(np.argmax(np.where(np.isfinite(b), b, -1.0)))
        rec["bound_sources"] = {"n": n_star, "shares": {lab: float(v) for lab, v in att.shares((n_star,)).items()}}
    if args.json:
        print(json.dumps(rec, indent=2))
        return 0
    cols = ["n", "intensity"] + (["truth", "abs_error", "err_u", "grey", "ulps"] if args.truth else []) \
        + (["bound", "bound_u"] if args.bound else [])
    fmts = {"intensity": ".17g", "truth": ".17g", "abs_error": ".3e", "err_u": ".3f", "grey": ".2e",
            "bound": ".3e", "bound_u": ".1f"}
    rows = [{c: _cell(rec[c][i], fmts.get(c, "")) for c in cols} for i in range(args.k + 1)]
    spec = ""
    if args.view is not None:
        spec = (f", Blinn specular: view {','.join(f'{v:g}' for v in args.view)}, shininess "
                f"{kw['shininess']:g}" + (" (the default; --shininess to change)" if shininess_default else ""))
    print(f"# {args.method}, {args.dtype}, {args.backend} arithmetic, setup {args.setup}, k = {args.k}{spec}")
    print(format_table(rows, cols))
    if args.truth:
        u = FORMATS[args.dtype].unit_roundoff
        print(f"# err_u = abs_error / u, u = 2^{int(round(np.log2(u)))} ({args.dtype}); grey = 255 abs_error "
              f"(8-bit grey levels)")
        print(f"# ulps = floats of {args.dtype} between intensity and truth, shown only where |intensity| and "
              f"|truth| >= {metrics.ULPS_FLOOR:g}, of one sign ('-' otherwise: near zero the count measures "
              f"the smallness, not the error)")
    if args.bound:
        print("# bound: |intensity - exact| <= bound, derived from the code's own operations "
              "(accuracy.analysis; bound_u in the format's u)")
        src = rec["bound_sources"]
        top = ", ".join(f"{lab} {100 * v:.0f}%" for lab, v in list(src["shares"].items())[:3] if v == v)
        print(f"# largest contributors to the bound at n = {src['n']} (analysis.attribute): {top}")
    return 0


def cmd_demo(args):
    from . import demo

    argv = ["--k", str(args.k), "--scanlines", str(args.scanlines), "--seed", str(args.seed)]
    for opt in ("methods", "dtypes"):
        if getattr(args, opt) is not None:       # an empty one too: demo refuses it
            argv += [f"--{opt}", getattr(args, opt)]
    return demo.main(argv)


def build_parser():
    from .backends import BACKENDS
    from .dtypes import DTYPES
    from .methods import FALLBACKS, FAMILIES, METHODS

    p = argparse.ArgumentParser(prog="accuracy", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    pm = sub.add_parser("methods", help="print the method registry")
    pm.add_argument("--json", action="store_true")
    pm.set_defaults(func=cmd_methods)

    ps = sub.add_parser("shade", help="shade one scanline")
    ps.add_argument("--method", required=True, type=_method,
                    help=f"one of {', '.join(METHODS)}, or a family's name:N "
                         f"({', '.join(n + ':N' for n in FAMILIES)})")
    ps.add_argument("--na", required=True, type=_vector)
    ps.add_argument("--nb", required=True, type=_vector)
    ps.add_argument("--light", required=True, type=_vector)
    ps.add_argument("--view", type=_vector,
                    help="view direction: shade Blinn's specular term max(0, H.N)^shininess instead")
    ps.add_argument("--shininess", type=float, default=None,
                    help=f"specular exponent, with --view only (default {SHININESS_DEFAULT:g}, printed "
                         "in the output header and JSON)")
    ps.add_argument("--k", required=True, type=int)
    ps.add_argument("--dtype", default="float32", choices=list(DTYPES))
    ps.add_argument("--backend", default="jax", choices=list(BACKENDS))
    ps.add_argument("--setup", default="acos")
    ps.add_argument("--eps", type=float, default=0.0,
                    help="small-angle threshold: scanlines whose computed theta is below it take "
                         "--fallback (default 0: never); --truth then follows the branch taken on --backend")
    ps.add_argument("--fallback", default="constant", choices=list(FALLBACKS),
                    help="what a scanline below --eps computes instead (default constant: L.Na)")
    ps.add_argument("--as-given", action="store_true", help="do not normalize the inputs")
    ps.add_argument("--truth", action="store_true",
                    help="print exact values and errors beside: abs_error, err_u (in the format's u), "
                         "grey (8-bit levels), ulps (only where |intensity|, |truth| >= 1/16, one sign)")
    ps.add_argument("--bound", action="store_true",
                    help="print beside each value the derived bound on its rounding error (accuracy.analysis)")
    ps.add_argument("--json", action="store_true")
    ps.set_defaults(func=cmd_shade)

    pd = sub.add_parser("demo", help="every method's error against truth, briefly")
    pd.add_argument("--k", type=int, default=256)
    pd.add_argument("--scanlines", type=int, default=64)
    pd.add_argument("--seed", type=int, default=0)
    pd.add_argument("--methods", help="comma-separated (default: every registered method)")
    pd.add_argument("--dtypes", help="comma-separated (default: all four)")
    pd.set_defaults(func=cmd_demo)

    for mod in EXTENSIONS:
        importlib.import_module(mod).register(sub)
    return p


VECTOR_OPTIONS = ("--na", "--nb", "--light", "--view")


def _join_negative_vectors(argv: list) -> list:
    """``--nb -3,-6,-9`` as ``--nb=-3,-6,-9``: argparse reads a value that starts with '-'
    and is not a plain negative number as an option ("expected one argument")."""
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else None
        if tok in VECTOR_OPTIONS and nxt is not None and len(nxt) > 1 and nxt[0] == "-" and (nxt[1].isdigit() or nxt[1] in ".,"):
            out.append(f"{tok}={nxt}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv=None) -> int:
    argv = _join_negative_vectors(list(sys.argv[1:] if argv is None else argv))
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, OSError) as exc:     # bad input, or a path it cannot write (--out)
        print(f"accuracy {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
