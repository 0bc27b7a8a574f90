"""Time of ``dsgen verify`` (GHDL): 10k vectors through the three-core accelerator.

Builds the spec of a default-like model (``dsgen.fidelity.trained_like_cores``: 3 inputs x 3
MFs, 3 cores; or ``--model model.json``), emits the VHDL and runs
:func:`dsgen.verify.run.verify_vhdl` (vector generation, compile, the accelerator testbench
split over ``--jobs`` GHDL processes, stage comparison, the AXI testbench; no fidelity sweep).
Prints wall time and the CPU time of the GHDL child processes (robust on a shared machine),
the measured latency, and the machine, as markdown (results: ``benchmarks/vhdl.md``).

    .venv/bin/python benchmarks/bench_verify_vhdl.py [--vectors 10000] [--jobs N] [--model model.json]
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model  # noqa: E402


def _machine() -> str:
    cpu = cpu_model()
    load = " ".join(f"{v:.1f}" for v in os.getloadavg())
    return f"{cpu}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, load average {load}"


def timed_verify(spec, n_vectors: int, jobs: int | None = None):
    """Emit *spec*'s VHDL to a temporary folder and run ``verify_vhdl`` on it.

    Returns ``(report, wall seconds, CPU seconds of the GHDL child processes)``.
    """
    from dsgen.emit.vhdl import emit_vhdl
    from dsgen.verify.run import verify_vhdl

    with tempfile.TemporaryDirectory() as tmp:
        emit_vhdl(spec, Path(tmp) / "vhdl")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.monotonic()
        rep = verify_vhdl(spec, Path(tmp) / "vhdl", n_vectors=n_vectors, jobs=jobs)
        wall = time.monotonic() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return rep, wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vectors", type=int, default=10000)
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--model", type=Path, default=None)
    args = ap.parse_args()

    from dsgen.fidelity import trained_like_cores
    from dsgen.quantized.build import build_spec, spec_from_model
    from dsgen.verify.ghdl import find_ghdl
    from dsgen.verify.run import default_jobs

    if args.model is not None:
        from dsgen.model_file import load_model

        spec = spec_from_model(load_model(args.model))
        what = f"model {args.model}"
    else:
        spec = build_spec(trained_like_cores(), np.zeros(3), np.ones(3))
        what = "trained_like_cores() (3 inputs x 3 MFs, 3 cores)"
    jobs = args.jobs or default_jobs(args.vectors)
    rep, wall, cpu = timed_verify(spec, args.vectors, jobs)
    g = find_ghdl()
    print(f"# dsgen verify (GHDL {g.backend}): {args.vectors} vectors, {spec.n_cores} cores\n")
    print(f"Design: {what}, spec `{spec.spec_hash[:16]}`.\n")
    print(f"Machine: {_machine()}; {g.version}.\n")
    print("| what | value |\n|---|---|")
    print(
        f"| verdict | {'PASS' if rep.passed else 'FAIL'} ({rep.mismatches} mismatches, {rep.axi_operations} AXI ops) |"
    )
    print(f"| latency, measured | {rep.latency_cycles} cycles (spec {rep.latency_expected}) |")
    print(f"| wall time, verify_vhdl total | {wall:.1f} s |")
    print(f"| wall time, simulations | {rep.sim_seconds:.1f} s ({jobs} GHDL processes) |")
    print(f"| CPU time, GHDL processes (compile + simulate) | {cpu:.1f} s |")
    print(f"| CPU per vector (3 cores) | {1000 * cpu / args.vectors:.2f} ms |")
    return 0 if rep.passed else 1


if __name__ == "__main__":
    sys.exit(main())
