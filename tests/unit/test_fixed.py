"""FixFormat: widths, integer ranges, fits, validation."""

import numpy as np
import pytest

from dsgen.quantized.fixed import FixFormat


def test_unsigned_and_signed_ranges():
    u = FixFormat(0, 0, 8)
    assert (u.width, u.min_int, u.max_int) == (8, 0, 255)
    assert u.max_value == pytest.approx(255 / 256)
    s = FixFormat(1, 5, 12)
    assert (s.width, s.min_int, s.max_int) == (18, -(1 << 17), (1 << 17) - 1)
    assert s.min_value == -32.0


def test_negative_int_or_frac_bits():
    f = FixFormat(0, -3, 10)  # values below 1/8
    assert f.width == 7 and f.max_value < 0.125
    g = FixFormat(1, 10, -2)  # steps of 4
    assert g.width == 9 and g.max_value == 255 * 4


def test_fits():
    f = FixFormat(1, 1, 2)
    assert f.fits(np.array([-8, 7])) and not f.fits(np.array([8])) and not f.fits(-9)
    assert f.fits(np.array([], dtype=np.int64))


def test_invalid_formats():
    with pytest.raises(ValueError):
        FixFormat(2, 1, 1)
    with pytest.raises(ValueError):
        FixFormat(0, -4, 4)


def test_dict_order_and_str():
    f = FixFormat(1, 2, 3)
    assert f.to_dict() == {"signed": 1, "int_bits": 2, "frac_bits": 3}
    assert str(f) == "(1,2,3)" and FixFormat(**f.to_dict()) == f
    assert FixFormat(0, 1, 1) < FixFormat(1, 0, 0)


# ---- rounding and saturation rules (the spec's *_rounding / *_saturation fields) -------------------
def test_every_rounding_rule_agrees_between_reals_and_shifts():
    import numpy as np

    from dsgen.quantized.fixed import FixRound

    v = np.arange(-300, 301)
    for rule in FixRound:
        for s in range(0, 6):
            assert np.array_equal(rule.shift_right(v, s), rule.to_int(v / 2.0**s)), (rule, s)
    x = np.array([-2.5, -1.5, -0.5, 0.5, 1.5, 2.5, -0.4, 0.6])
    assert FixRound.HALF_UP.to_int(x).tolist() == [-2, -1, 0, 1, 2, 3, 0, 1]
    assert FixRound.HALF_AWAY.to_int(x).tolist() == [-3, -2, -1, 1, 2, 3, 0, 1]
    assert FixRound.FLOOR.to_int(x).tolist() == [-3, -2, -1, 0, 1, 2, -1, 0]
    assert FixRound.TRUNC_ZERO.to_int(x).tolist() == [-2, -1, 0, 0, 1, 2, 0, 0]


def test_saturation_rules():
    import numpy as np
    import pytest

    from dsgen.quantized.fixed import FixFormat, FixSaturate

    fmt = FixFormat(1, 2, 0)  # -4 .. 3
    assert FixSaturate.SATURATE.apply(np.array([-9, -4, 3, 7]), fmt).tolist() == [-4, -4, 3, 3]
    assert FixSaturate.NONE_NEEDED.apply(np.array([-4, 3]), fmt).tolist() == [-4, 3]
    with pytest.raises(ValueError, match="range analysis proved"):
        FixSaturate.NONE_NEEDED.apply(np.array([4]), fmt)


def test_the_spec_records_and_enforces_the_datapath_rules():
    import dataclasses

    import numpy as np
    import pytest

    from dsgen.errors import SpecError
    from dsgen.fidelity import trained_like_cores
    from dsgen.quantized.build import build_spec
    from dsgen.quantized.fixed import DATAPATH_RULES

    spec = build_spec(trained_like_cores(n_inputs=2, n_mfs=2, n_cores=2), np.zeros(2), np.ones(2))
    for name, rule in DATAPATH_RULES.items():
        assert getattr(spec, name) == rule.value
    with pytest.raises(SpecError, match="prod_rounding = 'round_half_up': the datapath implements 'floor'"):
        dataclasses.replace(spec, prod_rounding="round_half_up", spec_hash="")
