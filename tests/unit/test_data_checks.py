"""Data is what it claims: plausible bounds, no numpy warning, no silent duplicates, honest
synthetic-data arguments and escaped control characters in messages."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.cli import cli
from dsgen.data.csv_io import InputFormat, parse_trips_csv
from dsgen.errors import DataError, DsgenError

HEADER = "trip_id,driver_id,time_s,speed_mps,range_m,range_rate_mps,target_valid"


def csv(*rows: str, header: str = HEADER) -> str:
    return "\n".join([header, *rows]) + "\n"


def steady_rows(n: int = 400, **override: str) -> list[str]:
    """*n* rows of steady following at 10 Hz; ``override`` sets one field of row 5 (e.g. speed_mps)."""
    names = HEADER.split(",")
    rows = []
    for i in range(n):
        vals = ["t1", "d1", f"{i / 10:.2f}", "20.0", "30.0", "0.0", "1"]
        if i == 5:
            for k, v in override.items():
                vals[names.index(k)] = v
        rows.append(",".join(vals))
    return rows


def parse(text: str, fmt: InputFormat | None = None):
    return parse_trips_csv(text, fmt, source="trips.csv")


def run(*args: str):
    return CliRunner().invoke(cli, list(args))


# --- plausible bounds -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "column, value, bound",
    [
        ("speed_mps", "1e308", "<= 100 m/s"),
        ("speed_mps", "101", "<= 100 m/s"),
        ("range_m", "1e308", "<= 1000 m"),
        ("range_rate_mps", "1e308", "between -100 and 100 m/s"),
        ("range_rate_mps", "-250", "between -100 and 100 m/s"),
        ("time_s", "1e308", "between -1e+10 and 1e+10 s"),
    ],
)
def test_implausible_values_name_line_column_value_and_bound(column, value, bound):
    with pytest.raises(DataError) as exc:
        parse(csv(*steady_rows(**{column: value})))
    err = exc.value
    assert err.line == 7 and err.column == column
    assert value in str(err) and bound in str(err) and "--limit" in str(err)


def test_bounds_are_checked_after_unit_conversion():
    with pytest.raises(DataError, match=r"'200' km/h = 55\.5\d* m/s.*<= 50 m/s"):
        parse(
            csv(*steady_rows(speed_mps="200")),
            InputFormat.from_options(unit_specs=["speed=km/h"], limit_specs=["speed=50"]),
        )
    with pytest.raises(DataError, match="range"):
        parse(csv(*steady_rows(range_m="1e308")), InputFormat(units={"range": "km"}))


def test_limits_can_be_raised():
    t = parse(csv(*steady_rows(speed_mps="120")), InputFormat.from_options(limit_specs=["speed=150,range=2000"]))
    assert t.speed_mps[5] == 120.0


@pytest.mark.parametrize(
    "specs, words",
    [
        (["speed=150", "speed=120"], "'speed' is given twice"),
        (["speed=150,speed=120"], "'speed' is given twice"),
        (["speed"], "quantity=MAX"),
        (["furlongs=3"], "unknown quantity 'furlongs'"),
        (["speed=abc"], "'abc' is not a number"),
        (["speed=0"], "finite number > 0"),
        (["speed=inf"], "finite number > 0"),
        (["time=1e308"], r"at most 1e\+12"),
    ],
)
def test_bad_limit_options(specs, words):
    with pytest.raises(DataError, match=words):
        InputFormat.from_options(limit_specs=specs)


def test_the_defaults_are_documented():
    from dsgen.data.schema import PLAUSIBLE_MAX

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    for qty, unit in (("speed_mps", "m/s"), ("range_m", "m"), ("range_rate_mps", "m/s")):
        assert f"{PLAUSIBLE_MAX[qty]:g} {unit}" in readme
    res = run("features", "--help")
    assert "--limit" in res.output and "100" in res.output


def test_radar_values_of_samples_without_target_are_ignored():
    t = parse(csv(*steady_rows(range_m="1e308", target_valid="0")))
    assert np.isnan(t.range_m[5])


# --- no numpy warning reaches the user ---------------------------------------------------------


@pytest.mark.parametrize(
    "column, value",
    [
        ("speed_mps", "1e308"),
        ("range_m", "1e308"),
        ("range_rate_mps", "1e308"),
        ("time_s", "-1e308"),
        ("range_m", "1e300"),
    ],
)
def test_absurd_values_give_a_data_error_not_a_warning(tmp_path, column, value):
    f = tmp_path / "t.csv"
    f.write_text(csv(*steady_rows(**{column: value})))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = run("features", str(f), "--out", str(tmp_path / "f.csv"))
    assert res.exit_code == 2, res.output
    assert res.output.startswith("error: ") and "Warning" not in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit)


def test_extreme_but_allowed_values_raise_no_warning():
    from dsgen.features import extract_features

    rows = steady_rows(speed_mps="1e-300", range_m="1000")
    rows[6] = "t1,d1,0.60,20.0,1e-320,100,1"  # a subnormal range with a range rate
    rows[7] = "t1,d1,0.70,1e-320,1000,0,1"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        table = extract_features(parse(csv(*rows)))
    assert table.n_segments == 1


def test_streaming_features_of_extreme_but_allowed_values_raise_no_warning():
    from dsgen.features import Premises
    from dsgen.personalize import stream_segments

    rows = steady_rows(speed_mps="1e-320", range_m="1000")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        segs, _ = stream_segments(parse(csv(*rows)), Premises())
    assert len(segs) == 1


# --- duplicates are errors ------------------------------------------------------------------------


def test_duplicate_header_column_is_an_error():
    with pytest.raises(DataError) as exc:
        parse(csv("t1,d1,0.0,20,30,0,1,5", header=HEADER + ",speed_mps"))
    assert exc.value.line == 1 and exc.value.column == "speed_mps"
    assert "appears 2 times in the header (fields 4 and 8)" in str(exc.value)


def test_duplicate_mapped_header_column_is_an_error():
    with pytest.raises(DataError, match="column 'Speed': appears 2 times"):
        parse(
            csv("t1,d1,0.0,20,30,0,1,5", header=HEADER.replace("speed_mps", "Speed") + ",Speed"),
            InputFormat(columns={"speed_mps": "Speed"}),
        )


def test_duplicate_unused_header_column_is_harmless():
    t = parse(csv("t1,d1,0.0,20,30,0,1,a,b", header=HEADER + ",note,note"))
    assert t.n_samples == 1


@pytest.mark.parametrize(
    "specs, words",
    [
        (["speed=mph,speed=km/h"], "'speed' is given twice in --units (mph and km/h)"),
        (["speed=mph", "speed=km/h"], "'speed' is given twice in --units (mph and km/h)"),
        (["time=ms", "time=ms"], "'time' is given twice"),
    ],
)
def test_repeated_unit_is_an_error(specs, words):
    with pytest.raises(DataError) as exc:
        InputFormat.from_options(unit_specs=specs)
    assert words in str(exc.value)


def test_repeated_column_mapping_is_an_error():
    with pytest.raises(DataError, match=r"'speed_mps' is given twice in --column \(A and B\)"):
        InputFormat.from_options(["speed_mps=A", "speed_mps=B"])


def test_two_numeric_columns_from_one_source_column_is_an_error():
    with pytest.raises(DataError, match="'range_m' and 'range_rate_mps' both map to the column 'R'"):
        InputFormat.from_options(["range_m=R", "range_rate_mps=R"])
    # identifiers may share a column (a file without driver ids: one driver per trip)
    assert InputFormat.from_options(["driver_id=trip_id"]).source_name("driver_id") == "trip_id"


def test_repeated_options_on_the_command_line(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text(csv(*steady_rows(10)))
    for args in (
        ["--units", "speed=mph,speed=km/h"],
        ["--units", "speed=mph", "--units", "speed=km/h"],
        ["--column", "speed_mps=speed_mps", "--column", "speed_mps=x"],
        ["--limit", "speed=10", "--limit", "speed=20"],
    ):
        res = run("data", "validate", str(f), *args)
        assert res.exit_code == 2, (args, res.output)
        assert "given twice" in res.output and "Traceback" not in res.output


# --- the synthetic data set ------------------------------------------------------------------------


def test_synthesize_refuses_more_drivers_than_trips():
    from dsgen.data.generator import synthesize

    with pytest.raises(DsgenError, match="40 drivers need at least 40 trips"):
        synthesize(n_trips=2, n_drivers=40)


def test_data_synth_refuses_more_drivers_than_trips(tmp_path):
    out = tmp_path / "t.csv"
    res = run("data", "synth", "--out", str(out), "--trips", "2", "--drivers", "40")
    assert res.exit_code == 2 and "40 drivers need at least 40 trips" in res.output
    assert not out.exists()


@pytest.mark.parametrize("args", [["--trips", "0"], ["--drivers", "0"], ["--trips", "-3"], ["--seed", "-1"]])
def test_data_synth_refuses_non_positive_values(tmp_path, args):
    res = run("data", "synth", "--out", str(tmp_path / "t.csv"), *args)
    assert res.exit_code == 2 and "Traceback" not in res.output


# --- control characters are escaped in messages ------------------------------------------------------


def test_printable_escapes_control_characters():
    from dsgen.data.csv_io import printable

    assert printable("2\x000") == "2\\x000"
    assert printable("\x1b[31mred") == "\\x1b[31mred"
    assert printable("a\tb\nc\u202e") == "a\\tb\\nc\\u202e"
    assert printable("Zürich km/h") == "Zürich km/h"


@pytest.mark.parametrize(
    "text",
    [
        csv("t1,d1,0.0,2\x000,30,0,1"),  # a number
        csv("t1,d1,0.0,20,30,0,\x001"),  # target_valid
        csv("t1,d1,0.0,20,30,0,1", "t1,d\x00,0.1,20,30,0,1"),  # mixed drivers
        csv("t\x00,d1,0.1,20,30,0,1", "t\x00,d1,0.0,20,30,0,1"),  # a trip name in a time message
        csv("t1,d1,0.0,20,30,0,1", header=HEADER.replace("range_m", "r\x00")),  # the header
    ],
)
def test_nul_in_a_field_is_printed_escaped(text):
    with pytest.raises(DataError) as exc:
        parse(text)
    assert "\x00" not in str(exc.value) and "\\x00" in str(exc.value)


def test_nul_on_the_command_line_output(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text(csv("t1,d1,0.0,2\x000,30,0,1"))
    res = run("data", "validate", str(f))
    assert res.exit_code == 2 and "\x00" not in res.output and "'2\\x000' is not a number" in res.output


# --- the features CSV reader ------------------------------------------------------------------------


def _features_file(tmp_path, **override: str):
    from dsgen.features import FEATURE_CSV_COLUMNS

    rows = []
    for i in range(4):
        vals = {
            "trip_id": f"t{i}",
            "driver_id": "d",
            "start_s": "0.000",
            "duration_s": "30.000",
            "thw_rms_s": f"{1.0 + i / 4:.6f}",
            "teth_s": "10.000000",
            "tith_s2": "2.000000",
            "thw_rms_n": f"{i / 3:.6f}",
            "teth_n": "0.000000",
            "tith_n": "0.000000",
        }
        if i == 2:
            vals.update(override)
        rows.append(",".join(vals[c] for c in FEATURE_CSV_COLUMNS))
    f = tmp_path / "features.csv"
    f.write_text("\n".join([",".join(FEATURE_CSV_COLUMNS), *rows]) + "\n")
    return f


@pytest.mark.parametrize(
    "column, value, words",
    [
        ("thw_rms_s", "1e308", "<= 4.5 s"),
        ("thw_rms_n", "1e308", "between 0 and 1"),
        ("teth_s", "61", "<= 59.9 s"),
        ("tith_s2", "90", "<= 89.85 s^2"),
        ("duration_s", "1e308", "<= 59.9 s"),
        ("start_s", "1e308", "between -1e+10 and 1e+10 s"),
    ],
)
def test_features_csv_implausible_values(tmp_path, column, value, words):
    from dsgen.features import read_features_csv

    with pytest.raises(DataError) as exc:
        read_features_csv(_features_file(tmp_path, **{column: value}))
    assert exc.value.line == 4 and exc.value.column == column and words in str(exc.value)


def test_features_csv_good_file_reads(tmp_path):
    from dsgen.features import read_features_csv

    assert read_features_csv(_features_file(tmp_path)).n_segments == 4


def test_features_csv_nul_is_escaped(tmp_path):
    from dsgen.features import read_features_csv

    with pytest.raises(DataError) as exc:
        read_features_csv(_features_file(tmp_path, teth_s="1\x002"))
    assert "\x00" not in str(exc.value) and "'1\\x002' is not a number" in str(exc.value)


def test_features_csv_header_with_control_characters_is_escaped(tmp_path):
    from dsgen.features import FEATURE_CSV_COLUMNS, read_features_csv

    f = tmp_path / "f.csv"
    f.write_text(",".join(FEATURE_CSV_COLUMNS[:-1]) + ",x\x1b[2J\n")
    with pytest.raises(DataError) as exc:
        read_features_csv(f)
    assert "\x1b" not in str(exc.value) and "\\x1b" in str(exc.value)


def test_features_csv_duplicate_column_is_refused(tmp_path):
    from dsgen.features import FEATURE_CSV_COLUMNS, read_features_csv

    f = tmp_path / "f.csv"
    f.write_text(",".join(FEATURE_CSV_COLUMNS) + ",thw_rms_s\n")
    with pytest.raises(DataError, match="not a features file"):
        read_features_csv(f)


def test_cluster_of_an_absurd_features_file_is_an_error_without_warning(tmp_path):
    f = _features_file(tmp_path, thw_rms_s="1e308", thw_rms_n="1e308")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = run("cluster", str(f))
    assert res.exit_code == 2 and res.output.startswith("error: ")
