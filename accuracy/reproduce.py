"""``accuracy reproduce``: every experiment of the paper, its figures and the report.

    accuracy reproduce [--full] [--out DIR] [--seed N] [--quiet]

Steps, in order: Figure 1 (``experiments/figure1.py``), the torus of Figure 2
(``experiments/torus.py``), the per-pixel operation counts of the paper's claim 2
(``accuracy.opcount``, from the jaxprs), the figures (``accuracy.figures``, from the tables only),
the report (``paper/README.md``, from its template and the tables). It writes

    DIR/results/*.parquet   tidy tables with provenance (``accuracy.provenance``)
    DIR/figures/*.png|pdf   the figures
    DIR/paper/README.md     the report

``--out DIR`` is the root under which results/, figures/ and paper/ go, as in
``accuracy sweep --out``. Without it DIR is the source checkout's root, located from the
package (``accuracy.sweep.cli.repository_root``, as a sweep's ``--refresh-committed``
finds it), not the working directory: ``accuracy reproduce`` run from anywhere
regenerates the committed quick-form report in place, which is its job.

The quick form (default) takes about a minute on 2 cores; ``--full`` runs the paper-scale
form (more lights, longer scanlines, more renderings and pixels against truth). Two runs
with the same seed give identical tables, except ``torus_timing`` and
``reproduce_timing`` (wall-clock).
"""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent


def experiment(name: str):
    """Load ``experiments/<name>.py`` from the source tree (a script, not a package)."""
    path = ROOT / "experiments" / f"{name}.py"
    if not path.exists():
        raise ValueError(f"experiments/{name}.py not found under {ROOT}: run from a source checkout")
    import sys

    key = f"accuracy_experiments_{name}"
    if key in sys.modules:
        return sys.modules[key]
    spec = importlib.util.spec_from_file_location(key, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[key] = mod      # dataclasses resolve their annotations through sys.modules
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[key]
        raise
    return mod


PAPER_METHODS = ("demoivre", "slerp", "phong", "gouraud")


def opcounts(out: Path, dtype: str = "float32", k1: int = 256, k2: int = 512):
    """Claim 2: per-pixel operations of each method, measured from its jaxpr (``accuracy.opcount``).

    One row per (method, operation): measured and, where the method's source states one,
    claimed count. Written to ``results/opcount.parquet``.
    """
    from . import opcount, provenance
    from .methods import METHODS

    rows = []
    for name in PAPER_METHODS:
        measured = opcount.per_pixel(name, dtype, k1=k1, k2=k2)
        claim = METHODS[name].claimed_cost
        for op in opcount.COLUMNS:
            rows.append(dict(method=name, dtype=dtype, arithmetic="jaxpr (traced)", operation=op,
                             value=float(measured[op]),
                             claimed=float(claim[op]) if op in claim else float("nan"),
                             claim_source=METHODS[name].claim_source))
    return provenance.write_table(pd.DataFrame(rows), Path(out) / "results" / "opcount.parquet",
                                  experiment="opcount", seed=None, k=(k1, k2),
                                  sizes={"k1": k1, "k2": k2})


def _progress(quiet: bool):
    if quiet:
        return None
    from tqdm.auto import tqdm

    return lambda **kw: tqdm(leave=False, **kw)


def out_root(out=None) -> Path:
    """The root results/, figures/ and paper/ go under: ``out``, or (None) the source
    checkout's root, located from the package (``accuracy.sweep.cli.repository_root``)."""
    if out is None:
        from .sweep.cli import repository_root

        return repository_root("accuracy reproduce (no --out)")
    return Path(out)


def run(out=None, *, full=False, seed=0, quiet=False, log=print) -> dict:
    """Run every step under ``out_root(out)``; returns {'tables': [...], 'figures': [...],
    'report': path, 'seconds': {...}}."""
    from . import provenance
    from .figures import figure1 as fig1, report, torus as fig2

    out = out_root(out)
    for sub in ("results", "figures", "paper"):     # a path it cannot write fails now, not after the work
        (out / sub).mkdir(parents=True, exist_ok=True)
    progress = _progress(quiet)
    seconds, tables = {}, []
    fig1_exp, torus_exp = experiment("figure1"), experiment("torus")
    mode = "full" if full else "quick"

    t = time.perf_counter()
    cfg1 = (fig1_exp.Figure1Config.full if full else fig1_exp.Figure1Config)(seed=seed)
    tables += list(fig1_exp.run(cfg1, out, progress).values())
    seconds["figure 1"] = time.perf_counter() - t
    log(f"figure 1: {seconds['figure 1']:.1f} s")

    t = time.perf_counter()
    cfg2 = (torus_exp.TorusConfig.full if full else torus_exp.TorusConfig)(seed=seed)
    tables += list(torus_exp.run(cfg2, out, progress).values())
    seconds["torus"] = time.perf_counter() - t
    log(f"torus: {seconds['torus']:.1f} s")

    t = time.perf_counter()
    tables.append(opcounts(out))
    seconds["opcount"] = time.perf_counter() - t

    t = time.perf_counter()
    figs = fig1.draw(out / "results", out / "figures") + fig2.draw(out / "results", out / "figures")
    seconds["figures"] = time.perf_counter() - t
    log(f"figures: {len(figs)} files, {seconds['figures']:.1f} s")

    steps = pd.DataFrame([dict(step=k, seconds=v, mode=mode) for k, v in seconds.items()])
    tables.append(provenance.write_table(steps, out / "results" / "reproduce_timing.parquet",
                                         experiment="reproduce", seed=seed, mode=mode,
                                         sizes={"steps": len(seconds)}))
    path = report.write(out, mode=mode)
    log(f"report: {path}")
    return {"tables": tables, "figures": figs, "report": path, "seconds": seconds}


def cmd_reproduce(args) -> int:
    t = time.perf_counter()
    res = run(args.out, full=args.full, seed=args.seed, quiet=args.quiet)
    print(f"accuracy reproduce ({'full' if args.full else 'quick'}): {len(res['tables'])} tables, "
          f"{len(res['figures'])} figures, report {res['report']}; {time.perf_counter() - t:.1f} s")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("reproduce", help="run every experiment of the paper; write figures and report",
                              description=__doc__.split("\n")[0])
    p.add_argument("--full", action="store_true", help="the paper-scale form (slower)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="the root under which results/, figures/ and paper/ go (default: the source "
                        "checkout's root, located from the package, not the working directory: the "
                        "committed report, regenerated in place)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=cmd_reproduce)
