"""The synthetic generator: determinism, physical plausibility, nuisances, calibration to the paper."""

from __future__ import annotations

import numpy as np
import pytest

from dsgen.cluster import cluster_segments
from dsgen.data.csv_io import parse_trips_csv, trips_to_csv_bytes
from dsgen.data.generator import CALIBRATION_TARGETS, DEFAULT_SEED, synthesize
from dsgen.data.schema import SAMPLE_PERIOD_S
from dsgen.errors import DsgenError
from dsgen.features import Premises, extract_features, summary

#: The paper's numbers the defaults are calibrated to, and the relative tolerance.
PAPER = {
    k: CALIBRATION_TARGETS[k]
    for k in ("n_trips_with_stretches", "n_stretches", "n_segments", "mean_duration_s", "std_duration_s")
}
PAPER_THW_RMS = CALIBRATION_TARGETS["thw_rms_by_cluster"]
TOL = 0.15


@pytest.fixture(scope="module")
def default():
    return synthesize()


@pytest.fixture(scope="module")
def default_table(default):
    return extract_features(default)


def test_same_seed_identical_trips(default):
    again = synthesize(seed=DEFAULT_SEED)
    assert again.source == default.source == "synthetic(seed=2019,trips=48,drivers=40)"
    assert again.trip_names == default.trip_names and again.driver_of_trip == default.driver_of_trip
    for name in ("trip_starts", "time_s", "speed_mps", "range_m", "range_rate_mps", "target_valid"):
        assert np.array_equal(getattr(again, name), getattr(default, name), equal_nan=True), name


def test_same_seed_identical_csv_bytes_different_seed_differs():
    a = trips_to_csv_bytes(synthesize(seed=5, n_trips=3, n_drivers=2))
    b = trips_to_csv_bytes(synthesize(seed=5, n_trips=3, n_drivers=2))
    c = trips_to_csv_bytes(synthesize(seed=6, n_trips=3, n_drivers=2))
    assert a == b and a != c
    assert parse_trips_csv(a.decode()).n_trips == 3


def test_different_seed_different_data(default):
    other = synthesize(seed=DEFAULT_SEED + 1)
    assert other.n_samples != default.n_samples or not np.array_equal(other.speed_mps, default.speed_mps)


def test_trips_and_drivers(default):
    assert default.n_trips == CALIBRATION_TARGETS["n_trips"]
    assert len(default.drivers) == CALIBRATION_TARGETS["n_drivers"]
    per_driver = np.unique(np.array(default.driver_of_trip), return_counts=True)[1]
    assert set(per_driver.tolist()) == {1, 2}
    minutes = np.diff(default.trip_starts) * SAMPLE_PERIOD_S / 60.0
    assert minutes.min() >= 3.0 and minutes.max() <= 25.0 and minutes.max() > 20.0 and minutes.min() < 6.0
    assert default.n_samples > 400_000


def test_physical_plausibility(default):
    v, r, rr, ok = default.speed_mps, default.range_m, default.range_rate_mps, default.target_valid
    assert np.isfinite(v).all() and (v >= 0).all() and v.max() < 40.0
    assert np.array_equal(np.isnan(r), ~ok) and np.array_equal(np.isnan(rr), ~ok)
    assert (r[ok] >= 0).all() and (r[ok] <= 200.0).all()
    for k in range(default.n_trips):
        t = default.time_s[default.trip_slice(k)]
        assert t[0] == 0.0 and np.allclose(np.diff(t), SAMPLE_PERIOD_S, rtol=0, atol=1e-9)
    # accelerations of a passenger car (from noisy speeds, so a little margin)
    same = np.ones(default.n_samples - 1, dtype=bool)
    same[default.trip_starts[1:-1] - 1] = False
    acc = np.diff(v)[same] / SAMPLE_PERIOD_S
    assert np.percentile(np.abs(acc), 99.9) < 9.0


