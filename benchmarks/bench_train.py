"""Wall time of `dsgen train` on the embedded default data, as a user runs it.

Each run is a fresh process (`.venv/bin/dsgen train --out ...`): Python and JAX start-up,
synthesizing the default data, features, k-means and its stability, the three ANFIS (JAX
compilation included) and the planes. Writes benchmarks/train.md.

    .venv/bin/python benchmarks/bench_train.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe  # noqa: E402

from dsgen import __version__  # noqa: E402
from dsgen.io_util import atomic_write_text  # noqa: E402

HERE = Path(__file__).resolve().parent
GOAL_S = 10.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    dsgen = Path(sys.executable).with_name("dsgen")
    machine = describe()
    walls: list[float] = []
    cpus: list[float] = []
    metrics = {}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "model.json"
        for _ in range(args.repeat):
            import resource

            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([str(dsgen), "train", "--out", str(out)], check=True, capture_output=True)
            walls.append(time.perf_counter() - t0)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus.append((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))
        metrics = json.loads(out.read_text())["metrics"]
    lines = [
        "# Benchmark: `dsgen train` on the embedded default data",
        "",
        f"Script: `benchmarks/bench_train.py --repeat {args.repeat}` (dsgen {__version__}); each run is a new "
        "process, so Python start-up, imports and JAX compilation are included.",
        "",
        f"Machine: {machine}.",
        "",
        "| measure | wall time (s) | CPU time (s) |",
        "|---|---|---|",
        f"| best of {args.repeat} | {min(walls):.2f} | {min(cpus):.2f} |",
        f"| median of {args.repeat} | {statistics.median(walls):.2f} | {statistics.median(cpus):.2f} |",
        "",
        f"Goal: within {GOAL_S:g} s wall on a 2-core machine. Result of the run: test accuracy "
        f"{100 * metrics['test_accuracy']:.2f} %, confusion matrix {metrics['confusion_matrix']}.",
    ]
    atomic_write_text(HERE / "train.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
