"""Benchmark: trip CSV ingest, dsgen's reader against pyarrow's raw CSV reader, on one core.

Generates a large canonical trip CSV with the synthetic generator (600 trips of 400 drivers,
about 5 M rows, written with the canonical writer) and times, best of 3, pinned to one CPU:

* ``read_trips_csv`` end to end: read, parse with pyarrow, every validation, a Trips object;
* ``pyarrow.csv.read_csv`` alone on the same file (column types given, no validation);
* the pure-Python reader (``csv`` module) that remains the fallback for the files the pyarrow
  path does not take (wrong field counts, malformed quoting, bad UTF-8, empty identifiers ...).

Usage::

    .venv/bin/python benchmarks/bench_csv_read.py           # writes benchmarks/csv_read.md
    .venv/bin/python benchmarks/bench_csv_read.py --quick   # 60 trips, prints only
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv

from dsgen.data import csv_io
from dsgen.data.csv_io import InputFormat, read_text_file, read_trips_csv, write_trips_csv
from dsgen.data.generator import synthesize
from dsgen.io_util import atomic_write_text

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe  # noqa: E402


def best_of(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def pyarrow_raw(path: Path) -> pa.Table:
    types = {"trip_id": pa.string(), "driver_id": pa.string()} | {
        c: pa.float64() for c in ("time_s", "speed_mps", "range_m", "range_rate_mps", "target_valid")
    }
    return pa_csv.read_csv(path, convert_options=pa_csv.ConvertOptions(column_types=types))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="60 trips, print only")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    pa.set_cpu_count(1)
    pa.set_io_thread_count(1)
    n_trips, n_drivers = (60, 40) if args.quick else (600, 400)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "trips.csv"
        write_trips_csv(synthesize(n_trips=n_trips, n_drivers=n_drivers), path)
        size = path.stat().st_size
        trips = read_trips_csv(path)
        n = trips.n_samples
        slow = csv_io._parse_python(read_text_file(path), InputFormat(), source=str(path))
        same = all(
            np.array_equal(getattr(trips, c), getattr(slow, c), equal_nan=c != "target_valid")
            for c in ("trip_starts", "time_s", "speed_mps", "range_m", "range_rate_mps", "target_valid")
        ) and (trips.trip_names, trips.driver_of_trip) == (slow.trip_names, slow.driver_of_trip)
        del slow
        rows = [
            (
                "dsgen `read_trips_csv` (pyarrow + validation, end to end)",
                best_of(lambda: read_trips_csv(path), args.repeat),
            ),
            (
                "`pyarrow.csv.read_csv` raw (typed columns, no validation)",
                best_of(lambda: pyarrow_raw(path), args.repeat),
            ),
            (
                "dsgen pure-Python reader (`csv` module; the fallback)",
                best_of(
                    lambda: csv_io._parse_python(read_text_file(path), InputFormat(), source=str(path)), args.repeat
                ),
            ),
        ]
    lines = [
        "# Trip CSV ingest",
        "",
        f"Machine: {describe()}; pyarrow {pa.__version__}, numpy {np.__version__}.",
        "",
        f"File: `synthesize(n_trips={n_trips}, n_drivers={n_drivers})` written by the canonical writer: "
        f"{n:,} rows, {size / 1e6:.0f} MB. One core (process pinned to one CPU, pyarrow with one thread), "
        f"best of {args.repeat}. Both dsgen paths give identical Trips: {same}.",
        "",
        "| reader | best time | rows/s |",
        "|---|---|---|",
        *(f"| {name} | {t:.3f} s | {n / t / 1e6:.2f} M |" for name, t in rows),
        "",
        "Command: `.venv/bin/python benchmarks/bench_csv_read.py`.",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if not args.quick:
        atomic_write_text(Path(__file__).resolve().parent / "csv_read.md", text)


if __name__ == "__main__":
    main()
