"""The four studied floating-point formats and their constants.

A format is named by string everywhere in the public API ("float16", "bfloat16",
"float32", "float64"); this module maps the name to the numpy scalar type (bfloat16
from ml_dtypes), its precision p (significand bits, implicit bit included) and its unit
roundoff u = 2**-p (Higham, *Accuracy and Stability*, 2nd ed., sec. 2.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import ml_dtypes
import numpy as np


@dataclass(frozen=True)
class Format:
    name: str
    type: type          # numpy scalar type
    bits: int           # storage bits
    precision: int      # significand bits p, implicit bit included

    @property
    def unit_roundoff(self) -> float:
        """u = 2**-p: the largest relative error of one correctly rounded operation."""
        return 2.0 ** -self.precision

    @property
    def eps(self) -> float:
        """Machine epsilon 2**(1-p): the gap from 1 to the next float."""
        return 2.0 ** (1 - self.precision)

    @property
    def uint(self) -> type:
        return {16: np.uint16, 32: np.uint32, 64: np.uint64}[self.bits]

    @property
    def np_dtype(self) -> np.dtype:
        return np.dtype(self.type)


FORMATS: dict[str, Format] = {
    "float16": Format("float16", np.float16, 16, 11),
    "bfloat16": Format("bfloat16", ml_dtypes.bfloat16, 16, 8),
    "float32": Format("float32", np.float32, 32, 24),
    "float64": Format("float64", np.float64, 64, 53),
}
DTYPES = tuple(FORMATS)


def resolve(dtype) -> Format:
    """The Format for a name, a numpy dtype or a scalar type; ValueError naming the valid ones."""
    if isinstance(dtype, Format):
        return dtype
    name = dtype if isinstance(dtype, str) else getattr(np.dtype(dtype), "name", str(dtype))
    try:
        return FORMATS[name]
    except KeyError:
        raise ValueError(
            f"dtype: unknown format {dtype!r}; valid: {', '.join(DTYPES)}") from None
