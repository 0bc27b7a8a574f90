"""dsgen.personalize: the Python twin of the C application (streaming segments, sums in the C's
order, classification, learning period, planes) and its classification log."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dsgen import __version__, reference
from dsgen.anfis.planes import Plane
from dsgen.data.schema import Trips
from dsgen.errors import DsgenError
from dsgen.features import FEATURE_NAMES, Premises, extract_features
from dsgen.fidelity import trained_like_cores
from dsgen.model_file import SCHEMA, SCHEMA_VERSION, model_from_dict
from dsgen.personalize import compare_logs, log_columns, log_text, personalize, plane_thw, stream_segments
from dsgen.quantized.build import spec_from_model

P = Premises()


def make_trips(parts: list[list[tuple[int, float, int]]], *, speed: float = 25.0, seed: int = 0) -> Trips:
    """Trips from runs ``(n_samples, thw_s, valid)``; each inner list is one trip at 10 Hz."""
    rng = np.random.default_rng(seed)
    names, drivers, starts = [], [], [0]
    t_all, v_all, r_all, rr_all, ok_all = [], [], [], [], []
    for k, runs in enumerate(parts):
        n = sum(r[0] for r in runs)
        t = np.round(np.arange(n) * 0.1, 2)
        v = speed + rng.normal(0.0, 0.3, n)
        thw = np.concatenate([np.full(r[0], r[1]) for r in runs]) + rng.normal(0.0, 0.05, n)
        rng_m = thw * v
        rr = rng.normal(0.0, 0.2, n)
        ok = np.concatenate([np.full(r[0], bool(r[2])) for r in runs])
        names.append(f"t{k}")
        drivers.append(f"d{k}")
        starts.append(starts[-1] + n)
        t_all.append(t)
        v_all.append(v)
        r_all.append(np.where(ok, rng_m, np.nan))
        rr_all.append(np.where(ok, rr, np.nan))
        ok_all.append(ok)
    return Trips(
        tuple(names),
        tuple(drivers),
        np.array(starts, dtype=np.int64),
        np.concatenate(t_all),
        np.concatenate(v_all),
        np.concatenate(r_all),
        np.concatenate(rr_all),
        np.concatenate(ok_all),
    )


def fake_model(min_thw: float = 1.0):
    cores = trained_like_cores()
    doc = {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "dsgen_version": __version__,
        "features": {
            "names": list(FEATURE_NAMES),
            "thw_star_s": P.thw_star_s,
            "premises": P.to_dict(),
            "norm_lo": [0.6, 0.0, 0.0],
            "norm_hi": [3.0, 40.0, 12.0],
        },
        "anfis": {"n_inputs": 3, "n_mfs": 3, "clusters": [c.to_dict() for c in cores]},
        "planes": [
            {"coefficients": [0.3 + 0.1 * k, 0.9, -0.6], "points": [[0.0] * 3] * 3, "min_thw_s": min_thw}
            for k in range(3)
        ],
    }
    return model_from_dict(doc)


def c_like_stream(trips: Trips, p: Premises = P) -> list[tuple[int, int, int, tuple[float, float, float]]]:
    """A literal per-sample transcription of templates/c/src_features.c.j2 (the C algorithm)."""
    out = []
    big_p = p.piece_samples

    def empty():
        return [0.0, 0.0, 0.0, 0, None]

    for k in range(trips.n_trips):
        sl = trips.trip_slice(k)
        in_stretch, last_t, n_str = False, 0.0, 0
        cur, held, have = empty(), empty(), False

        def piece(s):
            thw_rms = math.sqrt(s[0] / float(s[3]))
            if not thw_rms <= p.max_thw_rms_s:
                return None
            return (k, s[4], s[3], (thw_rms, p.sample_period_s * s[1], p.sample_period_s * s[2]))

        def end():
            nonlocal in_stretch, n_str, cur, held, have
            res = None
            if have and n_str >= p.min_stretch_samples:
                res = piece([held[0] + cur[0], held[1] + cur[1], held[2] + cur[2], held[3] + cur[3], held[4]])
            in_stretch, n_str, cur, held, have = False, 0, empty(), empty(), False
            return res

        for i in range(sl.start, sl.stop):
            rng, v, rr, ok, t = (
                trips.range_m[i],
                trips.speed_mps[i],
                trips.range_rate_mps[i],
                trips.target_valid[i],
                trips.time_s[i],
            )
            q = bool(ok) and rng <= p.max_range_m and v >= p.min_speed_mps and abs(rr / rng) <= p.max_abs_ttci
            cont = in_stretch and q and (t - last_t) <= p.max_gap_s
            if in_stretch and not cont:
                r = end()
                if r:
                    out.append(r)
            if not q:
                continue
            in_stretch, last_t = True, t
            n_str += 1
            if cur[3] == 0:
                cur[4] = i
            thw = rng / v
            cur[0] += thw * thw
            if 0.0 <= thw <= p.thw_star_s:
                cur[1] += 1.0
                cur[2] += p.thw_star_s - thw
            cur[3] += 1
            if cur[3] == big_p:
                if have:
                    r = piece(held)
                    if r:
                        out.append(r)
                held, have, cur = cur, True, empty()
        if in_stretch:
            r = end()
            if r:
                out.append(r)
    return out


@pytest.mark.parametrize(
    "length, pieces",
    [(299, []), (300, [300]), (599, [599]), (600, [300, 300]), (601, [300, 301]), (905, [300, 300, 305])],
)
def test_split_rule(length, pieces):
    trips = make_trips([[(50, 1.2, 0), (length, 1.2, 1), (50, 1.2, 0)]])
    segs, raw = stream_segments(trips, P)
    assert [int(s[2] - s[1]) for s in segs] == pieces
    assert all(int(s[1]) >= 50 for s in segs)


def test_radar_dropout_mid_segment_ends_the_stretch():
    # 450 valid samples, one dropout sample, 400 valid: two stretches, the first 450 -> one piece
    trips = make_trips([[(450, 1.1, 1), (1, 1.1, 0), (400, 1.1, 1)]])
    segs, _ = stream_segments(trips, P)
    assert [(int(a), int(b)) for _, a, b, _ in segs] == [(0, 450), (451, 851)]


def test_time_gap_ends_the_stretch():
    trips = make_trips([[(700, 1.3, 1)]])
    t = trips.time_s.copy()
    t[400:] += 1.0  # a 1.1 s step between samples 399 and 400
    trips = Trips(
        trips.trip_names,
        trips.driver_of_trip,
        trips.trip_starts,
        t,
        trips.speed_mps,
        trips.range_m,
        trips.range_rate_mps,
        trips.target_valid,
    )
    segs, _ = stream_segments(trips, P)
    # two stretches: 400 samples before the gap, exactly 300 (= min_stretch_samples) after it
    assert [(int(a), int(b)) for _, a, b, _ in segs] == [(0, 400), (400, 700)]
    assert np.array_equal(segs, extract_features(trips, P).segments)


def test_streaming_features_equal_the_pipeline_and_the_c_algorithm():
    trips = make_trips(
        [
            [(40, 1.0, 0), (905, 1.1, 1), (3, 1.0, 0), (640, 2.0, 1)],
            [(310, 0.9, 1), (1, 0.9, 0), (1250, 1.6, 1)],
            [(200, 1.2, 1)],
        ],
        seed=3,
    )
    segs, raw = stream_segments(trips, P)
    table = extract_features(trips, P)
    assert np.array_equal(segs, table.segments)
    np.testing.assert_allclose(raw, table.raw, rtol=1e-12, atol=0)
    c = c_like_stream(trips)
    assert [(k, s, n) for k, s, n, _ in c] == [(int(g[0]), int(g[1]), int(g[2] - g[1])) for g in segs]
    # bit for bit: the vectorized sums follow the C's order exactly
    assert [f for *_, f in c] == [tuple(float(v) for v in r) for r in raw]


def test_thw_rms_drop():
    trips = make_trips([[(400, 5.0, 1), (10, 1.0, 0), (400, 1.2, 1)]], speed=20.0)
    segs, raw = stream_segments(trips, P)
    assert len(segs) == 1 and raw[0, 0] < P.max_thw_rms_s


def test_plane_thw_matches_plane_evaluate():
    plane = Plane(np.array([0.4, 0.8, -0.7]), np.zeros((3, 3)), 1.0)
    d = plane.to_dict()
    for thw, tith in [(1.0, 0.2), (2.5, 0.0), (0.7, 0.9), (1.234567, 0.3333)]:
        assert plane_thw(d, thw, tith) == plane.evaluate(thw, tith)
    assert plane_thw(d, 0.5, 1.0) == 1.0  # saturated at the minimum safe THW


def test_personalize_learning_period_and_planes():
    model = fake_model()
    spec = spec_from_model(model)
    trips = make_trips([[(1500, 1.0, 1)], [(100, 1.0, 1)], [(950, 1.8, 1)]], seed=1)
    res = personalize(trips, model, spec, learning_segments=2)
    assert res.n_drives == 3
    rows = res.rows
    assert [r.trip_id for r in rows] == ["t0"] * 5 + ["t2"] * 3
    assert [r.segment for r in rows] == [0, 1, 2, 3, 4, 0, 1, 2]
    segs, raw = stream_segments(trips, P)
    codes = reference.quantize_inputs(spec, reference.normalize(spec, raw))
    tr = reference.accelerator(spec, codes)
    s_thw = s_tith = 0.0
    for j, r in enumerate(rows):
        if r.segment == 0:
            s_thw = s_tith = 0.0
        assert r.code == tuple(int(v) for v in codes[j]) and r.y == tuple(int(v) for v in tr.y[j])
        assert r.cls == int(tr.cls[j]) and r.status == 0 and r.dz == 0
        s_thw += r.raw[0]
        s_tith += r.norm[2]
        n = r.segment + 1
        assert r.n_learned == n
        assert r.thw_s == plane_thw(model.planes[r.cls - 1], s_thw / n, s_tith / n)
        assert r.sent == (1 if n >= 2 else 0)
    assert res.n_sent == (5 - 1) + (3 - 1)
    assert res.final_thw_s[1] == 0.0 and res.final_thw_s[2] == rows[-1].thw_s


def test_log_text_and_compare():
    model = fake_model()
    trips = make_trips([[(950, 1.1, 1)]], seed=2)
    res = personalize(trips, model, learning_segments=1)
    text = res.log_text()
    header = text.splitlines()[0].split(",")
    assert header == [c.name for c in log_columns(3, 3)]
    assert header[:4] == ["trip_id", "segment", "start_s", "n_samples"]
    assert "thw_rms_s" in header and "q_tith" in header and "y3" in header and header[-1] == "sent"
    same = compare_logs(text, text)
    assert same == {"segments": 3, "actual_segments": 3, "mismatches": 0, "identical": True, "first_mismatch": None}
    # a feature within 1e-9 relative is equal; a different code or class is not
    i_feat, i_code = header.index("teth_s"), header.index("q_thw_rms")
    lines = text.splitlines()
    row = lines[1].split(",")
    row[i_feat] = repr(float(row[i_feat]) * (1 + 1e-12))
    near = "\n".join([lines[0], ",".join(row)] + lines[2:]) + "\n"
    assert compare_logs(text, near)["mismatches"] == 0
    row[i_code] = str(int(row[i_code]) + 1)
    bad = "\n".join([lines[0], ",".join(row)] + lines[2:]) + "\n"
    cmp = compare_logs(text, bad)
    assert cmp["mismatches"] == 1 and cmp["first_mismatch"]["column"] == "q_thw_rms"
    assert compare_logs(text, "\n".join(lines[:-1]) + "\n")["mismatches"] == 1
    assert log_text(res.columns, res.rows) == text


def test_errors():
    model = fake_model()
    trips = make_trips([[(400, 1.0, 1)]])
    with pytest.raises(DsgenError, match="learning_segments"):
        personalize(trips, model, learning_segments=0)
    with pytest.raises(DsgenError, match="features"):
        log_columns(2, 3)
