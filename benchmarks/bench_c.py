"""Host timing of the generated C: three-ANFIS classification and streaming features.

Emits the C application of a model (``--model model.json``, default: the pipeline's model of
the embedded default data), builds it with the generated Makefile (``make host``: gcc -O2,
strict C99) and runs ``build/host/dsgen_bench`` ``--repeat`` times. The program times, in CPU
time (``CLOCK_PROCESS_CPUTIME_ID``, robust on a shared machine):

* ``model``: one classification by the bit-exact three-ANFIS C model (``dsgen_model_run``:
  MF ROM look-ups, rule products, exact N and D, restoring divider, argmax) on random codes;
* ``driver``: one ``Dsgen_Classify`` through the mock AXI layer (FEATURE writes, start,
  STATUS polls, OUTPUT/CLASS reads; the mock runs the model);
* ``feature``: one 10 Hz sample through ``dsgen_features_push`` (premises, streaming sums).

The paper's PC C prototype took 12.45 us per three ANFIS; the goal is <= 0.5 us.
Results and the machine go to ``benchmarks/c.md``; this script prints them as markdown.

    .venv/bin/python benchmarks/bench_c.py [--model model.json] [--iterations 1000000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model  # noqa: E402

PAPER_US = 12.45
GOAL_US = 0.5


def _machine() -> str:
    cpu = cpu_model()
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    load = os.getloadavg()
    return (
        f"{cpu}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, {gcc}, "
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} during the run"
    )


def _model(path: str | None):
    from dsgen.model_file import load_model, save_model

    if path:
        return load_model(path)
    from dsgen.pipeline import default_trips, train

    tmp = Path(tempfile.mkdtemp(prefix="dsgen_bench_c_model_"))
    try:
        return save_model(train(default_trips()).document, tmp / "model.json")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default=None, help="model.json (default: train on the embedded default data)")
    ap.add_argument("--iterations", type=int, default=1_000_000, help="classifications and samples per run")
    ap.add_argument("--repeat", type=int, default=5, help="runs; the table gives min and median")
    args = ap.parse_args(argv)

    from dsgen.emit.c import emit_c, host_program
    from dsgen.quantized.build import spec_from_model
    from dsgen.verify.gcc import build_host

    model = _model(args.model)
    spec = spec_from_model(model)
    out = Path(tempfile.mkdtemp(prefix="dsgen_bench_c_"))
    runs: dict[str, list[float]] = {}
    try:
        emit_c(spec, model, out)
        build_host(out)
        exe = host_program(out, "dsgen_bench")
        for _ in range(args.repeat):
            text = subprocess.run([str(exe), str(args.iterations)], capture_output=True, text=True, check=True).stdout
            for line in text.splitlines():
                key, _, val = line.partition(" ")
                if key.endswith("_ns_per_classification") or key.endswith("_ns_per_sample"):
                    runs.setdefault(key, []).append(float(val))
    finally:
        shutil.rmtree(out, ignore_errors=True)
    rows = {
        "model_ns_per_classification": "three-ANFIS classification, C model",
        "driver_ns_per_classification": "three-ANFIS classification, driver + mock AXI",
        "feature_ns_per_sample": "feature code, per 10 Hz sample",
    }
    print(f"machine: {_machine()}")
    print(
        f"spec {spec.spec_hash[:16]}, {args.iterations} iterations x {args.repeat} runs "
        f"(driver: iterations / 10), CPU time\n"
    )
    print("| what | min | median |")
    print("|---|---|---|")
    for key, label in rows.items():
        v = runs.get(key, [float("nan")])
        print(f"| {label} | {min(v) / 1000:.3f} us | {statistics.median(v) / 1000:.3f} us |")
    best = min(runs["model_ns_per_classification"]) / 1000
    print(
        f"\npaper's PC C prototype: {PAPER_US} us per three ANFIS -> {PAPER_US / best:.0f}x faster; "
        f"goal <= {GOAL_US} us: {'met' if best <= GOAL_US else 'NOT met'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
