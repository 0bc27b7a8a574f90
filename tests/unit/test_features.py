"""Premises, stretches, the split rule, feature formulas, normalization and the features CSV."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.commands.analysis import features_cmd, features_from_trips_file, load_feature_table
from dsgen.data.csv_io import write_trips_csv
from dsgen.data.schema import Trips
from dsgen.errors import DataError, DsgenError, NoSegmentsError
from dsgen.features import (
    FEATURE_CSV_COLUMNS,
    FEATURE_NAMES,
    FeatureTable,
    Premises,
    Segment,
    extract_features,
    features_to_csv_text,
    find_stretches,
    norm_range,
    normalize,
    qualifying_mask,
    read_features_csv,
    split_stretches,
    summary,
    write_features_csv,
)

P = Premises()


def make_trips(*trips: dict[str, np.ndarray]) -> Trips:
    """Trips from per-trip dicts of columns (time defaults to 0.1 s steps, valid to True)."""
    cols: dict[str, list[np.ndarray]] = {
        k: [] for k in ("time_s", "speed_mps", "range_m", "range_rate_mps", "target_valid")
    }
    lengths = []
    for t in trips:
        n = len(t["speed_mps"])
        lengths.append(n)
        valid = np.asarray(t.get("target_valid", np.ones(n, dtype=bool)), dtype=bool)
        cols["time_s"].append(np.asarray(t.get("time_s", np.arange(n) / 10.0), dtype=np.float64))
        cols["speed_mps"].append(np.asarray(t["speed_mps"], dtype=np.float64))
        cols["range_m"].append(np.where(valid, np.asarray(t["range_m"], dtype=np.float64), np.nan))
        cols["range_rate_mps"].append(np.where(valid, np.asarray(t["range_rate_mps"], dtype=np.float64), np.nan))
        cols["target_valid"].append(valid)
    return Trips(
        trip_names=tuple(f"t{k}" for k in range(len(trips))),
        driver_of_trip=tuple(f"d{k}" for k in range(len(trips))),
        trip_starts=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        source="hand-made",
        **{k: np.concatenate(v) for k, v in cols.items()},
    )


def steady(n: int, speed: float = 20.0, rng: float = 30.0, rr: float = 0.0) -> dict[str, np.ndarray]:
    return {"speed_mps": np.full(n, speed), "range_m": np.full(n, rng), "range_rate_mps": np.full(n, rr)}


def stretch_rows(trips: Trips) -> list[list[int]]:
    return find_stretches(trips, P).tolist()


# --- premises, each in isolation ---------------------------------------------------------


def test_steady_trip_is_one_stretch():
    assert stretch_rows(make_trips(steady(700))) == [[0, 0, 700]]


@pytest.mark.parametrize(
    "column, bad, good",
    [
        ("range_m", 120.0 + 1e-9, 120.0),  # range <= 120 m
        ("speed_mps", 20.0 / 3.6 - 1e-9, 20.0 / 3.6),  # speed >= 20 km/h
        ("range_rate_mps", -1.51, -1.5),  # |rr / range| <= 0.05 with range 30 m
        ("range_rate_mps", 1.51, 1.5),
    ],
)
def test_each_premise_breaks_a_stretch_and_its_boundary_passes(column, bad, good):
    t = steady(700)
    t[column] = t[column].copy()
    t[column][350:353] = bad
    assert stretch_rows(make_trips(t)) == [[0, 0, 350], [0, 353, 700]]
    t[column][350:353] = good
    assert stretch_rows(make_trips(t)) == [[0, 0, 700]]


def test_radar_dropout_breaks_a_stretch():
    t = steady(700)
    t["target_valid"] = np.ones(700, dtype=bool)
    t["target_valid"][350] = False
    tr = make_trips(t)
    assert np.isnan(tr.range_m[350]) and np.isnan(tr.range_rate_mps[350])
    assert stretch_rows(tr) == [[0, 0, 350], [0, 351, 700]]


def test_valid_target_with_nan_or_zero_range_does_not_qualify():
    t = steady(10)
    t["range_m"][3] = 0.0
    t["range_m"][5] = 0.0
    t["range_rate_mps"][5] = 0.2
    q = qualifying_mask(make_trips(t), P)
    assert q.tolist() == [True] * 3 + [False, True, False] + [True] * 4


def test_time_gap_breaks_a_stretch_small_jitter_does_not():
    t = steady(700)
    time = np.arange(700) / 10.0
    time[350:] += 0.1  # a 0.2 s step between 349 and 350
    t["time_s"] = time
    assert stretch_rows(make_trips(t)) == [[0, 0, 350], [0, 350, 700]]
    time = np.arange(700) / 10.0
    time[350:] += 0.04  # 0.14 s <= 1.5 sample periods
    t["time_s"] = time
    assert stretch_rows(make_trips(t)) == [[0, 0, 700]]


def test_trip_boundary_breaks_a_stretch():
    tr = make_trips(steady(300), steady(300))
    assert stretch_rows(tr) == [[0, 0, 300], [1, 300, 600]]


def test_minimum_stretch_duration():
    assert stretch_rows(make_trips(steady(299))) == []
    assert stretch_rows(make_trips(steady(300))) == [[0, 0, 300]]


# --- the split rule ------------------------------------------------------------------


@pytest.mark.parametrize(
    "length, pieces",
    [
        (299, []),
        (300, [300]),
        (599, [599]),
        (600, [300, 300]),
        (601, [300, 301]),
        (905, [300, 300, 305]),
    ],
)
def test_split_rule_piece_lengths(length, pieces):
    s = np.array([[0, 1000, 1000 + length]])
    out = split_stretches(s, P)
    assert (out[:, 2] - out[:, 1]).tolist() == pieces
    if pieces:
        assert out[0, 1] == 1000 and out[-1, 2] == 1000 + length  # covers the stretch
        assert (out[1:, 1] == out[:-1, 2]).all()  # contiguous
        assert (out[:, 3] == 0).all() and (out[:, 0] == 0).all()


def test_split_rule_end_to_end_and_segment_objects():
    tab = extract_features(make_trips(steady(905), steady(601)), P)
    assert (tab.duration_s * 10).round().astype(int).tolist() == [300, 300, 305, 300, 301]
    assert tab.segment(4) == Segment(trip=1, start=905 + 300, stop=905 + 601, stretch=1)
    assert tab.segment(4).n_samples == 301
    assert tab.n_stretches == 2 and tab.n_pieces == 5 and tab.n_segments == 5
    assert tab.start_s.tolist() == [0.0, 30.0, 60.0, 0.0, 30.0]


def test_premises_derived_sample_counts_and_checks():
    assert (P.piece_samples, P.min_stretch_samples, P.max_piece_samples) == (300, 300, 599)
    assert P.max_gap_s == pytest.approx(0.15)
    assert Premises.from_dict(P.to_dict()) == P
    with pytest.raises(DsgenError, match="whole number of sample periods"):
        Premises(piece_s=30.05)
    with pytest.raises(DsgenError, match="max_piece_s"):
        Premises(piece_s=40.0, min_stretch_s=40.0)
    with pytest.raises(DsgenError, match="shorter than piece_s"):
        Premises(min_stretch_s=20.0)
    with pytest.raises(DsgenError, match="expected a finite number > 0"):
        Premises(max_range_m=-1.0)
    with pytest.raises(DsgenError, match="unknown premise"):
        Premises.from_dict({"max_range": 100.0})


# --- feature formulas ------------------------------------------------------------------


def test_feature_formulas_on_a_hand_computed_segment():
    # 300 samples at 20 m/s: 100 at THW 1.0 (range 20), 100 at exactly THW* = 1.5 (range 30),
    # 100 at THW 2.0 (range 40).
    t = steady(300)
    t["range_m"] = np.repeat([20.0, 30.0, 40.0], 100)
    tab = extract_features(make_trips(t), P)
    thw_rms, teth, tith = tab.raw[0]
    assert thw_rms == pytest.approx(math.sqrt((100 * 1.0 + 100 * 2.25 + 100 * 4.0) / 300), rel=1e-12)
    assert teth == pytest.approx(200 * 0.1, rel=1e-12)  # THW <= 1.5 counts, inclusive
    assert tith == pytest.approx(0.1 * 100 * (1.5 - 1.0), rel=1e-12)
    assert FEATURE_NAMES == ("thw_rms", "teth", "tith") == FeatureTable.FEATURE_NAMES


def test_teth_tith_zero_when_thw_stays_above_threshold():
    t = steady(300, rng=31.0)  # THW 1.55 s
    tab = extract_features(make_trips(t), P)
    assert tab.raw[0].tolist() == [pytest.approx(1.55), 0.0, 0.0]


def test_thw_rms_above_limit_is_dropped_at_limit_kept():
    tab = extract_features(make_trips(steady(300, rng=92.0), steady(300, rng=90.0)), P)  # THW 4.6 and 4.5
    assert tab.n_pieces == 2 and tab.n_dropped == 1 and tab.n_segments == 1
    assert tab.trip_names == ("t1",) and tab.raw[0, 0] == pytest.approx(4.5)
    assert summary(tab)["n_trips_with_stretches"] == 2 and summary(tab)["n_trips_with_segments"] == 1


def test_no_segments_errors():
    with pytest.raises(NoSegmentsError, match="no run of at least 30 s"):
        extract_features(make_trips(steady(299)), P)
    with pytest.raises(NoSegmentsError, match="all with THW_RMS > 4.5 s"):
        extract_features(make_trips(steady(300, rng=100.0)), P)


# --- normalization -----------------------------------------------------------------------


def test_normalization_min_max_and_constant_feature():
    raw = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    lo, hi = norm_range(raw)
    assert lo.tolist() == [1.0, 0.0, 0.0] and hi.tolist() == [3.0, 1.0, 1.0]
    assert normalize(raw, lo, hi).tolist() == [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]]
    # not clipped: values outside the training range map outside [0, 1]
    assert normalize(np.array([[4.0, 2.0, -1.0]]), lo, hi).tolist() == [[1.5, 2.0, -1.0]]


def test_extracted_table_is_normalized_with_its_range():
    t1, t2 = steady(300, rng=20.0), steady(450, rng=35.0)
    tab = extract_features(make_trips(t1, t2), P)
    assert np.array_equal(tab.norm, normalize(tab.raw, tab.norm_lo, tab.norm_hi))
    assert tab.norm.min() == 0.0 and tab.norm[:, 0].max() == 1.0
    # TETH: 30 s vs 0 s; TITH: 15 s^2 vs 0
    assert tab.norm[:, 1].tolist() == [1.0, 0.0] and tab.norm[:, 2].tolist() == [1.0, 0.0]


# --- summary and the features CSV ------------------------------------------------------------


def test_summary_counts_and_sample_sd():
    tab = extract_features(make_trips(steady(905), steady(601), steady(100)), P)
    s = summary(tab)
    d = np.array([30.0, 30.0, 30.5, 30.0, 30.1])
    assert (s["n_trips"], s["n_trips_with_stretches"], s["n_stretches"], s["n_segments"]) == (3, 2, 2, 5)
    assert s["mean_duration_s"] == pytest.approx(d.mean())
    assert s["std_duration_s"] == pytest.approx(d.std(ddof=1))
    assert s["n_samples"] == 905 + 601 + 100


def test_features_csv_round_trip_and_byte_stability(tmp_path):
    t = steady(905)
    t["range_m"] = 20.0 + 10.0 * np.sin(np.arange(905) / 50.0)
    tab = extract_features(make_trips(t, steady(400, rng=33.0)), P)
    path = tmp_path / "f.csv"
    write_features_csv(tab, path)
    text = path.read_text()
    assert text == features_to_csv_text(tab)
    assert text.splitlines()[0] == ",".join(FEATURE_CSV_COLUMNS)
    back = read_features_csv(path)
    assert back.trip_names == tab.trip_names and back.driver_ids == tab.driver_ids
    assert np.allclose(back.raw, tab.raw, atol=5e-7) and np.allclose(back.norm, tab.norm, atol=5e-7)
    assert np.allclose(back.norm_lo, tab.norm_lo, atol=5e-7) and back.segments is None
    write_features_csv(back, tmp_path / "g.csv")
    assert (tmp_path / "g.csv").read_text() == text
    assert load_feature_table(path).n_segments == tab.n_segments


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda lines: ["trip,driver"] + lines[1:], "not a features file"),
        (lambda lines: lines[:1], "no segment rows"),
        (lambda lines: lines[:1] + [lines[1].replace(lines[1].split(",")[4], "abc", 1)], "line 2, column 'thw_rms_s'"),
        (lambda lines: lines[:1] + [lines[1] + ",7"], "has 11 fields"),
        (
            lambda lines: lines[:1] + [",".join(lines[1].split(",")[:5] + ["-1.0"] + lines[1].split(",")[6:])],
            "column 'teth_s': is -1.0, expected a feature >= 0",
        ),
        (
            lambda lines: lines[:1] + [",".join(lines[1].split(",")[:3] + ["0.000"] + lines[1].split(",")[4:])],
            "expected a duration > 0",
        ),
    ],
)
def test_bad_features_file_errors(tmp_path, edit, message):
    tab = extract_features(make_trips(steady(300)), P)
    lines = features_to_csv_text(tab).splitlines()
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(edit(lines)) + "\n")
    with pytest.raises(DsgenError, match=message) as exc:
        read_features_csv(path)
    assert "bad.csv" in str(exc.value)


def test_missing_features_file():
    with pytest.raises(DataError, match="no such file"):
        read_features_csv("/nonexistent/features.csv")


# --- the command -------------------------------------------------------------------------


def test_features_command(tmp_path):
    trips = tmp_path / "trips.csv"
    write_trips_csv(make_trips(steady(905), steady(200)), trips)
    out, js = tmp_path / "f.csv", tmp_path / "s.json"
    res = CliRunner().invoke(features_cmd, [str(trips), "--out", str(out), "--json", str(js)])
    assert res.exit_code == 0, res.output
    assert "stretches: 1, pieces: 3" in res.output and "segments: 3" in res.output
    assert read_features_csv(out).n_segments == 3
    import json

    doc = json.loads(js.read_text())
    assert doc["summary"]["n_segments"] == 3 and doc["premises"]["max_range_m"] == 120.0
    table, summ = features_from_trips_file(trips, tmp_path / "f2.csv")
    assert summ == doc["summary"] and (tmp_path / "f2.csv").read_bytes() == out.read_bytes()


def test_features_command_without_segments_raises_dsgen_error(tmp_path):
    trips = tmp_path / "trips.csv"
    write_trips_csv(make_trips(steady(200)), trips)
    res = CliRunner().invoke(features_cmd, [str(trips), "--out", str(tmp_path / "f.csv")])
    assert res.exit_code != 0 and isinstance(res.exception, NoSegmentsError)
    assert not (tmp_path / "f.csv").exists()
