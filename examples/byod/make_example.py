"""Regenerate ``my_trips.csv``: a small CSV as real logging tools write it.

Three windows of the synthetic default data (each around a steady car-following stretch),
re-expressed in other column names and units: time in milliseconds, speed in mph, range in
feet, range rate in ft/s with the opposite sign (host minus lead), and no target-valid
column (the radar range is simply empty while no target is tracked).

    .venv/bin/python examples/byod/make_example.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dsgen.data.generator import synthesize
from dsgen.features import Premises, find_stretches
from dsgen.io_util import atomic_write_text

HERE = Path(__file__).resolve().parent
WINDOW_S = 150.0
N_WINDOWS = 3


def main() -> None:
    trips = synthesize()
    stretches = find_stretches(trips, Premises())
    rows = ["Trip,Driver,Timestamp_ms,VehicleSpeed_mph,RadarRange_ft,RadarRangeRate_fps"]
    used: set[int] = set()
    picked = 0
    for trip, start, stop in stretches.tolist():
        if trip in used:
            continue
        used.add(trip)
        half = int(WINDOW_S / 0.1 / 2)
        mid = (start + stop) // 2
        sl = trips.trip_slice(trip)
        lo, hi = max(sl.start, mid - half), min(sl.stop, mid + half)
        t_ms = np.rint((trips.time_s[lo:hi] - trips.time_s[lo]) * 1000).astype(int)
        mph = trips.speed_mps[lo:hi] / 0.44704
        ft = trips.range_m[lo:hi] / 0.3048
        fps = -trips.range_rate_mps[lo:hi] / 0.3048
        for i in range(hi - lo):
            r = "" if np.isnan(ft[i]) else f"{ft[i]:.2f}"
            rr = "" if np.isnan(fps[i]) else f"{fps[i]:.2f}"
            rows.append(f"drive-{picked + 1:02d},{trips.driver_of_trip[trip]},{t_ms[i]},{mph[i]:.3f},{r},{rr}")
        picked += 1
        if picked == N_WINDOWS:
            break
    atomic_write_text(HERE / "my_trips.csv", "\n".join(rows) + "\n")
    print(f"wrote {HERE / 'my_trips.csv'}: {len(rows) - 1} rows, {picked} drives")


if __name__ == "__main__":
    main()
