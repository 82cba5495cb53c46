"""A declarative sweep grid and its deterministic cut into chunks.

A ``Block`` names its axes (an ordered mapping axis -> values) and which of them define
a chunk (``chunk_by``); the other axes are swept inside each chunk, so the work a chunk
shares (ground truth for one set of inputs, one compiled kernel) stays in one task. A
``Grid`` is a union of blocks. A chunk's id is a hash of the study name and of every
parameter it covers (its own values and the full inner axes), so the same grid always
gives the same ids, in any process, and a changed grid gives new ones.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field


def _canon(value):
    """Plain JSON-able form of a parameter value (tuples -> lists, numpy -> Python)."""
    if isinstance(value, (list, tuple)):
        return [_canon(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _canon(v) for k, v in value.items()}
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        return value.item()
    if isinstance(value, float):
        return float(repr(value)) if value == value else "nan"
    return value


def chunk_id(study: str, params: dict) -> str:
    """'<study>-<12 hex>': sha1 of the study name and the canonical JSON of ``params``."""
    text = json.dumps({"study": study, "params": _canon(params)}, sort_keys=True, separators=(",", ":"))
    return f"{study}-{hashlib.sha1(text.encode()).hexdigest()[:12]}"


@dataclass(frozen=True)
class Chunk:
    """One task: its stable id and the parameters its function receives."""
    id: str
    study: str
    params: dict

    def __hash__(self):
        return hash(self.id)


@dataclass(frozen=True)
class Block:
    """A product of axes; one chunk per combination of the ``chunk_by`` axes.

    ``fixed`` holds parameters common to every chunk of the block (a variant name, the
    number of scanlines); ``where(params) -> bool`` drops combinations.
    """
    name: str
    axes: dict
    chunk_by: tuple
    fixed: dict = field(default_factory=dict)
    where: object = None

    def chunks(self, study: str):
        for ax in self.chunk_by:
            if ax not in self.axes:
                raise ValueError(f"chunk_by: {ax!r} is not an axis of block {self.name!r}")
        inner = {a: list(v) for a, v in self.axes.items() if a not in self.chunk_by}
        for combo in itertools.product(*(self.axes[a] for a in self.chunk_by)):
            params = {"block": self.name, **self.fixed, **dict(zip(self.chunk_by, combo)), **inner}
            if self.where is not None and not self.where(params):
                continue
            params = _canon(params)
            yield Chunk(chunk_id(study, params), study, params)


@dataclass(frozen=True)
class Grid:
    """A study's whole sweep: the union of its blocks, in a fixed order."""
    study: str
    blocks: tuple

    def chunks(self) -> list:
        out, seen = [], set()
        for b in self.blocks:
            for c in b.chunks(self.study):
                if c.id in seen:
                    raise ValueError(f"grid: chunk {c.id} appears twice (same parameters)")
                seen.add(c.id)
                out.append(c)
        return out

    def size(self) -> int:
        return len(self.chunks())
