"""The examples stay runnable and in sync with the generator."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from dsgen.data.csv_io import InputFormat, read_trips_csv
from dsgen.features import extract_features

ROOT = Path(__file__).resolve().parents[2]
BYOD = ROOT / "examples" / "byod"

#: The mapping examples/byod/run.sh and examples/README.md give on the command line.
BYOD_FORMAT = InputFormat.from_options(
    [
        "trip_id=Trip",
        "driver_id=Driver",
        "time_s=Timestamp_ms",
        "speed_mps=VehicleSpeed_mph",
        "range_m=RadarRange_ft",
        "range_rate_mps=RadarRangeRate_fps",
        "target_valid=",
    ],
    ["time=ms,speed=mph,range=ft,range_rate=ft/s"],
    range_rate_sign=-1,
)


def test_byod_csv_maps_onto_the_schema_and_has_segments():
    trips = read_trips_csv(BYOD / "my_trips.csv", BYOD_FORMAT)
    assert trips.n_trips == 3
    assert 20 / 3.6 < float(trips.speed_mps.max()) < 45  # mph converted to m/s
    table = extract_features(trips)
    assert len(table.raw) >= 3


def test_byod_csv_is_what_make_example_writes(tmp_path):
    committed = (BYOD / "my_trips.csv").read_bytes()
    script = (
        (BYOD / "make_example.py")
        .read_text()
        .replace("HERE = Path(__file__).resolve().parent", f"HERE = Path({str(tmp_path)!r})")
    )
    (tmp_path / "make.py").write_text(script)
    subprocess.run([sys.executable, str(tmp_path / "make.py")], check=True, capture_output=True)
    assert (tmp_path / "my_trips.csv").read_bytes() == committed


def test_run_sh_uses_the_same_mapping_and_scripts_parse():
    run = (BYOD / "run.sh").read_text()
    for opt in (
        "--column trip_id=Trip",
        "--column target_valid=",
        "--range-rate-sign -1",
        "--units time=ms,speed=mph,range=ft,range_rate=ft/s",
    ):
        assert opt in run
    for sh in (ROOT / "examples" / "paper_pipeline.sh", BYOD / "run.sh"):
        subprocess.run(["bash", "-n", str(sh)], check=True)
