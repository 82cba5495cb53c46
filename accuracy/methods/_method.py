"""What a registered method declares."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable


@dataclass(frozen=True)
class ErrorBound:
    """Declared rounding-error bound: max |I - truth| <= (a + b k**growth) u, per dtype.

    ``u`` is the format's unit roundoff; the bound holds for unit inputs with
    sin(theta) >= ``min_sin`` (near theta = pi the tangent's conditioning, about
    u / sin(theta), adds its own term, tested separately). ``coef[dtype] = (a, b)``
    covers both arithmetics (numpy per-operation rounding and jax-jit).
    """
    growth: float
    law: str
    coef: dict
    min_sin: float = 0.05
    reason: str = ""

    def __call__(self, dtype: str, k) -> float:
        from ..dtypes import resolve

        a, b = self.coef[dtype]
        return (a + b * float(k) ** self.growth) * resolve(dtype).unit_roundoff


@dataclass(frozen=True)
class Method:
    """A shading method: a kernel over the fields of a prepared scanline.

    ``kernel(*fields, steps, bk=..., fmt=...) -> (..., steps + 1)`` takes the fields
    named in ``inputs`` (see ``accuracy.shading.FIELDS``). ``exact`` names the closed
    form ``accuracy.truth`` evaluates for the method's exact real-number value, and
    ``exact_params(angles, ops)`` gives its parameters from the setup's exact values.
    """
    name: str
    kernel: Callable
    inputs: tuple
    source: str
    formula: str
    bound: ErrorBound
    exact: str                      # gouraud | phong | slerp | power | two_term | constant
    exact_params: Callable | None = None
    recurrence: bool = False
    uses_setup: bool = True
    interpolates: str = "cosine"    # "intensity" for Gouraud: specular is lerped after the power
    claimed_cost: dict = field(default_factory=dict)
    claim_source: str = ""
