"""Ground truth, cached on disk by its inputs: a sweep never recomputes truth it has.

The key is a sha1 of the inputs *as rounded to the studied format* (what truth sees),
of every argument that changes the exact value (the method or ideal curve, setup,
dtype, working precision, k, eps, fallback, normalization), of the branch the method
took where eps > 0 (below) and of the code that computes it,
``accuracy.provenance.code_hash()`` (the shared value sources: methods, setups, truth,
truth_fast, ...): an entry computed by other code is never found, and is computed
again (its old file stays until ``truth/`` is removed).

The key has no machine part (``provenance.machine_key``): truth is exact on the rounded
inputs, the same on every machine, with one computed input. With eps > 0 a method
falls back where its *computed* theta < eps, and truth follows that branch
(``accuracy.truth.shade(..., backend= | fell_back=)``); the computed theta depends on
the backend and, through it, on the machine. So the key holds the branch itself: the
name of the ``backend`` given (or '-' for a ``fell_back`` mask) and a hash of the mask
(``accuracy.shading.fallback_taken`` on that backend, or the ``fell_back`` given), which
is also what truth is then evaluated with. Values are stored as
``.npy`` under ``<out>/truth/<2 hex>/<key>.npy``, written atomically (temporary file
and ``os.replace``), so a killed sweep leaves whole entries or none, and concurrent
workers computing the same entry both write the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .. import truth as truth_mod
from ..dtypes import resolve as resolve_dtype
from ..inputs import check_specular
from .store import TMP_PREFIX


def key(kind: str, arrays, dtype: str, *, code: str, **params) -> str:
    """sha1 over the kind, the code hash, the arguments and the inputs rounded to ``dtype``."""
    fmt = resolve_dtype(dtype)
    h = hashlib.sha1()
    h.update(json.dumps({"kind": kind, "dtype": fmt.name, "code": code, **params}, sort_keys=True,
                        default=str).encode())
    for a in arrays:
        if a is None:
            h.update(b"none")
            continue
        r = np.ascontiguousarray(np.asarray(a, np.float64).astype(fmt.np_dtype))
        h.update(str(r.shape).encode())
        h.update(r.tobytes())
    return h.hexdigest()


class TruthCache:
    """``shade`` and ``ideal`` as in ``accuracy.truth``, remembered by input.

    ``root=None`` keeps entries in memory only. ``hits`` and ``misses`` count lookups.
    ``code``: the code hash the keys carry (default ``accuracy.provenance.code_hash()``;
    the runner passes the one it computed, so every worker keys alike).
    """

    def __init__(self, root=None, code: str | None = None):
        self.root = None if root is None else Path(root)
        if code is None:
            from ..provenance import code_hash

            code = code_hash()
        self.code = code
        self._mem: dict = {}
        self.hits = 0
        self.misses = 0

    def _path(self, k: str) -> Path:
        return self.root / k[:2] / f"{k}.npy"

    def _load(self, k):
        if k in self._mem:
            return self._mem[k]
        if self.root is not None:
            p = self._path(k)
            if p.exists():
                try:
                    v = np.load(p, allow_pickle=False)
                except (OSError, ValueError):   # a torn file cannot exist, but be safe
                    return None
                self._mem[k] = v
                return v
        return None

    def _store(self, k, value):
        self._mem[k] = value
        if self.root is None:
            return
        p = self._path(k)
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=TMP_PREFIX, suffix=".npy", dir=p.parent)
        try:
            with os.fdopen(fd, "wb") as f:
                np.save(f, value, allow_pickle=False)
            os.replace(tmp, p)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    def get(self, k, compute):
        v = self._load(k)
        if v is not None:
            self.hits += 1
            return v
        self.misses += 1
        v = np.asarray(compute())
        self._store(k, v)
        return v

    def shade(self, method, na, nb, light, k, *, dtype, setup="acos", eps=0.0, fallback="constant",
              normalize=True, prec=None, backend=None, fell_back=None, view=None, shininess=None):
        """``accuracy.truth.shade`` (diffuse; with ``view`` and ``shininess``, the Blinn term),
        cached. With ``eps > 0``, ``backend`` (the one the method ran on) or ``fell_back`` (its
        mask) says which branch it took, as in ``accuracy.truth.shade``; the key holds that
        branch (see the module docstring). A diffuse call's key is what it was before the
        specular term came in (the view and exponent enter only when given)."""
        prec = truth_mod.default_precision(resolve_dtype(dtype)) if prec is None else int(prec)
        eps = float(eps)
        branch = "-"
        if eps > 0:
            if fell_back is None:
                if backend is None:
                    raise ValueError("backend: with eps > 0 the method falls back where its computed theta < "
                                     "eps, which depends on the arithmetic; pass the backend it ran on "
                                     "(or fell_back=)")
                from .. import shading

                fell_back = shading.fallback_taken(method, na, nb, light, int(k), dtype=dtype, backend=backend,
                                                   setup=setup, eps=eps, fallback=fallback, normalize=normalize)
            mask = np.ascontiguousarray(np.asarray(fell_back, bool))
            branch = {"backend": backend if backend is not None else "-", "shape": list(mask.shape),
                      "fell_back": hashlib.sha1(np.packbits(mask, axis=None).tobytes()).hexdigest()}
        shininess = check_specular(view, shininess)        # both or neither, a finite exponent > 0
        spec = {} if shininess is None else {"shininess": shininess}
        kk = key("shade", (na, nb, light) + (() if view is None else (view,)), dtype, code=self.code,
                 method=method, setup=setup, k=int(k), eps=eps, fallback=fallback if eps > 0 else "-",
                 normalize=bool(normalize), prec=prec, branch=branch, **spec)
        return self.get(kk, lambda: truth_mod.shade(method, na, nb, light, int(k), dtype=dtype, setup=setup,
                                                    eps=eps, fallback=fallback, normalize=normalize,
                                                    prec=prec, fell_back=fell_back, view=view,
                                                    shininess=shininess))

    def ideal(self, curve, na, nb, light, k, *, dtype, prec=None):
        """``accuracy.truth.ideal`` on inputs rounded to ``dtype``, cached."""
        prec = truth_mod.default_precision(resolve_dtype(dtype)) if prec is None else int(prec)
        kk = key("ideal", (na, nb, light), dtype, code=self.code, curve=curve, k=int(k), prec=prec)
        return self.get(kk, lambda: truth_mod.ideal(curve, na, nb, light, int(k), dtype=dtype, prec=prec))
