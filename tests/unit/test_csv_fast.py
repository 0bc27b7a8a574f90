"""The pyarrow reader against the pure-Python one: same Trips, same message, line and column."""

from __future__ import annotations

import numpy as np
import pytest

from dsgen.data import csv_io
from dsgen.data.csv_io import InputFormat, parse_trips_csv, read_trips_csv, trips_to_csv_bytes
from dsgen.data.generator import synthesize
from dsgen.errors import DataError

HEADER = "trip_id,driver_id,time_s,speed_mps,range_m,range_rate_mps,target_valid"


def csv(*rows: str, header: str = HEADER, end: str = "\n") -> str:
    return end.join([header, *rows]) + end


R0 = "t1,d1,0.0,20,30,0,1"
R1 = "t1,d1,0.1,20,30,0,1"
NO_TV = InputFormat(columns={"target_valid": ""})
HEADER_NO_TV = HEADER.removesuffix(",target_valid")
MPH = InputFormat(units={"speed": "mph", "time": "ms"}, limits={"range": 50.0})

#: (text, fmt, the pyarrow path answers: Trips or the error; False: the Python reader's fallback)
CASES = [
    (csv(R0, R1, "t2,d2,0.0,15,,,0", "t1,d1,0.2,20,29,0,1", "t2,d2,0.1,15,nan,NaN,0"), None, True),
    (csv(R0, R1, end="\r\n"), None, True),
    (csv(R0, R1, header=HEADER + ",extra"), None, False),
    (csv(R0 + ",x", R1 + ",y", header=HEADER + ",extra"), None, True),
    (
        csv(R0.replace(",", ";"), R1.replace(",", ";"), header=HEADER.replace(",", ";")),
        InputFormat(delimiter=";"),
        True,
    ),
    (csv('"t,1",d1,0.0,20,30,0,1', '"t,1",d1,0.1,20,30,0,1'), None, True),
    (csv('"t\n1",d1,0.0,20,30,0,1', '"t\n1",d1,0.1,20,30,0,1'), None, True),
    (csv('"t\r\n1",d1,0.0,20,30,0,1', '"t\r\n1",d1,0.1,20,30,0,1'), None, False),
    (csv(" t1 ,d1,0.0,20,30,0,1", "t1, d1 ,0.1,20,30,0,1"), None, True),
    (csv("té,d\x00,0.0,20,30,0,1", "té,d\x00,0.1,20,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.1, 20 ,+30,1e0,1.0"), None, True),
    (csv(R0, "t1,d1,0.1,2_0,30,0,1"), None, False),
    (csv(R0, "t1,d1,0.1,abc,30,0,1"), None, False),
    (csv(R0, "t1,d1,0.1,nan(1),,,0"), None, False),
    (csv(R0, "t1,d1,0.1,20,nan(1),,0"), None, False),
    (csv(R0, "t1,d1,0.1,inf,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.1,-Infinity,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.1,,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.1,20,,0,1"), None, True),
    (csv(R0, "t1,d1,0.1,20,30,NAN,1"), None, True),
    (csv(R0, "t1,d1,0.1,20,30,0,"), None, True),
    (csv(R0, "t1,d1,0.1,20,30,0,nan"), None, True),
    (csv(R0, "t1,d1,0.1,20,30,0,2"), None, True),
    (csv(R0, "t1,d1,0.1,20,30,0,0.5"), None, True),
    (csv(R0, "t1,d1,0.1,-1,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.1,20,-0.5,0,1"), None, True),
    (csv(R0, "t1,d1,0.1,20,-0.5,0,0"), None, True),
    (csv(R0, "t1,d1,0.1,200,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.1,20,3000,0,1"), None, True),
    (csv(R0, "t1,d1,0.1,20,3000,0,0"), None, True),
    (csv(R0, "t1,d1,0.1,20,30,-150,1"), None, True),
    (csv(R0, "t1,d1,1e11,20,30,0,1"), None, True),
    (csv("a,x,0,100,30,0,1", "a,x,100,300,30,0,1"), MPH, True),
    (csv("a,x,0,100,30,0,1", "a,x,100,30,60,0,1"), MPH, True),
    (csv(R0, "t1,d2,0.1,20,30,0,1"), None, True),
    (csv(R0, "t2,d2,0.0,20,30,0,1", "t1,d9,0.1,20,30,0,1"), None, True),
    (csv(R0, "t2,d2,0.0,20,30,0,1", "t1,d1,0.0,20,30,0,1"), None, True),
    (csv(R1, "t2,d2,0.0,20,30,0,1", "t1,d1,0.0,20,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.2,20,30,0,1", "t1,d1,0.4,20,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.12,20,30,0,1", "t1,d1,0.2,20,30,0,1"), None, True),
    (csv(R0, "t1,d1,0.2,20,30,0,1", "t1,d1,0.4,20,30,0,1"), InputFormat(resample=True), True),
    (csv(R0, "t1,d1,0.01,20,30,0,1", "t1,d1,0.02,20,30,0,1"), InputFormat(sample_period_s=0.01), True),
    (csv("t1,d1,0.0,20,30,0", "t1,d1,0.1,20,30,0", header=HEADER_NO_TV), NO_TV, True),
    (
        csv("t1,d1,0.0,20,,", "t1,d1,0.1,20,nan,nan", "t1,d1,0.2,20,NaN,", "t1,d1,0.3,20, nan ,", header=HEADER_NO_TV),
        NO_TV,
        True,
    ),
    (csv("t1,d1,0.0,20,30,0", "t1,d1,0.1,20,NAN,0", header=HEADER_NO_TV), NO_TV, True),
    (csv("t1,d1,0.0,20,30,0", "t1,d1,0.1,20,-nan,0", header=HEADER_NO_TV), NO_TV, True),
    (csv("t1,d1,0.0,20,30,0", "t1,d1,0.1,20,30,", header=HEADER_NO_TV), NO_TV, True),
    (csv(R0, R1, header=HEADER.replace("range_m", "rng")), None, True),
    (csv(R0, R1, header=HEADER.replace("range_m", "speed_mps")), None, True),
    (csv(R0 + ",1", R1 + ",1", header=HEADER + ", time_s"), None, True),
    (csv(R0, R1, header=HEADER.replace("trip_id", '"trip_id"')), None, False),
    (csv(R0, R1, header=" " + HEADER.replace(",", " , ")), None, True),
    (csv(R0, ""), None, False),
    (csv(R0, "", R1), None, False),
    (csv(R0, "  ", R1), None, False),
    (csv(R0, ",,,,,,"), None, False),
    (csv(R0, " ,d1,0.1,20,30,0,1"), None, False),
    (csv(R0, "t1,,0.1,20,30,0,1"), None, False),
    (csv(R0, "t1,d1,0.1,20,30,0"), None, False),
    (csv(R0, "t1,d1,0.1,20,30,0,1,9"), None, False),
    (csv(R0, '"t1,d1,0.1,20,30,0,1'), None, False),
    (csv(R0, 't1,d1,"0.1",20,30,0,1'), None, True),
    (csv(R0, 't1,d1,0.1,20,"",0,0'), None, True),
    (csv(R0, 't"1,d1,0.0,20,30,0,1'), None, True),
    (csv(R0, '"t1"x,d1,0.1,20,30,0,1'), None, True),
    (HEADER + "\n" + R0, None, True),
    (HEADER + "\n", None, False),
    (HEADER, None, False),
    ("", None, False),
    ("\n", None, False),
    ("\ufeff" + csv(R0, R1), None, True),
]


