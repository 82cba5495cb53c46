"""The point-light methods: an explicit registry of how each pixel's light direction is handled.

Each entry names its source, its formula, which normal methods it combines with
(``needs``: "normal" - any method interpolating normals; "great-circle" - a slerp-family
method, whose kernel gives Re Z_n, Im Z_n), what its exact model is, and how its model
error scales with the span's length over the light's distance, lambda = |Xb - Xa| / r
(``model_order``: the model error against exact per-pixel shading is O(lambda^p); None
where the model is exact, or where it follows no power law of lambda: ``power_law`` False,
``law`` saying why - kuijk-blake, whose error is bounded by slerp-L's plus a step of its
cosine table, ``accuracy.analysis.point_light.model_error``, and the step does not shrink
with lambda). The per-pixel cost is measured from the jaxpr
(``accuracy.point_light.cost.per_pixel``), the truth is the kernel itself on mpmath
(``accuracy.point_light.truth.model``) beside exact per-pixel shading
(``accuracy.point_light.truth.exact``). Derivations: paper/math.md sec. 6.3.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..methods import resolve as resolve_normal
from . import kernels


@dataclass(frozen=True)
class LightMethod:
    name: str
    kernel: Callable
    source: str
    formula: str
    needs: str                  # "normal" | "great-circle"
    model: str                  # the exact model, in words
    model_order: float | None   # model error O(lambda^p) against exact per-pixel; None: exact or no power law
    param: str = ""             # a family's parameter (name:N), in words
    power_law: bool = True      # False: the model error is no power of lambda (``law`` says why)
    law: str = ""               # why not, where power_law is False
    # how the specular term's half vector H = (L + V) / |L + V| is formed (``kernels.specular``):
    # "per-pixel" normalized at every pixel; "incremental" (N.L + N.V) / sqrt(2 + 2 L.V) by the
    # method's own forward differences; "ends" interpolated as the method interpolates L
    half: str = "ends"
    # 1/|P - X| by one Newton step from the previous pixel's value (``kernels.newton_rsqrt``)
    # instead of a square root: such a method is refused where |P - X|^2 grows too fast
    # between neighbouring pixels for the step to stay positive (``kernels.newton_ratio``)
    newton: bool = False


LIGHT_METHODS: dict[str, LightMethod] = {
    "per-pixel": LightMethod(
        "per-pixel", kernels.per_pixel,
        source="what a GPU does per fragment (Phong 1975 with a local light; e.g. the OpenGL "
               "fixed-function lighting equations)",
        formula="X = Xa + t (Xb - Xa), L = (P - X) / |P - X|, I = N(n) . L",
        needs="normal", model="the normal method's N(n) and the exact L(t(n))", model_order=None,
        half="per-pixel"),
    "incremental": LightMethod(
        "incremental", kernels.incremental,
        source="derived here from Hast et al. 2003, eq. (24): N(n) = Re Z_n Na + Im Z_n Nt",
        formula="I(n) = [Re Z_n (a0 + n da) + Im Z_n (b0 + n db)] / sqrt(Q(n)), Q quadratic in n "
                "by forward differences",
        needs="great-circle", model="exactly per-pixel's (the same N(n), the exact L)", model_order=None,
        half="incremental"),
    "incremental-newton": LightMethod(
        "incremental-newton", kernels.incremental_newton,
        source="derived here: incremental, 1/sqrt(Q) by one Newton step seeded with the previous pixel's",
        formula="y(n) = y(n-1) (3 - Q(n) y(n-1)^2) / 2, I(n) = [Re Z_n A(n) + Im Z_n B(n)] y(n)",
        needs="great-circle", model="the Newton iteration in exact arithmetic: error ~ (3/2) (lambda / k)^2",
        model_order=2.0, half="incremental", newton=True),
    "lerp-L": LightMethod(
        "lerp-L", kernels.lerp_l,
        source="interpolate the light vector like Phong's normal (Phong 1975; Bishop & Weimer 1986 "
               "for the vector at a finite distance)",
        formula="L(n) = nlerp(L(0), L(1), s), I = N(n) . L(n)",
        needs="normal", model="nlerp of the exact end directions", model_order=2.0),
    "slerp-L": LightMethod(
        "slerp-L", kernels.slerp_l,
        source="Hast et al. 2003 applied to L: the same interpolation problem as the normal's",
        formula="L(n) by the normal method on (L(0), L(1)), I = N(n) . L(n)",
        needs="normal", model="the normal method's curve between the exact end directions", model_order=2.0),
    "two-rotations": LightMethod(
        "two-rotations", kernels.two_rotations,
        source="derived here: slerp-L's N(n) . L(n) by the product-to-sum identities",
        formula="I(n) = K_(A-B)(n) + K_(A+B)(n): two directional recurrences at the angles A -+ B",
        needs="great-circle", model="slerp-L's (exact slerp of N and of L)", model_order=2.0),
    "kuijk-blake": LightMethod(
        "kuijk-blake", kernels.kuijk_blake,
        source="after Kuijk & Blake, 'Faster Phong shading via angular interpolation', Computer "
               "Graphics Forum 8(4):315-324, 1989 (its abstract: angular interpolation of the vectors, two "
               "evaluation methods trading cost against accuracy, lights and viewer at any distance; its "
               "formulas were not available to check, so this is a reconstruction, see kernels.kuijk_blake)",
        formula="I(n) = R- cos(x-(n)) + R+ cos(x+(n)), x <- x + phi, cosine from an N-entry table",
        needs="great-circle", model="its angles exactly and the exact table entries", model_order=None,
        param="cosine table size N (default 256)", power_law=False,
        law="table step: bounded by slerp-L's model error plus R pi / (2 (N - 1)), the table's step, "
            "which does not shrink with lambda (measured p 0.263 affine, 0.633 perspective, full grid at k = 1024)"),
}


def resolve(name: str):
    """(LightMethod, kernel): ``kuijk-blake:N`` sets its table size (N >= 2)."""
    if isinstance(name, str) and name in LIGHT_METHODS:
        lm = LIGHT_METHODS[name]
        return lm, lm.kernel
    if isinstance(name, str) and name.startswith("kuijk-blake:"):
        arg = name.partition(":")[2]
        try:
            n = int(arg)
            ok = str(n) == arg and n >= 2
        except ValueError:
            ok = False
        if not ok:
            raise ValueError(f"light_method: kuijk-blake:N needs an integer table size N >= 2, got {arg!r}")
        import functools

        return LIGHT_METHODS["kuijk-blake"], functools.partial(kernels.kuijk_blake, n=n)
    raise ValueError(f"light_method: unknown point-light method {name!r}; valid: "
                     f"{', '.join(LIGHT_METHODS)} (and kuijk-blake:N)")


def check_pair(light_method: str, method: str):
    """The LightMethod and normal Method, refused where they do not combine."""
    lm, _ = resolve(light_method)
    m = resolve_normal(method)
    if m.interpolates == "intensity":
        raise ValueError(f"method: {method!r} interpolates intensities, not normals; a point light "
                         "needs the normal at each pixel")
    if lm.needs == "great-circle" and not kernels.great_circle(m):
        raise ValueError(f"method: {light_method!r} needs a slerp-family method (its Re Z_n, Im Z_n); "
                         f"{method!r} is not one")
    return lm, m
