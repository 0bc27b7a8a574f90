"""Benchmark: feature extraction throughput, synthetic-data generation time and calibration.

Measures :func:`dsgen.features.extract_features` on the default synthetic data set replicated
to a few million samples (samples per second, one core), and :func:`dsgen.data.generator.synthesize`
on the default arguments; then records the calibration of the default data set against the
paper (:data:`dsgen.data.generator.CALIBRATION_TARGETS`) and, for honesty, the same numbers for
other seeds. Writes the results with a description of the machine to ``benchmarks/features.md``
(or the path given with ``--out``).

Usage::

    .venv/bin/python benchmarks/bench_features.py [--copies 8] [--repeat 5] [--out benchmarks/features.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from dsgen import __version__
from dsgen.cluster import cluster_segments, stability_ari
from dsgen.data.generator import CALIBRATION_TARGETS, DEFAULT_SEED, synthesize
from dsgen.data.schema import Trips
from dsgen.features import extract_features, summary
from dsgen.io_util import atomic_write_text

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model  # noqa: E402


def replicate(trips: Trips, copies: int) -> Trips:
    """*copies* back-to-back copies of *trips* (trip ids suffixed), as one Trips."""
    n = trips.n_samples
    starts = np.concatenate([trips.trip_starts[:-1] + k * n for k in range(copies)] + [[copies * n]])
    return Trips(
        trip_names=tuple(f"{name}_{k}" for k in range(copies) for name in trips.trip_names),
        driver_of_trip=tuple(d for _ in range(copies) for d in trips.driver_of_trip),
        trip_starts=starts.astype(np.int64),
        time_s=np.tile(trips.time_s, copies),
        speed_mps=np.tile(trips.speed_mps, copies),
        range_m=np.tile(trips.range_m, copies),
        range_rate_mps=np.tile(trips.range_rate_mps, copies),
        target_valid=np.tile(trips.target_valid, copies),
        source=f"{trips.source} x{copies}",
    )


def machine() -> str:
    cpu = cpu_model()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return (
        f"{cpu}, {os.cpu_count()} logical cores, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}; "
        f"load average at start {load[0]:.2f} (the machine is shared)"
    )


def timed(fn, repeat: int) -> tuple[list[float], list[float], object]:
    wall, cpu, out = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return wall, cpu, out


def measure(trips: Trips) -> dict[str, float]:
    """Counts, durations and per-cluster THW_RMS of *trips* (features + k-means, seed 0)."""
    table = extract_features(trips)
    s = summary(table)
    c = cluster_segments(table)
    out = {
        k: s[k] for k in ("n_trips_with_stretches", "n_stretches", "n_segments", "mean_duration_s", "std_duration_s")
    }
    for k in range(c.n_clusters):
        out[f"c{k + 1}_count"] = int(c.count[k])
        out[f"c{k + 1}_mean"] = float(c.mean_raw[k, 0])
        out[f"c{k + 1}_sd"] = float(c.sd_raw[k, 0])
    out["ari"] = stability_ari(table)
    return out


def calibration_section(default: Trips, n_seeds: int) -> list[str]:
    t = CALIBRATION_TARGETS
    m = measure(default)
    rows = [
        (k, t[k], m[k])
        for k in ("n_trips_with_stretches", "n_stretches", "n_segments", "mean_duration_s", "std_duration_s")
    ]
    for k, (mean, sd) in t["thw_rms_by_cluster"].items():
        rows += [
            (f"cluster {k} THW_RMS mean (s)", mean, m[f"c{k}_mean"]),
            (f"cluster {k} THW_RMS sd (s)", sd, m[f"c{k}_sd"]),
        ]
    lines = [
        f"## Calibration of the default data set (seed {DEFAULT_SEED}) against the paper",
        "",
        "| quantity | paper | measured | relative error |",
        "|---|---|---|---|",
    ]
    for name, target, got in rows:
        lines.append(f"| {name} | {target:g} | {got:.3f} | {100 * (got - target) / target:+.1f} % |")
    lines += [
        "",
        f"Cluster sizes (1/2/3): {m['c1_count']}/{m['c2_count']}/{m['c3_count']} (the paper's test split, "
        "Table 2: 6/27/11 of 44). Stability: minimum adjusted Rand index over k-means seeds 0-9 = "
        f"{m['ari']:.3f}.",
        "",
        f"## The same measures for seeds 1-{n_seeds} (not calibrated individually)",
        "",
        "| seed | trips w/ stretches | stretches | segments | dur mean | dur sd | c1 n, THW mean+-sd "
        "| c2 n, THW mean+-sd | c3 n, THW mean+-sd | ARI |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    paper_like = 0
    for seed in range(1, n_seeds + 1):
        r = measure(synthesize(seed=seed))
        cl = " | ".join(f"{r[f'c{k}_count']}, {r[f'c{k}_mean']:.2f}+-{r[f'c{k}_sd']:.2f}" for k in (1, 2, 3))
        lines.append(
            f"| {seed} | {r['n_trips_with_stretches']} | {r['n_stretches']} | {r['n_segments']} | "
            f"{r['mean_duration_s']:.1f} | {r['std_duration_s']:.2f} | {cl} | {r['ari']:.3f} |"
        )
        paper_like += all(
            abs(r[f"c{k}_mean"] - mean) <= 0.15 * mean for k, (mean, _) in t["thw_rms_by_cluster"].items()
        )
    lines += [
        "",
        f"Per-cluster THW_RMS means within 15 % of the paper's for {paper_like} of these {n_seeds} "
        "seeds. The counts stay near the paper's for every seed (the trip mix is stratified), but with "
        "40 drivers the k-means partition is seed-sensitive: often cluster 2 becomes the cautious tail "
        "(THW_RMS near 3 s) and cluster 3 absorbs the rest. Only the default seed is calibrated to the "
        "paper's cluster statistics.",
    ]
    return lines + [""]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--copies", type=int, default=8, help="replications of the default data set")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seeds", type=int, default=10, help="other seeds for the calibration spread")
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("features.md"))
    args = ap.parse_args(argv)

    desc = machine()
    s_wall, s_cpu, base = timed(lambda: synthesize(seed=DEFAULT_SEED), args.repeat)
    big = replicate(base, args.copies)
    extract_features(big)  # warm-up
    f_wall, f_cpu, table = timed(lambda: extract_features(big), args.repeat)
    summ = summary(table)
    rate_best = big.n_samples / min(f_wall)
    rate_median = big.n_samples / statistics.median(f_wall)
    lines = [
        "# Benchmark: feature extraction and synthetic data",
        "",
        f"Script: `benchmarks/bench_features.py --copies {args.copies} --repeat {args.repeat}` (dsgen {__version__}).",
        "",
        f"Machine: {desc}.",
        "",
        "## Feature extraction (`dsgen.features.extract_features`, one process, numpy vectorized)",
        "",
        f"Input: the default synthetic data set ({base.n_samples} samples, {base.n_trips} trips) replicated "
        f"{args.copies} times = {big.n_samples} samples, {big.n_trips} trips; found "
        f"{summ['n_segments']} segments in {summ['n_stretches']} stretches.",
        "",
        "| measure | wall time (s) | CPU time (s) | samples / s (wall) |",
        "|---|---|---|---|",
        f"| best of {args.repeat} | {min(f_wall):.3f} | {min(f_cpu):.3f} | {rate_best / 1e6:.1f} M |",
        f"| median of {args.repeat} | {statistics.median(f_wall):.3f} | {statistics.median(f_cpu):.3f} | "
        f"{rate_median / 1e6:.1f} M |",
        "",
        "Target: at least 5 M samples/s on one core.",
        "",
        "## Synthetic data set (`dsgen.data.generator.synthesize()`, default arguments)",
        "",
        f"{base.n_samples} samples, {base.n_trips} trips.",
        "",
        "| measure | wall time (s) | CPU time (s) |",
        "|---|---|---|",
        f"| best of {args.repeat} | {min(s_wall):.3f} | {min(s_cpu):.3f} |",
        f"| median of {args.repeat} | {statistics.median(s_wall):.3f} | {statistics.median(s_cpu):.3f} |",
        "",
        "Target: well under 1.5 s.",
        "",
    ]
    lines += calibration_section(base, args.seeds)
    atomic_write_text(args.out, "\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
