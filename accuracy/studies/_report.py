"""Shared pieces of the study reports: fits, markdown tables, figure files.

Reports read results tables only; nothing here computes ground truth.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .. import provenance


def fit_exponent(k, err_by_scanline, *, reps: int = 500, seed: int = 0, floor: float = 0.0):
    """Growth exponent g of max-over-scanlines error ~ C k^g, with a 95% bootstrap CI.

    ``err_by_scanline`` is (len(k), S): the error of each scanline at each k. The fit is
    least squares of log2(max_s err) on log2 k; the interval resamples scanlines with
    replacement (the same draw at every k) ``reps`` times. Points at or below ``floor``
    (error at the level of a few roundings, where no growth can show) are left out.
    Returns (g, lo, hi, points used).
    """
    k = np.asarray(k, np.float64)
    e = np.asarray(err_by_scanline, np.float64)
    good = np.isfinite(e).all(axis=1) & (e.max(axis=1) > floor) & (e.max(axis=1) > 0)
    if good.sum() < 2:
        return (math.nan, math.nan, math.nan, int(good.sum()))
    x = np.log2(k[good])
    e = e[good]

    def slope(m):
        y = np.log2(m)
        return np.polyfit(x, y, 1)[0]

    g = slope(e.max(axis=1))
    rng = np.random.default_rng(seed)
    s = e.shape[1]
    boots = [slope(e[:, rng.integers(0, s, s)].max(axis=1)) for _ in range(reps)]
    lo, hi = np.percentile(boots, [2.5, 97.5])
    return (float(g), float(lo), float(hi), int(good.sum()))


def fmt_num(v) -> str:
    if isinstance(v, str):
        return v
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    v = float(v)
    if math.isinf(v):
        return "inf"
    if v == 0:
        return "0"
    if 1e-3 <= abs(v) < 1e4:
        return f"{v:.3g}"
    return f"{v:.2e}"


def markdown(df: pd.DataFrame, columns=None) -> str:
    cols = list(columns or df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(fmt_num(r[c]) for c in cols) + " |")
    return "\n".join(lines)


def write_csv_and_parquet(df: pd.DataFrame, results_dir, name: str, **prov) -> list:
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    p = provenance.write_table(df, results_dir / f"{name}.parquet", **prov)
    c = results_dir / f"{name}.csv"
    df.to_csv(c, index=False)
    return [p, c]


def figure(figures_dir, name: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    Path(figures_dir).mkdir(parents=True, exist_ok=True)
    return plt, Path(figures_dir) / f"{name}.png"


def save(plt, fig, path, note: str):
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.text(0.01, 0.005, note, fontsize=6, color="0.4", ha="left", va="bottom")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def provenance_line(table: pd.DataFrame) -> str:
    commits = sorted(set(table["git_commit"].astype(str))) if "git_commit" in table else ["?"]
    prec = sorted(set(table["truth_prec"].astype(int))) if "truth_prec" in table else []
    return (f"git {', '.join(c[:10] for c in commits)}; truth: mpmath at {', '.join(map(str, prec))} bits; "
            f"{len(table)} rows")
