"""The norms a recurrence's deviation is carried in (``accuracy.analysis.recur``).

For a step matrix J and its rounding part R (entrywise bounds, per scanline), ``_Norm``
holds the rigorous constants of the norm ||S .||_2 for one invertible S: the growth
||S J S^-1|| + || |S| R |S^-1| ||, the row norms of |S^-1| and the bound
cond(S) (G^n - 1)/(G - 1) it predicts after n steps; ``_candidates`` gives the S to
choose from (the identity, and the eigen or real Schur bases of J sheared by t). Every
norm and inverse is bounded from its float64 evaluation (2x2 closed forms, relative
margins far above float64's roundings). The derivation is ``recur``'s docstring.
"""

from __future__ import annotations

import numpy as np

from .rounding import xp_of

U64 = 2.0 ** -53
MARGIN = 1.0 + 2.0 ** -36      # a float64 expression of a few dozen roundings, rounded up


def _up(x):
    """A bound (>= 0) rounded up; NaN (inf * 0) is no bound: inf. The sum of values >= 0 is
    NaN exactly where one of them is: one pass finds whether any is."""
    x = xp_of(x).asarray(x, np.float64) * MARGIN
    return _sanitize(x)


def _usable(x, ok):
    return x if ok is True else xp_of(x, ok).where(ok, x, np.inf)


def _norm2(a, b, c, d):
    """Spectral norm of [[a, b], [c, d]] (elementwise arrays), closed form, rounded up."""
    xp = xp_of(a, b, c, d)
    return _up(0.5 * (xp.hypot(a + d, c - b) + xp.hypot(a - d, b + c)))


def _mat(a):
    """(2, 2, ...) from nested lists of arrays."""
    xp = xp_of(*a[0], *a[1])
    return xp.stack([xp.stack(a[0]), xp.stack(a[1])])


def _mm(x, y):
    """Elementwise 2x2 matrix products over trailing axes: (2, 2, ...) @ (2, 2, ...)."""
    xp = xp_of(x, y)
    return xp.einsum("ij...,jk...->ik...", x, y)


def _sanitize(x):
    """NaN -> inf in an array of values >= 0 (one summing pass where there is none)."""
    xp = xp_of(x)
    x = xp.asarray(x, np.float64)
    if xp is not np:
        from .radii import _up_traced

        return _up_traced(xp, x)
    if xp.isnan(x.sum()):
        return xp.where(xp.isnan(x), np.inf, x)
    return x


class _Norm:
    """One S per element: the rigorous constants of the norm ||S .||_2 for a step J, R."""

    def __init__(self, S, J, Rr, Re):
        self.xp = xp = xp_of(S, J, Rr, Re)
        s11, s12, s21, s22 = S[0, 0], S[0, 1], S[1, 0], S[1, 1]
        det = s11 * s22 - s12 * s21
        q = (xp.abs(s11 * s22) + xp.abs(s12 * s21)) / xp.abs(det)
        # the float64 inverse's relative error, entrywise: the determinant's and a division
        eta = 4 * U64 * (q + 1) * 1.01
        with np.errstate(all="ignore"):
            inv = xp.stack([xp.stack([s22, -s12]), xp.stack([-s21, s11])]) / det
        ok = xp.isfinite(inv).all(axis=(0, 1)) & (eta < 1e-6)
        inv = xp.where(ok, inv, 0.0)
        eta = xp.where(ok, eta, np.inf)
        self.S, self.absS = S, xp.abs(S)
        self.inv_up = _up(xp.abs(inv) * (1 + eta))         # >= |S^-1| entrywise
        self.inv, self.eta = inv, eta
        # ||S J S^-1||: the float64 product, plus its rounding and the inverse's error
        M = _mm(_mm(S, J), inv)
        err = _up((eta + 6 * U64) * _mm(_mm(self.absS, xp.abs(J)), xp.abs(inv)))
        normM = _norm2(M[0, 0], M[0, 1], M[1, 0], M[1, 1]) + _up(xp.sqrt((err * err).sum(axis=(0, 1))))

        def growth(R):
            A = _up(_mm(_mm(self.absS, R), self.inv_up))
            return _up(normM + _norm2(A[0, 0], A[0, 1], A[1, 0], A[1, 1]))

        self.gr, self.ge = growth(Rr), growth(Re)
        self.gj = normM                     # ||S J S^-1||, rounded up: the recursion's growth
        self.rows = _up(xp.hypot(self.inv_up[:, 0], self.inv_up[:, 1]))   # ||row_i |S^-1| ||, (2, ...)
        self.ok = ok & xp.isfinite(self.gr) & xp.isfinite(self.ge)

    def of(self, v1, v2):
        """|| |S| v ||_2 for v >= 0 componentwise (a bound on ||S delta|| for |delta| <= v)."""
        xp = xp_of(self.absS, v1, v2)
        a = self.absS
        return _up(xp.hypot(a[0, 0] * v1 + a[0, 1] * v2, a[1, 0] * v1 + a[1, 1] * v2))

    def row_norm(self, l1, l2):
        """A bound on ||(l1, l2) S^-1||_2 (exact inverse) for a row of centres l."""
        xp = xp_of(self.inv, l1, l2)
        inv = self.inv
        a = l1 * inv[0, 0] + l2 * inv[1, 0]
        b = l1 * inv[0, 1] + l2 * inv[1, 1]
        aa = xp.abs(l1) * xp.abs(inv[0, 0]) + xp.abs(l2) * xp.abs(inv[1, 0])
        bb = xp.abs(l1) * xp.abs(inv[0, 1]) + xp.abs(l2) * xp.abs(inv[1, 1])
        return _up(xp.hypot(a, b) + (self.eta + 4 * U64) * xp.hypot(aa, bb))

    def predicted(self, steps):
        """cond(S) (G^n - 1)/(G - 1): the factor on a per-step local error after n steps."""
        xp = self.xp
        with np.errstate(all="ignore"):
            cond = xp.hypot(self.rows[0], self.rows[1]) * _norm2(*(self.absS[i, j] for i in (0, 1) for j in (0, 1)))
            g = self.gr
            lg = steps * xp.log(xp.maximum(g, 1e-300))
            total = xp.where(xp.abs(g - 1) < 1e-12, float(steps),
                             xp.expm1(xp.minimum(lg, 700.0)) / (g - 1))
            out = cond * total
        return xp.where(self.ok & xp.isfinite(out), out, np.inf)


