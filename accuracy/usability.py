"""``shade``'s usability warning: a call past its method's usable range says so, once.

A method is past its usable range on a scanline where its closed-form error bound
(``Method.bound``, paper/bounds.md) passes ``methods._bound.LIMIT`` (0.05, about 13 grey
levels of an 8-bit display): chebyshev in bfloat16 at k = 64 returned |I| = 1.66
silently (issue 10). The closed forms cover the acos and atan2 setups without a
fallback; other calls are not checked.

The check is cheap on the common path: the cosines where the bound is within the limit
are found once per (method, format, arithmetic, k) on a dense theta grid
(``usable_cosines``); per call a scanline is a suspect only where cos(theta) lies
outside them (in float32, with a margin), then where its float64 cosine is too, and
only those have their bound evaluated, at the exact angle of their rounded normals
(``samples.rounded_theta``). On the jax backend the compiled
program marks the suspects itself (``checked``, with ``prefilter``'s wider range), and
only those rows are looked at here.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np

from . import inputs, methods, samples
from .dtypes import resolve as resolve_dtype

MARGIN = 1e-5     # cos(theta) computed in float32 from the rounded normals is within 1e-6
EXACT_MARGIN = 1e-12     # and in float64, within 1e-15 (``_cosine``)


class UnusableWarning(UserWarning):
    """A call whose a-priori error bound passes ``methods._bound.LIMIT`` (0.05)."""


_WARNED: set = set()


@functools.lru_cache(maxsize=512)
def usable_cosines(method, dtype, backend, setup, k):
    """(c_lo, c_hi): the closed form is within the limit wherever cos(theta) is in it (the
    run of a dense theta grid around the bound's minimum, less one grid step at each
    end; 1.0 where the run reaches theta = 1e-12, where every bound has its theta -> 0
    value); None where it passes the limit at every angle."""
    from .methods import _bound

    tiny = np.geomspace(1e-12, 0.05, 400)
    theta = np.unique(np.concatenate([tiny, np.linspace(0.05, np.pi - 0.05, 800), np.pi - tiny]))
    b = methods.resolve(method).bound(dtype, k, theta, backend=backend, setup=setup)
    ok = b <= _bound.LIMIT
    if not ok.any():
        return None
    j = int(np.argmin(b))
    lo, hi = j, j
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(theta) - 1 and ok[hi + 1]:
        hi += 1
    c_hi = 1.0 if lo == 0 else float(np.cos(theta[min(lo + 1, j)]))
    c_lo = -1.0 if hi == len(theta) - 1 else float(np.cos(theta[max(hi - 1, j)]))
    return c_lo, c_hi


def _checked(method, fmt, backend, setup, eps, kmax) -> bool:
    from .methods import _bound

    return setup in _bound.SETUPS and eps == 0 and (method, fmt.name, backend, kmax) not in _WARNED


def prefilter(method, fmt, backend, setup, eps, kmax) -> tuple[float, float]:
    """(lo, hi) for the compiled program: a scanline whose cos(theta) is not within
    [lo, hi] (NaN included) is a suspect. Twice ``MARGIN`` inside ``usable_cosines``, so
    the compiled program's suspects include every scanline ``warn_if_unusable`` would
    look at (the two cosines agree within 1e-6); (-inf, inf) where the call is not
    checked, (inf, inf) where every scanline is a suspect."""
    if not _checked(method, fmt, backend, setup, eps, kmax):
        return -np.inf, np.inf
    usable = usable_cosines(method, fmt.name, backend, setup, kmax)
    if usable is None:
        return np.inf, np.inf
    return usable[0] + 2 * MARGIN, (usable[1] - 2 * MARGIN if usable[1] < 1.0 else np.inf)


def _cosine(na, nb, wide) -> np.ndarray:
    """cos(theta) of rows of (na, nb) in the format ``wide`` (float32 or float64), each
    vector first scaled by a power of two to a largest component in [0.5, 1)
    (``inputs.scale_pow2``, as the compiled program's ``checked._cosine``), so that no
    square or product of squared norms under- or overflows. Columns: numpy's reduction over
    an axis of 3 is slow."""
    a, b = inputs.scale_pow2(na, wide), inputs.scale_pow2(nb, wide)
    a0, a1, a2, b0, b1, b2 = a[:, 0], a[:, 1], a[:, 2], b[:, 0], b[:, 1], b[:, 2]
    with np.errstate(all="ignore"):
        return (a0 * b0 + a1 * b1 + a2 * b2) / np.sqrt((a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2))


def _inside(c, usable, margin) -> np.ndarray:
    """Whether the cosines ``c`` lie inside ``usable`` by ``margin`` (NaN never does)."""
    inside = c >= usable[0] + margin
    if usable[1] < 1.0:          # 1.0: within the limit down to theta -> 0
        inside &= c <= usable[1] - margin
    return inside


def warn_if_unusable(method, batch, fmt, backend, setup, eps, rows=None, stacklevel=4):
    """Warn, once per (method, format, arithmetic, k), where the method's closed-form bound
    passes the limit on some scanline of the call (see the module docstring). ``rows``:
    the only scanlines that may be suspects (the compiled program's; None: all)."""
    from .methods import _bound

    m = methods.resolve(method)
    if batch.size == 0 or (rows is not None and len(rows) == 0):   # no scanline, or no suspect
        return
    kk = np.broadcast_to(np.asarray(batch.k), (batch.size,))
    kmax = int(batch.k) if np.ndim(batch.k) == 0 else int(kk.max())
    if not _checked(m.name, fmt, backend, setup, eps, kmax):
        return
    usable = usable_cosines(m.name, fmt.name, backend, setup, kmax)
    rows = np.arange(batch.size) if rows is None else np.asarray(rows)
    if usable is None:
        suspect = np.ones(rows.size, bool)
    else:
        # cos(theta) in float32 first, with a margin for its rounding (NaN a suspect); then
        # the suspects' in float64, within 1e-15 of the exact one: most are inside the usable
        # range after all (a margin of 1e-5 in float32 is theta within 0.006 of pi), and
        # clearing them here costs a few operations, not the closed form's
        wide = resolve_dtype("float64" if fmt.name == "float64" else "float32")
        suspect = ~_inside(_cosine(batch.na[rows], batch.nb[rows], wide), usable, MARGIN)
        if not suspect.any():
            return
        ids = rows[suspect]
        suspect[suspect] = ~_inside(_cosine(batch.na[ids], batch.nb[ids], resolve_dtype("float64")),
                                    usable, EXACT_MARGIN)
        if not suspect.any():
            return
    idx = rows[suspect]
    theta = samples.rounded_theta(batch.na[idx], batch.nb[idx], fmt.name)
    bound = m.bound(fmt.name, kk[idx], theta, backend=backend, setup=setup)
    if not (bound > _bound.LIMIT).any():
        return
    j = int(np.argmax(bound))
    i, k = int(idx[j]), int(kk[idx[j]])
    key = (m.name, fmt.name, backend, k)
    if key in _WARNED:
        return
    _WARNED.add(key)
    warnings.warn(f"{m.name} in {fmt.name} ({backend}) at k = {k}: its error bound reaches "
                  f"{bound[j]:.3g} (> {_bound.LIMIT}, about 13 grey levels) at "
                  f"{inputs.where_in_batch(i, batch.shape)} (theta = {theta[j]:.3g}); "
                  f"the method is past its usable range (k_max = {m.bound.k_max(fmt.name)} at theta = 1)",
                  UnusableWarning, stacklevel=stacklevel)
