"""``dsgen synth``: resource estimates of an emitted design with GHDL + Yosys.

A thin layer over :func:`dsgen.hwsynth.synthesize_resources`.
"""

from __future__ import annotations

from pathlib import Path

import click

from dsgen.commands.common import echo_progress


def _cores(value: str | None) -> list[int] | None:
    if value is None or value == "all":
        return None
    if value == "none":
        return []
    try:
        return [int(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"{value!r}: expected 'all', 'none' or core numbers like 0,2") from None


@click.command("synth")
@click.argument("vhdl_dir", type=click.Path(file_okay=False, path_type=Path))
@click.option("--json", "json_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write the report as JSON (byte-stable: no timings).")
@click.option("--top", default=None, help="Top entity of the whole-design run (default: the architecture's top).")
@click.option("--cores", "cores_opt", default="all", show_default=True,
              help="Cores to synthesize on their own: 'all', 'none' or numbers like 0,2.")
@click.option("--no-top", is_flag=True, help="Skip the whole-top synthesis (the longest run).")
@click.option("--jobs", type=click.IntRange(1, 64), default=1, show_default=True,
              help="Units synthesized at the same time (each Yosys run uses one CPU and up to a few GB).")
@click.option("--work-dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Keep the intermediate files (GHDL Verilog, fixed Verilog, Yosys scripts, logs, netlists) here.")
def synth_cmd(vhdl_dir: Path, json_path: Path | None, top: str | None, cores_opt: str, no_top: bool,
              jobs: int, work_dir: Path | None) -> None:
    """Estimate the FPGA resources of VHDL_DIR (a folder written by 'dsgen emit-vhdl') with
    'ghdl --synth' and Yosys 'synth_xilinx -family xc7': LUT, FF, DSP48E1, RAMB18E1/RAMB36E1,
    CARRY4 and logic levels per core and for the whole top, beside the paper's Table 3.
    These are Yosys estimates, not Vivado post-implementation numbers."""
    from dsgen.hwsynth import synthesize_resources
    from dsgen.io_util import atomic_write_json

    report = synthesize_resources(vhdl_dir, top=top, progress=echo_progress, cores=_cores(cores_opt),
                                  include_top=not no_top, work_dir=work_dir, jobs=jobs)
    click.echo(report.text_table(timings=True), nl=False)
    if json_path is not None:
        atomic_write_json(json_path, report.to_dict())
        click.echo(f"wrote {json_path}", err=True)