def _candidates(J):
    """Candidate S (each (2, 2, ...)): the identity, and T_t^-1 for T_t = [x, t y].

    Complex eigenvalues alpha +- i beta: x, y the unit directions of Re v and Im v for an
    eigenvector v, t from |Im v| / |Re v| (the rotation form) down and up by factors of 4;
    real ones (a Jordan block at phi = 0 in float64): x a unit eigenvector, y its normal
    (the real Schur basis: T_t^-1 J T_t = [[l1, g t], [0, l2]], a shear of size g t)."""
    j11, j12, j21, j22 = J[0, 0], J[0, 1], J[1, 0], J[1, 1]
    xp = xp_of(J)
    one, zero = xp.ones_like(j11), xp.zeros_like(j11)
    out = [_mat([[one, zero], [zero, one]])]
    with np.errstate(all="ignore"):
        alpha = 0.5 * (j11 + j22)
        disc = 0.25 * (j11 - j22) ** 2 + j12 * j21
        finite = xp.isfinite(disc) & xp.isfinite(alpha)
        complex_ = finite & (disc < 0)
        beta = xp.sqrt(xp.where(complex_, -disc, 0.0))
        # complex: an eigenvector for alpha + i beta, (j12, alpha - j11 + i beta) or
        # (alpha - j22 + i beta, j21); real: one for l1 = alpha + sign(alpha) sqrt(disc)
        l1 = alpha + xp.where(alpha >= 0, 1.0, -1.0) * xp.sqrt(xp.where(complex_ | ~finite, 0.0, disc))
        first = xp.abs(j12) >= xp.abs(j21)
        xr = xp.where(first, j12, xp.where(complex_, alpha, l1) - j22)
        xi = xp.where(first, xp.where(complex_, alpha, l1) - j11, j21)
        nx = xp.hypot(xr, xi)
        real_ok = finite & ~complex_
        xr = xp.where(real_ok & ~(nx > 0), 1.0, xr)
        xi = xp.where(real_ok & ~(nx > 0), 0.0, xi)
        nx = xp.hypot(xr, xi)
        yr = xp.where(complex_, xp.where(first, 0.0, beta), -xi / nx)
        yi = xp.where(complex_, xp.where(first, beta, 0.0), xr / nx)
        ny = xp.hypot(yr, yi)
        good = finite & (nx > 0) & (ny > 0) & xp.isfinite(nx) & xp.isfinite(ny)
        xr, xi = xp.where(good, xr / nx, 1.0), xp.where(good, xi / nx, 0.0)
        yr, yi = xp.where(good, yr / ny, 0.0), xp.where(good, yi / ny, 1.0)
        rho = xp.where(good & complex_, ny / nx, 1.0)
        for j in range(-40, 41, 2):
            t = xp.clip(rho * 2.0 ** j, 2.0 ** -60, 2.0 ** 60)
            T = _mat([[xr, t * yr], [xi, t * yi]])
            det = T[0, 0] * T[1, 1] - T[0, 1] * T[1, 0]
            S = xp.stack([xp.stack([T[1, 1], -T[0, 1]]), xp.stack([-T[1, 0], T[0, 0]])]) / det
            S = xp.where(good & xp.isfinite(S).all(axis=(0, 1)), S, out[0])
            out.append(S)
    return out