def test_realistic_nuisances(default):
    v, r, rr, ok = default.speed_mps, default.range_m, default.range_rate_mps, default.target_valid
    p = Premises()
    starts = default.trip_starts[:-1]
    assert 0.5 < ok.mean() < 0.95  # free driving: no target
    assert (ok & (r > p.max_range_m)).sum() > 1000  # leads beyond 120 m
    assert (v < p.min_speed_mps).mean() > 0.05  # jams and stops
    assert (v > 25.0).mean() > 0.1  # highway portions
    with np.errstate(invalid="ignore"):
        assert (np.abs(rr / r) > p.max_abs_ttci).sum() > 10000  # approaching and braking
    # short radar dropouts: an invalid run of <= 10 samples between valid ones
    edges = np.diff(ok.astype(np.int8))
    falls, rises = np.flatnonzero(edges == -1), np.flatnonzero(edges == 1)
    rises = rises[rises > falls[0]]
    gaps = rises[: len(falls)] - falls[: len(rises)]
    assert (gaps <= 10).sum() > 50
    # lead changes and cut-ins: the range jumps by > 5 m from one valid sample to the next
    both = ok[1:] & ok[:-1]
    both[starts[1:] - 1] = False
    jumps = np.abs(np.diff(r))[both]
    assert (jumps > 5.0).sum() > 50


def test_steady_following_has_natural_thw_spread(default, default_table):
    seg = default_table.segments
    within = []
    for _, a, b, _ in seg:
        thw = default.range_m[a:b] / default.speed_mps[a:b]
        within.append(np.std(np.log(thw)))
    assert np.median(within) > 0.04  # not a constant headway
    teth = default_table.raw[:, 1]
    thw_rms = default_table.raw[:, 0]
    assert (teth[thw_rms > 2.2] == 0).mean() > 0.9  # TETH = 0 far above THW*
    assert (teth > 0).sum() > 20 and (teth == 0).sum() > 20


def test_calibrated_counts_near_the_paper(default_table):
    s = summary(default_table)
    for key, target in PAPER.items():
        assert abs(s[key] - target) <= TOL * target, (key, s[key], target)
    assert s["n_trips"] - s["n_trips_with_stretches"] >= 14  # ~20 trips without any


def test_calibrated_cluster_thw_rms_near_the_paper(default_table):
    c = cluster_segments(default_table)
    for k, (mean, sd) in PAPER_THW_RMS.items():
        assert abs(c.mean_raw[k - 1, 0] - mean) <= TOL * mean, (k, c.mean_raw[k - 1, 0], mean)
        assert abs(c.sd_raw[k - 1, 0] - sd) <= TOL * sd + 0.02, (k, c.sd_raw[k - 1, 0], sd)
    # cluster 1 is the aggressive one: highest TETH and TITH
    assert c.mean_raw[0, 1] == c.mean_raw[:, 1].max() and c.mean_raw[0, 2] == c.mean_raw[:, 2].max()


def test_csv_round_trip_is_exact():
    # Outputs are quantized to the sensor resolution (1 mm, 1 mm/s), which the canonical CSV
    # keeps: training on the embedded default and on its CSV file sees the same numbers.
    small = synthesize(seed=DEFAULT_SEED, n_trips=5, n_drivers=4)
    back = parse_trips_csv(trips_to_csv_bytes(small).decode())
    for name in ("trip_starts", "time_s", "speed_mps", "range_m", "range_rate_mps", "target_valid"):
        assert np.array_equal(getattr(back, name), getattr(small, name), equal_nan=True), name
    assert back.trip_names == small.trip_names and back.driver_of_trip == small.driver_of_trip


def test_bad_arguments():
    with pytest.raises(DsgenError, match="at least one trip"):
        synthesize(n_trips=0)
    with pytest.raises(DsgenError, match="seed"):
        synthesize(seed=-1)


def test_fewer_trips_than_drivers_is_refused():
    # 3 trips cannot have 10 drivers: the generator used to return 3 drivers without a word.
    with pytest.raises(DsgenError, match="10 drivers need at least 10 trips"):
        synthesize(seed=1, n_trips=3, n_drivers=10)
    t = synthesize(seed=1, n_trips=3, n_drivers=3)
    assert t.n_trips == 3 and len(t.drivers) == 3