def _outcome(run):
    try:
        trips = run()
    except DataError as exc:
        return ("error", str(exc), exc.source, exc.line, exc.column)
    if trips is None:
        return None
    return (
        "trips",
        trips.trip_names,
        trips.driver_of_trip,
        trips.source,
        trips.trip_starts.tolist(),
        *(getattr(trips, c).tobytes() for c in ("time_s", "speed_mps", "range_m", "range_rate_mps", "target_valid")),
    )


@pytest.mark.parametrize("text, fmt, fast", CASES)
def test_the_pyarrow_path_gives_what_the_python_reader_gives(text, fmt, fast):
    fmt = fmt or InputFormat()
    expected = _outcome(lambda: csv_io._parse_python(text, fmt, source="f.csv"))
    got = _outcome(lambda: csv_io._parse_fast(text.encode("utf-8"), fmt, "f.csv"))
    assert (got is not None) == fast
    if got is not None:
        assert got == expected
    assert _outcome(lambda: parse_trips_csv(text, fmt, source="f.csv")) == expected


@pytest.mark.parametrize("text, fmt, fast", CASES)
def test_files_read_as_their_text(tmp_path, text, fmt, fast):
    path = tmp_path / "f.csv"
    path.write_bytes(text.encode("utf-8"))
    expected = _outcome(
        lambda: csv_io._parse_python(csv_io.read_text_file(path), fmt or InputFormat(), source=str(path))
    )
    assert _outcome(lambda: read_trips_csv(path, fmt)) == expected


def test_bad_utf8_and_a_bom_in_a_file(tmp_path):
    path = tmp_path / "f.csv"
    path.write_bytes(csv(R0, R1).encode().replace(b"d1", b"d\xff", 1))
    with pytest.raises(DataError, match="not a UTF-8 text file"):
        read_trips_csv(path)
    path.write_bytes(b"\xef\xbb\xbf" + csv(R0, R1).encode())
    assert read_trips_csv(path).trip_names == ("t1",)


def test_a_synthetic_file_takes_the_pyarrow_path_and_round_trips():
    data = trips_to_csv_bytes(synthesize(n_trips=6, n_drivers=4))
    fast = csv_io._parse_fast(data, InputFormat(), "s.csv")
    assert fast is not None
    slow = csv_io._parse_python(data.decode(), InputFormat(), source="s.csv")
    assert _outcome(lambda: fast) == _outcome(lambda: slow)
    assert trips_to_csv_bytes(fast) == data
    assert np.array_equal(fast.target_valid, slow.target_valid)
