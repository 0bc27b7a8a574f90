"""Trip CSV ingest: every validation error names file, line and column; units and mappings."""

from __future__ import annotations

import numpy as np
import pytest

from dsgen.data.csv_io import InputFormat, parse_trips_csv, read_trips_csv, trips_to_csv_bytes, write_trips_csv
from dsgen.errors import DataError

HEADER = "trip_id,driver_id,time_s,speed_mps,range_m,range_rate_mps,target_valid"


def csv(*rows: str, header: str = HEADER) -> str:
    return "\n".join([header, *rows]) + "\n"


GOOD = csv(
    "t1,d1,0.0,20.0,30.0,-0.5,1",
    "t1,d1,0.1,20.1,29.9,-0.5,1",
    "t2,d2,0.0,15.0,,,0",
    "t1,d1,0.2,20.2,29.8,-0.4,1",
    "t2,d2,0.1,15.5,nan,NaN,0",
)


def parse(text: str, fmt: InputFormat | None = None):
    return parse_trips_csv(text, fmt, source="trips.csv")


def test_good_file_groups_trips_in_first_appearance_order():
    t = parse(GOOD)
    assert t.trip_names == ("t1", "t2")
    assert t.driver_of_trip == ("d1", "d2")
    assert t.trip_starts.tolist() == [0, 3, 5]
    np.testing.assert_allclose(t.time_s, [0.0, 0.1, 0.2, 0.0, 0.1])
    np.testing.assert_allclose(t.speed_mps, [20.0, 20.1, 20.2, 15.0, 15.5])
    assert t.target_valid.tolist() == [True, True, True, False, False]
    assert np.isnan(t.range_m[3:]).all() and np.isnan(t.range_rate_mps[3:]).all()


@pytest.mark.parametrize(
    "text, line, column, words",
    [
        ("", None, None, "empty"),
        (HEADER + "\n", None, None, "no data rows"),
        (csv("t1,d1,0.0,20,30,0,1", header=HEADER.replace(",range_m", ",rng")), 1, None, "missing column 'range_m'"),
        (csv("t1,d1,0.0,20,30,0,1", "t1,d1,0.1,abc,30,0,1"), 3, "speed_mps", "'abc' is not a number"),
        (csv("t1,d1,0.0,nan,30,0,1"), 2, "speed_mps", "finite number"),
        (csv("t1,d1,0.0,20,,0,1"), 2, "range_m", "only allowed where target_valid is 0"),
        (csv("t1,d1,0.0,20,30,nan,1"), 2, "range_rate_mps", "finite number"),
        (csv("t1,d1,0.0,20,30,0,1", "t1,d1,0.1,-1,30,0,1"), 3, "speed_mps", "negative"),
        (csv("t1,d1,0.0,20,-3,0,1"), 2, "range_m", "negative"),
        (csv("t1,d1,0.0,20,30,0,1", "t1,d1,0.0,20,30,0,1"), 3, "time_s", "duplicate time stamp"),
        (csv("t1,d1,0.1,20,30,0,1", "t1,d1,0.0,20,30,0,1"), 3, "time_s", "backwards"),
        (csv("t1,d1,0.0,20,30,0,1", "t1,d9,0.1,20,30,0,1"), 3, "driver_id", "mixed drivers"),
        (csv("t1,d1,0.0,20,30,0,2"), 2, "target_valid", "expected 0 or 1"),
        (csv("t1,d1,0.0,20,30,0"), 2, None, "has 6 fields"),
        (csv("t1,d1,0.0,20,30,0,1", ""), 3, None, "empty line"),
        (csv(",d1,0.0,20,30,0,1"), 2, "trip_id", "empty identifier"),
    ],
)
def test_validation_errors_name_file_line_and_column(text, line, column, words):
    with pytest.raises(DataError) as exc:
        parse(text)
    err = exc.value
    assert err.source == "trips.csv"
    assert err.line == line
    assert err.column == column
    assert words in str(err)
    assert str(err).startswith("trips.csv")


def test_missing_file(tmp_path):
    with pytest.raises(DataError, match="no such file"):
        read_trips_csv(tmp_path / "nope.csv")


