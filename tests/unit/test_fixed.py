"""FixFormat: widths, integer ranges, fits, validation."""

import numpy as np
import pytest

from dsgen.spec.fixed import FixFormat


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
