import ml_dtypes
import numpy as np
import pytest

from accuracy import metrics


@pytest.mark.parametrize("dtype,np_t,uint", [("float16", np.float16, np.uint16),
                                             ("bfloat16", ml_dtypes.bfloat16, np.uint16),
                                             ("float32", np.float32, np.uint32),
                                             ("float64", np.float64, np.uint64)])
def test_ulps_counts_floats_between(dtype, np_t, uint):
    x = np.array([1.0, 0.5, 3.0], dtype=np_t)
    for step in (1, 2, 5):
        # adding to the bit pattern of a positive float steps to the next floats up
        nxt = (x.view(uint) + uint(step)).view(np_t)
        assert (metrics.ulps(nxt, x.astype(np.float64), dtype) == step).all()
        assert (metrics.ulps(-nxt, -x.astype(np.float64), dtype) == step).all()
    assert (metrics.ulps(x, x.astype(np.float64), dtype) == 0).all()


def test_ulps_across_zero_and_signed_zero():
    tiny = np.float32(np.finfo(np.float32).smallest_subnormal)
    assert metrics.ulps(np.float32(-0.0), 0.0, "float32") == 0
    # the smallest subnormals either side of zero are two floats apart (via +-0)
    assert metrics.ulps(np.array([tiny]), np.array([-float(tiny)]), "float32")[0] == 2


def test_ulps_rounds_truth_to_the_format():
    # 1 + 2^-12 is between float16 1 and 1 + 2^-10: it rounds to 1, zero ulps away
    assert metrics.ulps(np.float16(1.0), 1.0 + 2.0 ** -12, "float16") == 0
    assert metrics.ulps(np.float16(1.0), 1.0 + 2.0 ** -10, "float16") == 1


def test_bits_is_log2_one_plus_ulps():
    x = np.array([1.0], np.float32)
    t = np.nextafter(np.nextafter(x, 2), 2).astype(np.float64)  # 2 ulps
    assert metrics.bits(x, t, "float32")[0] == pytest.approx(np.log2(3))


def test_display_changes_at_half_level():
    assert not metrics.display_changes(np.array([0.5]), np.array([0.5 + 0.4 / 255]))[0]
    assert metrics.display_changes(np.array([0.5]), np.array([0.5 + 0.6 / 255]))[0] \
        or metrics.display_changes(np.array([0.5 - 0.6 / 255]), np.array([0.5]))[0]
    # values outside [0, 1] clamp before quantizing
    assert not metrics.display_changes(np.array([1.2]), np.array([1.0]))[0]


def test_errors_refuse_nan():
    with pytest.raises(ValueError, match="x"):
        metrics.abs_error(np.array([np.nan]), np.array([1.0]))
    with pytest.raises(ValueError, match="truth"):
        metrics.ulps(np.array([1.0], np.float32), np.array([np.inf]), "float32")


def test_rel_error():
    assert metrics.rel_error(np.array([1.1]), np.array([1.0]))[0] == pytest.approx(0.1)
    assert metrics.rel_error(np.array([0.0]), np.array([0.0]))[0] == 0
