"""The C application on the host (mock AXI + mock vehicle buses) against dsgen.personalize:
the trip replay of the default data, a radar dropout mid-segment, and the fault cases (wrong
spec hash, stuck busy bit, D = 0 on every core), each handled as documented."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.data.csv_io import trips_to_csv_bytes
from dsgen.data.schema import Trips
from dsgen.emit.c_decls import XSTATUS
from dsgen.errors import VerificationError
from dsgen.personalize import parse_log, personalize
from dsgen.verify import c_run

from .test_c_build import Setup, default_setup

pytestmark = pytest.mark.gcc


@pytest.fixture(scope="module")
def setup() -> Setup:
    return default_setup()


def steady_trips(runs_per_trip: list[list[tuple[int, float, int]]], seed: int = 0) -> Trips:
    """10 Hz trips from runs ``(samples, THW s, target_valid)``, rounded like the canonical CSV."""
    rng = np.random.default_rng(seed)
    cols = {k: [] for k in ("t", "v", "r", "rr", "ok")}
    starts = [0]
    for runs in runs_per_trip:
        n = sum(r[0] for r in runs)
        v = 24.0 + rng.normal(0, 0.4, n)
        thw = np.concatenate([np.full(r[0], r[1]) for r in runs]) + rng.normal(0, 0.06, n)
        ok = np.concatenate([np.full(r[0], bool(r[2])) for r in runs])
        cols["t"].append(np.round(np.arange(n) * 0.1, 2))
        cols["v"].append(np.round(v, 3))
        cols["r"].append(np.where(ok, np.round(thw * v, 3), np.nan))
        cols["rr"].append(np.where(ok, np.round(rng.normal(0, 0.2, n), 3), np.nan))
        cols["ok"].append(ok)
        starts.append(starts[-1] + n)
    k = len(runs_per_trip)
    return Trips(
        tuple(f"trip{i}" for i in range(k)),
        tuple(f"drv{i}" for i in range(k)),
        np.array(starts, dtype=np.int64),
        *(np.concatenate(cols[c]) for c in ("t", "v", "r", "rr", "ok")),
    )


def test_trip_replay_of_the_default_data(setup: Setup, tmp_path: Path) -> None:
    rep = c_run.trip_replay(setup.c_dir, setup.spec, setup.model, setup.trips, work=tmp_path, canonical=True)
    assert rep["trip_segments"] > 100 and rep["trip_mismatches"] == 0, rep["first_mismatch"]
    assert rep["identical"]  # the C log is byte-identical to the Python one
    assert rep["pipeline"]["same_segments"] and rep["pipeline"]["max_rel_err"] <= 1e-9
    assert rep["pipeline"]["segments"] == rep["trip_segments"]
    assert rep["thw_sent"] > 0 and rep["drives"] == setup.trips.n_trips


def test_radar_dropout_mid_segment(setup: Setup, tmp_path: Path) -> None:
    # 450 valid samples, a 0.3 s radar dropout, 650 valid: the first stretch is cut at the
    # dropout (one 450-sample segment), the second gives 300 + 350
    trips = steady_trips([[(450, 1.2, 1), (3, 1.2, 0), (650, 1.2, 1)], [(200, 1.0, 1), (1, 1.0, 0), (700, 1.9, 1)]])
    rep = c_run.trip_replay(setup.c_dir, setup.spec, setup.model, trips, work=tmp_path)
    assert rep["trip_mismatches"] == 0 and rep["identical"], rep["first_mismatch"]
    header, rows = parse_log((tmp_path / "c_log.csv").read_text())
    got = [
        (r[header.index("trip_id")], float(r[header.index("start_s")]), int(r[header.index("n_samples")])) for r in rows
    ]
    assert got == [
        ("trip0", 0.0, 450),
        ("trip0", 45.3, 300),
        ("trip0", 75.3, 350),
        ("trip1", 20.1, 300),
        ("trip1", 50.1, 400),
    ]
    # the Python command writes the same log from the same CSV
    from dsgen.commands.sw import personalize_cmd

    log = tmp_path / "cli_log.csv"
    res = CliRunner().invoke(
        personalize_cmd, [str(tmp_path / "trips.csv"), "--model", str(setup.model_path), "--log", str(log)]
    )
    assert res.exit_code == 0, res.output
    assert log.read_text() == (tmp_path / "c_log.csv").read_text()
    assert res.output.splitlines()[:3] == [
        "trip_id,driver_id,segments,last_class,thw_s",
        f"trip0,drv0,3,{rows[2][header.index('class')]},{float(rows[2][header.index('thw_s')]):.3f}",
        f"trip1,drv1,2,{rows[4][header.index('class')]},{float(rows[4][header.index('thw_s')]):.3f}",
    ]


def _write(trips: Trips, path: Path) -> Path:
    path.write_bytes(trips_to_csv_bytes(trips))
    return path


def test_wrong_spec_hash_or_id_is_refused(setup: Setup, tmp_path: Path) -> None:
    csv = _write(steady_trips([[(400, 1.2, 1)]]), tmp_path / "t.csv")
    for flag, what in (("--fault-spec-hash", "SPEC_HASH"), ("--fault-id", "ID register")):
        proc = c_run.run_host_app(setup.c_dir, csv, tmp_path / "log.csv", faults=[flag])
        assert proc.returncode == 1, proc.stderr
        assert what in proc.stderr and "init failed" in proc.stderr
        assert not (tmp_path / "log.csv").exists()  # nothing ran


def test_stuck_busy_times_out_without_hanging(setup: Setup, tmp_path: Path) -> None:
    csv = _write(steady_trips([[(950, 1.2, 1)]]), tmp_path / "t.csv")
    proc = c_run.run_host_app(setup.c_dir, csv, tmp_path / "log.csv", faults=["--fault-stuck-busy"])
    assert proc.returncode == 0, proc.stderr
    header, rows = parse_log((tmp_path / "log.csv").read_text())
    assert len(rows) == 3
    col = {h: i for i, h in enumerate(header)}
    for r in rows:
        assert int(r[col["status"]]) == XSTATUS["XST_TIMEOUT"] and int(r[col["class"]]) == 0
        assert int(r[col["sent"]]) == 0 and int(r[col["n_learned"]]) == 0 and float(r[col["thw_s"]]) == 0.0
    assert "3 classification errors, 0 THW sent" in proc.stderr


def test_d_zero_on_every_core_changes_nothing(setup: Setup, tmp_path: Path) -> None:
    trips = steady_trips([[(1250, 1.1, 1)]])
    csv = _write(trips, tmp_path / "t.csv")
    all_cores = (1 << setup.spec.n_cores) - 1
    proc = c_run.run_host_app(setup.c_dir, csv, tmp_path / "log.csv", faults=["--fault-dz", str(all_cores)])
    assert proc.returncode == 0, proc.stderr
    header, rows = parse_log((tmp_path / "log.csv").read_text())
    col = {h: i for i, h in enumerate(header)}
    assert len(rows) == 4
    for r in rows:
        assert int(r[col["status"]]) == 0 and int(r[col["dz"]]) == all_cores
        assert all(int(r[col[f"y{k + 1}"]]) == 0 for k in range(setup.spec.n_cores))
        assert int(r[col["n_learned"]]) == 0 and int(r[col["sent"]]) == 0
    # D = 0 on core 1 only: the other cores decide, the THW is personalized as usual
    proc = c_run.run_host_app(setup.c_dir, csv, tmp_path / "log1.csv", faults=["--fault-dz", "1"])
    header, rows = parse_log((tmp_path / "log1.csv").read_text())
    expected = personalize(trips, setup.model, setup.spec)
    for r, e in zip(rows, expected.rows):
        assert int(r[col["dz"]]) == 1 and int(r[col["y1"]]) == 0
        ys = [0] + list(e.y[1:])
        assert int(r[col["class"]]) == 1 + int(np.argmax(ys))
        assert int(r[col["n_learned"]]) == e.n_learned


def test_verify_c_report_section(setup: Setup) -> None:
    trips = steady_trips([[(950, 1.0, 1)], [(700, 2.2, 1)]], seed=5)
    rep = c_run.verify_c(
        setup.spec, setup.model, setup.c_dir, vectors=300, trips=trips, exhaustive_sweep=False, build_board=False
    )
    for key in ("vectors", "mismatches", "exhaustive", "trip_segments", "trip_mismatches"):
        assert key in rep
    assert rep["vectors"] == 300 and rep["mismatches"] == 0 and rep["exhaustive"] is None
    assert rep["trip_segments"] == 5 and rep["trip_mismatches"] == 0
    assert rep["faults"] == {
        "id": True,
        "config": True,
        "spec_hash": True,
        "code_range": True,
        "stuck_busy": True,
        "d_zero": True,
        "selftest": True,
    }
    assert rep["integrity"] == [] and rep["modified_files"] == [] and rep["table_entries_checked"] > 0
    assert rep["checks"]["exhaustive"] == "not run (disabled)" and rep["checks"]["board_build"] == "not run (disabled)"
    assert rep["ok"] is True
    assert "0 mismatches" in c_run.summary(rep)
    # the same shape as the VHDL report
    assert rep.passed and rep.first_mismatch is None and rep.to_text() == c_run.summary(rep)
    assert rep.to_dict()["checks"] == rep.checks
    rep.raise_for_failure()
    broken = c_run.CReport(
        {
            **rep.to_dict(),
            "ok": False,
            "checks": {**rep.checks, "trip_replay": "FAIL"},
            "trip_first_mismatch": {"row": 3},
        }
    )
    assert broken.first_mismatch == {"check": "trip_replay", "row": 3}
    with pytest.raises(VerificationError, match="C verification failed: trip_replay"):
        broken.raise_for_failure()


def test_a_folder_of_another_spec_is_refused(setup: Setup) -> None:
    from dsgen.errors import VerificationError
    from dsgen.quantized.build import build_spec
    from dsgen.quantized.options import SpecOptions

    other = build_spec(setup.model.anfis, setup.model.norm_lo, setup.model.norm_hi, SpecOptions(c_bits=16))
    with pytest.raises(VerificationError, match="emitted from spec"):
        c_run.check_emitted_from(setup.c_dir, other, setup.model)
    with pytest.raises(VerificationError, match="emitted from spec"):
        c_run.verify_c(other, setup.model, setup.c_dir, vectors=10)