def test_other_names_and_units():
    text = (
        "\n".join(
            [
                "Trip,Driver,t_ms,Speed,Range,RangeRate",
                "a,x,0,66,100,-3.3",
                "a,x,100,66,,",
            ]
        )
        + "\n"
    )
    fmt = InputFormat.from_options(
        [
            "trip_id=Trip",
            "driver_id=Driver",
            "time_s=t_ms",
            "speed_mps=Speed",
            "range_m=Range",
            "range_rate_mps=RangeRate",
            "target_valid=",
        ],
        ["time=ms,speed=ft/s", "range=ft", "range_rate=ft/s"],
        range_rate_sign=-1,
    )
    t = parse(text, fmt)
    np.testing.assert_allclose(t.time_s, [0.0, 0.1])
    np.testing.assert_allclose(t.speed_mps, [66 * 0.3048] * 2)
    assert t.range_m[0] == pytest.approx(30.48)
    assert t.range_rate_mps[0] == pytest.approx(3.3 * 0.3048)
    assert t.target_valid.tolist() == [True, False]


def test_bad_mapping_options_are_clear():
    with pytest.raises(DataError, match="unknown unit 'furlong'"):
        InputFormat.from_options([], ["range=furlong"])
    with pytest.raises(DataError, match="unknown canonical column"):
        InputFormat.from_options(["speed=Speed"])
    with pytest.raises(DataError, match="canonical=source"):
        InputFormat.from_options(["speed_mps"])


def test_write_read_round_trip_is_byte_stable(tmp_path):
    t = parse(GOOD)
    data = trips_to_csv_bytes(t)
    path = tmp_path / "out.csv"
    write_trips_csv(t, path)
    assert path.read_bytes() == data
    again = read_trips_csv(path)
    assert trips_to_csv_bytes(again) == data
    assert b"\r" not in data and data.endswith(b"\n")


def test_snap_to_csv_grid_equals_the_csv_round_trip():
    from dsgen.data.csv_io import snap_to_csv_grid
    from dsgen.data.schema import Trips

    rng = np.random.default_rng(7)
    n = 5000
    valid = rng.random(n) > 0.2
    t = Trips(
        trip_names=("a", "b"),
        driver_of_trip=("x", "y"),
        trip_starts=np.array([0, 2000, n]),
        time_s=np.concatenate([np.arange(2000), np.arange(n - 2000)]) * 0.1 + rng.normal(0, 1e-6, n),
        speed_mps=rng.uniform(0, 40, n),
        range_m=np.where(valid, rng.uniform(0, 150, n), np.nan),
        range_rate_mps=np.where(valid, rng.normal(0, 3, n), np.nan),
        target_valid=valid,
    )
    snapped = snap_to_csv_grid(t)
    parsed = parse_trips_csv(trips_to_csv_bytes(t).decode())
    for col in ("time_s", "speed_mps", "range_m", "range_rate_mps"):
        np.testing.assert_array_equal(getattr(snapped, col), getattr(parsed, col))
    assert trips_to_csv_bytes(snapped) == trips_to_csv_bytes(t)


def test_identifiers_with_commas_and_quotes_round_trip():
    text = csv('"trip, one",d1,0.0,20,30,0,1', '"trip, one",d1,0.1,20,30,0,1', 'b,"the ""x"" driver",0,1,,,0')
    t = parse(text)
    assert t.trip_names == ("trip, one", "b") and t.driver_of_trip == ("d1", 'the "x" driver')
    again = parse(trips_to_csv_bytes(t).decode())
    assert again.trip_names == t.trip_names and again.driver_of_trip == t.driver_of_trip


def test_fixed_decimal_formatter_equals_printf_on_the_grid():
    from dsgen.data.csv_io import _fmt_column

    rng = np.random.default_rng(3)
    for d in (2, 3):
        v = (
            np.round(np.concatenate([rng.normal(0, 50, 20000), [0.0, -0.0, -0.001, 0.0004, -0.0004, 1e4]]) * 10**d)
            / 10**d
        )
        expected = [("%.*f" % (d, x + 0.0)).replace("-0." + "0" * d, "0." + "0" * d) for x in v]
        assert _fmt_column(v, d).tolist() == expected
    assert _fmt_column(np.array([np.nan, 1.5]), 3).tolist() == ["", "1.500"]
