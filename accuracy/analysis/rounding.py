"""The rounding model of the analysis: the constants of one format and backend.

Per operation z = x op y the analysis admits every computed value

    z^ = (x^ op y^)(1 + d) + h,   |d| <= u_eff,   |h| <= tiny where z could be subnormal

(``accuracy.analysis.ball`` explains the model and its sources). A ``Model`` holds u_eff,
tiny, the library functions' declared errors (``accuracy.libm``) and the type the balls'
centres are carried in; ``model(fmt, backend)`` makes one.
"""

from __future__ import annotations

import functools
import sys
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Model:
    """The rounding model of one format and backend (see the module docstring)."""
    u: float                   # u_eff: the largest relative error of one operation
    tiny: float                # the smallest normal: the largest error of an underflow
    dtype: str
    backend: str
    # attribution (``accuracy.analysis.attribution``): None, every operation's own error
    # counts (the bound); else ``only.counts(kind)`` says whether this one's does
    only: object = None
    # the centres' type (float64, or long double for the float64 format where it is wider)
    centre: object = np.float64
    # False: the balls are numpy arrays; True: jax arrays, traced into one compiled program
    # (``accuracy.analysis.compiled``)
    compiled: bool = False
    # whether the shared values (the norms, c, theta, Phong's N(t)) become signed symbols (``accuracy.analysis.
    # affine``): on in numpy's engine; off in the compiled one, whose programs would compile
    # three to four times longer (slerp float32: 3.6 -> 13.6 s), so its bound is the plain
    # balls' there (as sound, looser)
    affine: bool = True

    @property
    def xp(self):
        """The balls' array module: numpy, or jax.numpy for the compiled analysis."""
        if self.compiled:
            import jax.numpy as jnp

            return jnp
        return np

    # the centres' constants, read at every rounding (a frozen dataclass still has a
    # __dict__, where functools.cached_property keeps them)
    @functools.cached_property
    def uc(self) -> float:
        """The centres' unit roundoff."""
        return float(np.finfo(self.centre).eps) / 2

    @functools.cached_property
    def tiny_c(self):
        """The centres' smallest normal, and (``sub_c``) their subnormal spacing."""
        return np.finfo(self.centre).tiny

    @functools.cached_property
    def sub_c(self):
        """(numpy; the compiled analysis, where XLA may flush float64 subnormals to zero,
        takes float64's smallest normal instead)"""
        return np.finfo(self.centre).smallest_subnormal if not self.compiled else 2.0 ** -1022

    def libm(self, function: str) -> tuple[float, float]:
        """(declared ulps, absolute floor) of a library function, as measured (accuracy.libm)."""
        from .. import libm

        return (libm.declared_ulps(function, self.dtype, self.backend),
                libm.declared_abs_floor(function, self.dtype, self.backend))

    @functools.cached_property
    def quotient_slack(self) -> tuple:
        """(rho, rho_root): the relative error a division x / y may carry beyond its own one
        rounding, for a divisor of any kind and for one that is a square root.

        numpy: (0, 0), a division is one rounding. jax: XLA's algebraic simplifier rewrites
        x / broadcast(y) as x * broadcast(1 / y) (a reciprocal rounded, then the product:
        rho = u_eff) and x / sqrt(z), x / broadcast(sqrt(z)) as x * rsqrt(z), where the
        CPU's rsqrt is an estimate refined by Newton's iteration, within D_rsqrt ulps of
        1 / sqrt(z) (``accuracy.libm``: rho_root = max(u_eff, 2 u D_rsqrt) relative; the
        divisor's ball holds sqrt(z) unrounded, so the quotient by it, times (1 + rho_root),
        holds x * rsqrt(z) before the product's rounding). Which divisors XLA sees as
        broadcast depends on the program after its own rewrites (a product of two broadcasts
        becomes a broadcast product), so every division under jax takes rho, sound for the
        ones XLA leaves alone (tests/test_analysis_xla.py lists the rewrites each compiled
        pipeline has)."""
        if self.backend != "jax":
            return 0.0, 0.0
        from .. import dtypes, libm

        u_fmt = dtypes.resolve(self.dtype).unit_roundoff
        return self.u, max(self.u, 2 * u_fmt * libm.declared_ulps("rsqrt", self.dtype, "jax"))

    def quotient_error(self, root: bool = False) -> float:
        """A division's relative error: its own rounding and the slack of ``quotient_slack``
        (a root's divisor: ``root``), (1 + u)(1 + rho) - 1."""
        rho = self.quotient_slack[1 if root else 0]
        return self.u + rho * (1 + self.u)

    def libm_result_floor(self, function: str) -> float:
        """The absolute floor where the arguments are normal and only the result may be
        subnormal (``libm.declared_abs_floor_result``)."""
        from .. import libm

        return libm.declared_abs_floor_result(function, self.dtype, self.backend)


def model(fmt, backend: str) -> Model:
    u = fmt.unit_roundoff
    if fmt.precision < 53:
        # an operation carried out in a wider type w and rounded back to the format (XLA's
        # 16-bit arithmetic in float32, numpy's ratio n/k in float64) rounds twice:
        # (1 + u_w)(1 + u) - 1 = u + u_w (1 + u), with u_w = 2^-24 below float32's precision
        # (float16: u (1 + 2^-13 + 2^-24)) and 2^-53 for float32; exact in float64
        u_w = 2.0 ** -24 if fmt.precision < 24 else 2.0 ** -53
        u = u + u_w * (1 + u)
    tiny = float(np.finfo(fmt.np_dtype).tiny) if fmt.name != "bfloat16" else 2.0 ** -126
    return Model(u, tiny, fmt.name, backend, centre=centre_type(fmt.precision))


def centre_type(precision: int):
    """The centres' type for a format of ``precision`` bits: float64 for the narrower formats
    (u_c = 2^-53 is far below their u), long double for float64 where the platform's is wider
    (x86-64's 80-bit extended, aarch64 Linux's binary128), else float64."""
    if precision < 53:
        return np.float64
    return np.longdouble if np.finfo(np.longdouble).nmant > 52 else np.float64


def xp_of(*arrays):
    """The array module of a ball's parts: numpy, or jax.numpy where any of ``arrays`` is a
    jax array (a value traced into the compiled analysis, ``accuracy.analysis.compiled``).
    Constants stay numpy arrays in either case, so the analysis can still read them."""
    jax = sys.modules.get("jax")
    if jax is not None:
        for a in arrays:
            if isinstance(a, jax.Array):
                return jax.numpy
    return np

