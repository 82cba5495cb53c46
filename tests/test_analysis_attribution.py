"""Attribution of the derived bound by operation (accuracy.analysis.attribute).

The parts sum to the bound (shares to 1) at every sample; cases where the answer is
known come out so: Gouraud has no setup (no acos, no Z); slerp at theta -> 0 is made by
the errors of c = Na.Nb (the normalization and the geometry's dot product, amplified by
the acos), not by any kernel operation; De Moivre at large k by its recurrence: the
rounding of Z and the per-step products and sums, the per-step share growing with k.
The drift study records the bound's split beside its measured one.
"""

import numpy as np
import pytest

from accuracy import analysis, samples
from accuracy.analysis import attribution

NA, NB, LIGHT = [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.6, 0.8]


@pytest.mark.parametrize("method", ["gouraud", "phong", "slerp", "demoivre", "chebyshev", "demoivre-blocked"])
def test_parts_sum_to_the_bound(method):
    na, nb, light, _ = samples.scanlines(3, seed=5101)
    att = analysis.attribute(method, na, nb, light, 12, dtype="float32", backend="numpy")
    assert np.array_equal(att.bound, analysis.bound(method, na, nb, light, 12, dtype="float32", backend="numpy"))
    total = sum(att.parts.values())
    assert np.allclose(total, att.bound, rtol=1e-12, atol=0)
    assert all((p >= 0).all() for p in att.parts.values())
    for i in range(3):
        assert sum(att.shares(i).values()) == pytest.approx(1.0, abs=1e-12)
        assert sum(att.shares((i, 5)).values()) == pytest.approx(1.0, abs=1e-12)


def test_by_operation_is_attribute():
    a = analysis.bound("demoivre", NA, NB, LIGHT, 8, dtype="float32", backend="numpy", by_operation=True)
    assert isinstance(a, attribution.Attribution) and a.bound.shape == (9,)


def test_gouraud_has_no_setup_contribution():
    att = analysis.attribute("gouraud", NA, NB, LIGHT, 8, dtype="float32", backend="numpy")
    # the setup runs (every method's fields are formed) but nothing of it reaches Gouraud
    setup = [lab for lab in att.parts if any(w in lab for w in ("acos", "phi", "setup", "geometry"))]
    assert setup and all(att.shares()[lab] == 0 for lab in setup), att.top(8)
    # what it has: the inputs' normalization, the end dot products and the kernel's lerp, each
    # a part, and nothing else but higher-order terms (how the three split depends on the scanline: the kernel and
    # dot products took 0.28-0.48 on an audit's random ones)
    ops = ("normalizing the inputs", "gouraud kernel", "dot products")
    assert all(att.share_of(lambda lab, w=w: w in lab) > 0 for w in ops), att.top(8)
    assert att.share_of(lambda lab: any(w in lab for w in ops)) == pytest.approx(1.0, abs=1e-6), att.top(8)


def test_slerp_near_zero_is_made_by_the_error_of_c():
    # theta = 1e-5 < sqrt(u): the computed c rounds to 1 and theta's error is ~ sqrt(2 dc)
    att = analysis.attribute("slerp", NA, [1e-5, 0.0, 1.0], LIGHT, 8, dtype="float32", backend="numpy")
    c_err = att.share_of(lambda lab: lab.startswith(("normalizing", "geometry")))
    kernel = att.share_of(lambda lab: "kernel" in lab)
    assert c_err > 0.5 and kernel < 0.05, att.top(5)


def test_demoivre_at_large_k_is_its_recurrence():
    small = analysis.attribute("demoivre", NA, NB, LIGHT, 4, dtype="float32", backend="numpy")
    large = analysis.attribute("demoivre", NA, NB, LIGHT, 512, dtype="float32", backend="numpy")
    recurrence = lambda lab: attribution.is_per_step(lab) or lab.endswith("(Z)")   # noqa: E731
    assert large.share_of(recurrence) > 0.95, large.top(5)
    assert large.share_of(attribution.is_per_step) > small.share_of(attribution.is_per_step)
    assert large.share_of(attribution.is_per_step) > 0.15


def test_groups_split_the_bound():
    g = {"per-step": attribution.is_per_step, "constants": lambda lab: not attribution.is_per_step(lab)}
    att = analysis.attribute("singleton", NA, NB, LIGHT, 64, dtype="float32", backend="numpy", groups=g)
    assert set(att.parts) == {"per-step", "constants", attribution.HIGHER}
    full = analysis.attribute("singleton", NA, NB, LIGHT, 64, dtype="float32", backend="numpy")
    # to first order the same (products and sums of a step together add their cross terms)
    assert att.shares()["per-step"] == pytest.approx(full.share_of(attribution.is_per_step), rel=0.02)


def test_labels_name_the_operations():
    att = analysis.attribute("demoivre", NA, NB, LIGHT, 8, dtype="float32", backend="numpy")
    for want in ("acos of the setup", "cos(phi) (Z)", "per-step products", "per-step sums",
                 "dot products Ia = L.Na, It = L.Nt (Ib = L.Nb)", "phi = theta / k"):
        assert want in att.parts, sorted(att.parts)


def test_drift_chunk_records_the_bound_split():
    from accuracy import truth
    from accuracy.studies import drift

    class Cache:
        def shade(self, *a, **k):
            return truth.shade(*a, **k)

    params = {"variant": "demoivre", "dtype": "float32", "ks": [16, 64], "seed": 0,
              "arithmetic": ["numpy"], "scanlines": 3}
    t = drift.run_chunk(params, Cache())
    for metric in ("measured_step_share", "bound_step_share", "bound_z_share"):
        v = t[t.metric == metric].value
        assert len(v) == 6 and ((v >= 0) & (v <= 1)).all(), metric
    s = drift.summarize(t)
    assert {"bound_step_share", "measured_step_share"} <= set(s.columns)
    both = s.bound_step_share + s.bound_z_share
    assert ((both > 0.9) & (both <= 1 + 1e-12)).all()
