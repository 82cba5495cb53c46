"""What every figure shares: a bare matplotlib Figure (no pyplot state) and its label."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure


def new(width=7.0, height=4.2, **kw) -> Figure:
    return Figure(figsize=(width, height), layout="constrained", **kw)


def stamp(fig: Figure, prov: dict, extra: str = "") -> None:
    """Footer: commit, seed and sizes from the table's provenance (plus ``extra``)."""
    commit = str(prov.get("git_commit", "unknown"))[:10]
    bits = [f"commit {commit}" + ("+" if prov.get("git_dirty") else ""), f"seed {prov.get('seed')}"]
    if extra:
        bits.insert(0, extra)
    # a figure-level label, so that constrained layout keeps it clear of the axes labels
    fig.supxlabel("; ".join(bits), x=0.995, ha="right", fontsize=6, color="0.4")


def save(fig: Figure, path: Path, pdf: bool = False) -> list:
    """Write PNG (and PDF); returns the paths written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = [path.with_suffix(".png")]
    fig.savefig(out[0], dpi=150)
    if pdf:
        out.append(path.with_suffix(".pdf"))
        fig.savefig(out[1], metadata={"CreationDate": None})
    return out
