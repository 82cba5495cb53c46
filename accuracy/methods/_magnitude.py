"""Closed-form error propagation for the per-scanline constants of the fast-Phong methods.

``Mag(v, e)`` stands for one quantity of the kernel's code: v bounds the magnitude of its
exact value, e the distance of the computed value from it, both as functions of the
scanline's angle theta only (arrays over theta), so the bound they build is a-priori (no
inputs but theta and k). Each function below is one operation of the code under the
model of ``_bound`` (one rounding of relative u, plus the smallest normal tau where the
result may underflow; sqrt within its declared ulps):

    add   |x^ + y^ - (x + y)| <= ex + ey,   rounded: + u (vx + vy + ex + ey) + tau
    mul   |x^ y^ - x y| <= ex vy + ey vx + ex ey,   rounded: + u (vx + ex)(vy + ey) + tau
    div   y with |y| >= lo > ey: |x^/y^ - x/y| <= (ex + vx ey / lo) / (lo - ey),
          rounded: + u (vx + ex) / (lo - ey) + tau
    sqrt  x with x >= lo >= 0: |sqrt x^ - sqrt x| <= ex / (sqrt(max(lo - ex, 0)) + sqrt lo),
          rounded: + 2 u D_sqrt sqrt(vx + ex)

(Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., sec. 2.2 and 3.1:
first-order terms kept with their products, so nothing is neglected). A multiplication by
an exact power of two (0.5, 2.0, 4.0) is exact barring underflow; by another constant
(3.0, 0.75) it rounds.
"""

from __future__ import annotations

import numpy as np


class Mag:
    __slots__ = ("v", "e")

    def __init__(self, v, e=0.0):
        self.v = np.asarray(v, np.float64)
        self.e = np.asarray(e, np.float64)


def add(c, x: Mag, y: Mag, sign=1.0) -> Mag:
    """x + y (sign -1: x - y), rounded once."""
    v = x.v + y.v
    return Mag(v, x.e + y.e + c.u * (v + x.e + y.e) + c.tau)


def mul(c, x: Mag, y: Mag) -> Mag:
    e = x.e * y.v + y.e * x.v + x.e * y.e
    return Mag(x.v * y.v, e + c.u * (x.v + x.e) * (y.v + y.e) + c.tau)


def scale(c, s: float, x: Mag) -> Mag:
    """s x for a constant s of the code: exact for a power of two, else rounded once."""
    s = float(s)
    pow2 = s != 0 and np.log2(abs(s)).is_integer()
    v, e = abs(s) * x.v, abs(s) * x.e
    return Mag(v, e + (c.tau if pow2 else c.u * (v + e) + c.tau))


def div(c, x: Mag, y: Mag, lo, root=False) -> Mag:
    """x / y, lo a lower bound of |y|'s exact value; infinite where lo <= y's error.
    ``root``: y is a square root (under jax the division is a product with rsqrt)."""
    lo = np.asarray(lo, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        gap = np.where(lo > y.e, lo - y.e, np.nan)
        v = np.where(lo > 0, x.v / lo, np.inf)
        e = (x.e + x.v * y.e / np.where(lo > 0, lo, np.nan)) / gap + c.quotient(root) * (x.v + x.e) / gap + c.tau
    return Mag(v, np.where(np.isnan(e), np.inf, e))


def sqrt(c, x: Mag, lo) -> Mag:
    """sqrt(x), lo >= 0 a lower bound of x's exact value (the exact x itself is >= 0)."""
    lo = np.maximum(np.asarray(lo, np.float64), 0.0)
    d = np.sqrt(np.maximum(lo - x.e, 0.0)) + np.sqrt(lo)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(d > 0, x.e / np.where(d > 0, d, 1.0), np.sqrt(x.e))
    return Mag(np.sqrt(x.v), e + 2 * c.u * c.D["sqrt"] * np.sqrt(x.v + x.e) + c.F["sqrt"])


def forward_differences(c, n, i0: Mag, d1: Mag, d2: Mag, d_max, i_max) -> dict:
    """I(n) = I0 + sum_{j<n} D_j, D_j = D_(j-1) + D2 (D_0 = D1), every addition rounded,
    against the exact I0* + n D1* + n (n - 1)/2 D2*; d_max, i_max bound |D_j*|, |I_j*|:

        E_D = (e_D1 + n e_D2 + n u d_max + n tau) / (1 - n u)        any D_j, j < n
        E_I = (e_I0 + n E_D + n u i_max + n tau) / (1 - n u)
    split into the start, the rounded constants (n e_D1 + n^2 e_D2) and the per-step
    roundings (the rest); infinite where n u >= 1.
    """
    n = np.asarray(n, np.float64)
    u, tau = c.u, c.tau
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(n * u < 1, 1 - n * u, np.nan)
        e_d = (d1.e + n * d2.e + n * u * d_max + n * tau) / q
        e_i = (i0.e + n * e_d + n * u * i_max + n * tau) / q
    e_i = np.where(np.isnan(e_i), np.inf, e_i)
    consts = n * (d1.e + n * d2.e)
    return dict(start=i0.e + 0 * n, constants=np.minimum(consts, e_i),
                per_step=np.maximum(e_i - i0.e - np.minimum(consts, e_i), 0.0))
