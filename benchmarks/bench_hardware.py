"""Yosys resource estimates of the default design beside the paper's Table 3.

Emits the VHDL of a model (``--model model.json``, default: the pipeline's model of the
embedded default data; or ``--vhdl-dir`` an emitted folder) and runs
:func:`dsgen.hwsynth.synthesize_resources` on it: each core and the whole top through
``ghdl --synth --out=verilog`` and Yosys ``synth_xilinx -family xc7``. With ``--traps`` it
also synthesizes core 0 without the two Verilog fixes (signed-multiply fold, block ROM
style) to measure what they change. Prints markdown (the table, the tools, the machine,
the time of each run); ``--write`` saves it (``benchmarks/hardware.md``).

    .venv/bin/python benchmarks/bench_hardware.py [--model model.json | --vhdl-dir DIR]
        [--work-dir DIR] [--jobs 2] [--traps] [--write benchmarks/hardware.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path


def _machine() -> str:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()
    return (f"{cpu}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, "
            f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end of the run")


def _emit(model_path: str | None, out: Path) -> str:
    from dsgen.emit.vhdl import emit_vhdl
    from dsgen.model_file import load_model, save_model
    from dsgen.spec.build import spec_from_model

    if model_path:
        model = load_model(model_path)
        what = f"model {model_path}"
    else:
        from dsgen.pipeline import default_trips, train

        tmp = Path(tempfile.mkdtemp(prefix="dsgen_bench_hw_model_"))
        model = load_model(save_model(train(default_trips()).document, tmp / "model.json"))
        what = "the pipeline's model of the embedded default data"
    spec = spec_from_model(model)
    emit_vhdl(spec, out)
    return f"{what}, spec `{spec.spec_hash[:16]}`"


def _row(name: str, c: dict, levels: str) -> str:
    def f(v):
        return "-" if v is None else (f"{v:,.1f}" if isinstance(v, float) and not float(v).is_integer() else f"{int(v):,}")
    return (f"| {name} | {f(c.get('lut'))} | {f(c.get('ff'))} | {f(c.get('dsp48e1'))} | {f(c.get('ramb18e1'))} "
            f"| {f(c.get('ramb36e1'))} | {f(c.get('bram36'))} | {f(c.get('carry4'))} | {levels} |")


def markdown(report, what: str, trap_units=(), wall: float = 0.0, machine: str = "") -> str:
    from dsgen.hwsynth import LABEL

    p = report.paper
    lines = [
        "# Hardware resource estimates (`benchmarks/bench_hardware.py`)",
        "",
        f"**{LABEL}.** Design: {what}; architecture `{report.arch}`, top `{report.top}`.",
        "",
        f"Tools: {report.tools['ghdl']}; {report.tools['yosys']}. Flow per unit: `ghdl --synth --std=08 "
        "--out=verilog`, the Verilog fixes of `dsgen.hwsynth.verilog_fix`, `synth_xilinx -family xc7 -flatten "
        "-noiopad -noclkbuf`, `stat -json`.",
        "",
        f"Machine: {machine}.",
        "",
        "| unit | LUT | FF | DSP48E1 | RAMB18E1 | RAMB36E1 | BRAM tiles | CARRY4 | logic levels |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for u in report.units:
        lines.append(_row(u.name, u.counts, u.depth.describe() if u.depth else "-"))
    if len(report.cores) > 1:
        lines.append(_row(f"sum of {len(report.cores)} cores", report.cores_total(), "-"))
    lines.append(_row(f"paper Table 3 ({p.n_cores} cores, Vivado, {p.device})",
                      {"lut": p.lut, "ff": p.ff, "dsp48e1": p.dsp48e1, "bram36": p.bram36}, "-"))
    lines += ["", "BRAM tiles = RAMB36E1 + RAMB18E1 / 2 (the paper's \"RAM blocks\"). LUT = LUT1..LUT6 + LUT6_2 + "
              "INV; FF = all FD* cells. Logic levels: most primitives on one register-to-register path "
              "(composition in brackets), a count, not a timing report.", ""]
    lines += ["| unit | GHDL s | Yosys s | depth s | signed products folded | ROMs to block RAM | ROMs left in LUTs "
              "| case defaults restored |",
              "|---|---|---|---|---|---|---|---|"]
    for u in list(report.units) + list(trap_units):
        s, fx = u.seconds, u.fixes
        lines.append(f"| {u.name} | {s.get('ghdl', 0):.1f} | {s.get('yosys', 0):.1f} | {s.get('depth', 0):.1f} "
                     f"| {fx.get('signed_multiplies_folded', 0)} {fx.get('multiply_shapes', {})} "
                     f"| {fx.get('block_roms', 0)} {fx.get('block_rom_shapes', {})} "
                     f"| {fx.get('lut_roms', 0)} {fx.get('lut_rom_shapes', {})} "
                     f"| {fx.get('case_defaults_restored', '-')} |")
    if trap_units:
        lines += ["", "Without the fixes (GHDL's netlist as is):", "",
                  "| unit | LUT | FF | DSP48E1 | RAMB18E1 | RAMB36E1 | BRAM tiles | CARRY4 | logic levels |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for u in trap_units:
            lines.append(_row(u.name, u.counts, u.depth.describe() if u.depth else "-"))
    if report.notes:
        lines += [""] + [f"Note: {n}" for n in report.notes]
    lines += ["", f"Total wall-clock time of the run: {wall / 60:.1f} min.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="model.json (default: train on the embedded default data)")
    ap.add_argument("--vhdl-dir", default=None, help="an emitted VHDL folder (instead of --model)")
    ap.add_argument("--work-dir", default=None, help="keep the intermediate files here")
    ap.add_argument("--jobs", type=int, default=2, help="units synthesized at the same time (default 2)")
    ap.add_argument("--traps", action="store_true", help="also synthesize core 0 without the Verilog fixes")
    ap.add_argument("--write", default=None, help="write the markdown to this file")
    args = ap.parse_args(argv)

    from dsgen.hwsynth import synthesize_resources, synthesize_unit
    from dsgen.hwsynth.design import CORE_GENERIC, read_design
    from dsgen.io_util import atomic_write_text
    from dsgen.progress import to_stderr

    t0 = time.monotonic()
    tmp = Path(tempfile.mkdtemp(prefix="dsgen_bench_hw_"))
    if args.vhdl_dir:
        vhdl_dir = Path(args.vhdl_dir)
        what = f"the emitted folder `{vhdl_dir}`"
    else:
        vhdl_dir = tmp / "vhdl"
        what = _emit(args.model, vhdl_dir)
    work = Path(args.work_dir) if args.work_dir else tmp / "work"
    report = synthesize_resources(vhdl_dir, progress=to_stderr, work_dir=work, jobs=args.jobs)
    traps = []
    if args.traps:
        d = read_design(vhdl_dir)
        to_stderr("bench: core 0 without the Verilog fixes ...")
        traps.append(synthesize_unit(d.sources, d.core_entity, generics={CORE_GENERIC: 0}, run_dir=vhdl_dir,
                                     work_dir=work / "nofix", name="core 0, no fixes", signed_multiplies=False,
                                     block_roms=False, case_defaults=False))
    text = markdown(report, what, traps, time.monotonic() - t0, _machine())
    print(text)
    if args.write:
        atomic_write_text(args.write, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
