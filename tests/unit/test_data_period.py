"""The sample period of trip data: measured per trip, refused when it is not the configured one,
and resampled onto the 0.1 s grid on request (``--sample-period``, ``--resample``)."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.cli import COMMANDS, cli
from dsgen.data.csv_io import InputFormat, parse_trips_csv
from dsgen.data.schema import SAMPLE_PERIOD_S, Trips
from dsgen.errors import DataError
from dsgen.features import extract_features

HEADER = "trip_id,driver_id,time_s,speed_mps,range_m,range_rate_mps,target_valid"


def trip_rows(trip: str, times, speed=None, rng=None, valid=None, driver: str = "d1") -> list[str]:
    """CSV rows of one trip; speed and range default to steady following (20 m/s, 30 m)."""
    times = np.asarray(times, dtype=np.float64)
    n = len(times)
    speed = np.full(n, 20.0) if speed is None else np.asarray(speed, dtype=np.float64)
    rng = np.full(n, 30.0) if rng is None else np.asarray(rng, dtype=np.float64)
    valid = np.ones(n, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    return [
        f"{trip},{driver},{t:.6f},{v:.6f}," + (f"{r:.6f},0.0,1" if ok else ",,0")
        for t, v, r, ok in zip(times, speed, rng, valid)
    ]


def text(*rows: list[str]) -> str:
    return "\n".join([HEADER, *(r for rs in rows for r in rs)]) + "\n"


def parse(txt: str, fmt: InputFormat | None = None) -> Trips:
    return parse_trips_csv(txt, fmt, source="trips.csv")


def run(*args: str):
    return CliRunner().invoke(cli, list(args))


# --- the period is checked ------------------------------------------------------------------


def test_100_hz_file_is_refused_with_the_measured_period():
    with pytest.raises(DataError) as exc:
        parse(text(trip_rows("t1", np.arange(10) * 0.1), trip_rows("fast", np.arange(50) * 0.01)))
    err = exc.value
    msg = str(err)
    assert err.line == 12 and err.column == "time_s"  # first row of trip 'fast'
    assert "trip 'fast'" in msg and "0.01 s (100 Hz" in msg and "expected 0.1 s (10 Hz)" in msg
    assert "--sample-period" in msg and "--resample" in msg


def test_time_in_seconds_read_as_milliseconds_is_refused():
    with pytest.raises(DataError, match=r"0\.0001 s \(10000 Hz.*--units time"):
        parse(text(trip_rows("t1", np.arange(10) * 0.1)), InputFormat(units={"time": "ms"}))


def test_1_hz_file_is_refused_for_its_rate_not_for_the_premises(tmp_path):
    f = tmp_path / "slow.csv"
    f.write_text(text(trip_rows("t1", np.arange(400) * 1.0)))
    res = run("features", str(f), "--out", str(tmp_path / "f.csv"))
    assert res.exit_code == 2
    assert "1 s (1 Hz" in res.output and "premises" not in res.output
    assert "Traceback" not in res.output


@pytest.mark.parametrize("step, ok", [(0.1, True), (0.1009, True), (0.0991, True), (0.102, False), (0.098, False)])
def test_period_tolerance_is_one_percent(step, ok):
    txt = text(trip_rows("t1", np.arange(20) * step))
    if ok:
        assert parse(txt).n_samples == 20
    else:
        with pytest.raises(DataError, match="trip 't1' is sampled every"):
            parse(txt)


def test_gaps_are_accepted_and_reported_by_validate(tmp_path):
    times = np.concatenate([np.arange(100) * 0.1, 20.0 + np.arange(100) * 0.1])
    t = parse(text(trip_rows("t1", times)))
    assert t.n_samples == 200
    f = tmp_path / "gap.csv"
    f.write_text(text(trip_rows("t1", times)))
    res = run("data", "validate", str(f))
    assert res.exit_code == 0, res.output
    assert "0.1 s (10 Hz)" in res.output and "1 time gap" in res.output


def test_a_step_shorter_than_half_a_period_is_refused_with_its_line():
    times = np.arange(30) * 0.1
    times[10:] += 0.03 - 0.1  # step of 0.03 s between rows 10 and 11
    with pytest.raises(DataError) as exc:
        parse(text(trip_rows("t1", times)))
    assert exc.value.line == 12 and exc.value.column == "time_s"
    assert "0.03 s" in str(exc.value) and "trip 't1'" in str(exc.value) and "--resample" in str(exc.value)


def test_systematically_irregular_steps_are_refused():
    steps = np.where(np.arange(99) % 5 < 3, 0.1, 0.14)  # median 0.1 s, mean 0.1158 s
    times = np.concatenate([[0.0], np.cumsum(steps)])
    with pytest.raises(DataError, match=r"trip 't1'.*average 0\.1158 s"):
        parse(text(trip_rows("t1", times)))


def test_one_sample_trips_and_the_synthetic_data_pass():
    from dsgen.data.csv_io import trips_to_csv_bytes
    from dsgen.data.generator import synthesize

    assert parse(text(trip_rows("t1", [5.0]))).n_samples == 1
    small = synthesize(seed=3, n_trips=4, n_drivers=3)
    assert parse(trips_to_csv_bytes(small).decode()).n_samples == small.n_samples


def test_in_memory_trips_at_another_rate_are_refused_by_extract_features():
    n = 4000
    trips = Trips(
        trip_names=("t",),
        driver_of_trip=("d",),
        trip_starts=np.array([0, n]),
        time_s=np.arange(n) * 0.01,
        speed_mps=np.full(n, 20.0),
        range_m=np.full(n, 30.0),
        range_rate_mps=np.zeros(n),
        target_valid=np.ones(n, dtype=bool),
        source="mem",
    )
    with pytest.raises(DataError, match=r"trip 't' is sampled every 0\.01 s"):
        extract_features(trips)


# --- resampling -----------------------------------------------------------------------------


def test_sample_period_resamples_100_hz_onto_the_grid():
    times = 3.0 + np.arange(501) * 0.01  # 3.00 .. 8.00 s
    speed = 10.0 + 2.0 * times  # linear: interpolation is exact
    rng = 50.0 - times
    t = parse(text(trip_rows("t1", times, speed, rng)), InputFormat(sample_period_s=0.01))
    np.testing.assert_allclose(t.time_s, np.arange(30, 81) / 10.0, atol=1e-12)
    np.testing.assert_allclose(t.speed_mps, 10.0 + 2.0 * t.time_s, atol=1e-9)
    np.testing.assert_allclose(t.range_m, 50.0 - t.time_s, atol=1e-9)
    assert t.target_valid.all()


def test_sample_period_that_does_not_match_the_file_is_refused():
    with pytest.raises(DataError, match=r"sampled every 0\.01 s .*expected 0\.02 s"):
        parse(text(trip_rows("t1", np.arange(50) * 0.01)), InputFormat(sample_period_s=0.02))


def test_sample_period_equal_to_the_canonical_one_changes_nothing():
    txt = text(trip_rows("t1", np.arange(50) * 0.1))
    a, b = parse(txt), parse(txt, InputFormat(sample_period_s=SAMPLE_PERIOD_S))
    np.testing.assert_array_equal(a.time_s, b.time_s)


def test_1_hz_is_upsampled_linearly():
    times = np.arange(0, 61) * 1.0
    t = parse(text(trip_rows("t1", times, 10.0 + times)), InputFormat(sample_period_s=1.0))
    assert t.n_samples == 601
    np.testing.assert_allclose(t.speed_mps, 10.0 + t.time_s, atol=1e-9)


def test_resample_measures_the_period_of_each_trip():
    t = parse(
        text(trip_rows("a", np.arange(201) * 0.05, driver="x"), trip_rows("b", np.arange(21) * 0.5, driver="y")),
        InputFormat(resample=True),
    )
    assert t.trip_names == ("a", "b")
    assert np.diff(t.trip_starts).tolist() == [101, 101]
    np.testing.assert_allclose(np.diff(t.time_s[t.trip_slice(0)]), 0.1, atol=1e-9)


def test_resample_does_not_interpolate_across_radar_gaps():
    times = np.arange(11) * 0.05  # 20 Hz, 0.00 .. 0.50 s
    valid = np.ones(11, dtype=bool)
    valid[3] = False  # 0.15 s: no target
    t = parse(text(trip_rows("t1", times, valid=valid)), InputFormat(sample_period_s=0.05))
    assert t.time_s.tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    assert t.target_valid.tolist() == [True, True, True, True, True, True]
    valid[4] = False  # 0.20 s lies on a sample without target
    t = parse(text(trip_rows("t1", times, valid=valid)), InputFormat(sample_period_s=0.05))
    assert t.target_valid.tolist() == [True, True, False, True, True, True]
    assert np.isnan(t.range_m[2]) and np.isnan(t.range_rate_mps[2])
    times_mid = np.arange(11) * 0.05 + 0.025  # grid points fall between samples
    valid = np.ones(11, dtype=bool)
    valid[4] = False  # 0.225 s: brackets 0.2 s
    t = parse(text(trip_rows("t1", times_mid, valid=valid)), InputFormat(sample_period_s=0.05))
    assert t.time_s.tolist() == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5])
    assert t.target_valid.tolist() == [True, False, True, True, True]


def test_resample_keeps_time_gaps_as_gaps():
    times = np.concatenate([np.arange(101) * 0.01, 3.0 + np.arange(101) * 0.01])  # 1 s, gap, 1 s
    t = parse(text(trip_rows("t1", times)), InputFormat(sample_period_s=0.01))
    assert t.time_s.tolist() == pytest.approx([k / 10 for k in range(11)] + [3.0 + k / 10 for k in range(11)])


def test_resample_refuses_data_slower_than_one_hertz():
    with pytest.raises(DataError, match=r"trip 't1'.*5 s \(0\.2 Hz.*at most 1 s"):
        parse(text(trip_rows("t1", np.arange(20) * 5.0)), InputFormat(resample=True))


def test_bad_sample_period_values_are_refused():
    for bad in (0.0, -0.1, float("inf"), float("nan")):
        with pytest.raises(DataError, match="sample period"):
            InputFormat(sample_period_s=bad)


# --- the CLI ----------------------------------------------------------------------------------


def _steady_100hz(tmp_path, seconds: float = 40.0):
    times = np.arange(int(seconds * 100) + 1) * 0.01
    f = tmp_path / "fast.csv"
    f.write_text(text(trip_rows("t1", times)))
    return f


def test_features_of_100_hz_data_have_the_true_duration(tmp_path):
    f = _steady_100hz(tmp_path)
    res = run("features", str(f), "--out", str(tmp_path / "x.csv"))
    assert res.exit_code == 2 and "100 Hz" in res.output
    for opts in (["--sample-period", "0.01"], ["--resample"]):
        out = tmp_path / "f.csv"
        res = run("features", str(f), "--out", str(out), *opts)
        assert res.exit_code == 0, res.output
        dur = float(out.read_text().splitlines()[1].split(",")[3])
        assert dur == pytest.approx(40.1)  # 401 samples on the 0.1 s grid, not 4001


def test_validate_says_that_it_resampled(tmp_path):
    f = _steady_100hz(tmp_path, 2.0)
    res = run("data", "validate", str(f), "--sample-period", "0.01", "--out", str(tmp_path / "c.csv"))
    assert res.exit_code == 0, res.output
    assert "resampled" in res.output and "100 Hz" in res.output and "21 samples" in res.output
    assert parse((tmp_path / "c.csv").read_text()).n_samples == 21


@pytest.mark.parametrize("name", ["data validate", "features", "cluster", "train", "personalize"])
def test_every_trip_reading_command_has_the_options(name):
    assert name.split()[0] in COMMANDS
    res = run(*name.split(), "--help")
    assert "--sample-period" in res.output and "--resample" in res.output and "--limit" in res.output
