"""``dsgen synth``: resource estimates of emitted designs with GHDL + Yosys.

A thin layer over :func:`dsgen.hwsynth.synthesize_resources`; with several designs (folders,
or ``--model`` with several ``--arch``) it also prints them side by side
(:func:`dsgen.hwsynth.report.comparison_text`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import click

from dsgen.archs import names as registered_archs
from dsgen.commands.common import arch_option, arch_overrides, arch_param_option, archs_with_param, echo_progress
from dsgen.errors import DsgenError

if TYPE_CHECKING:  # pragma: no cover
    from dsgen.hwsynth.report import ResourceReport
    from dsgen.plots.tradeoff import DesignPoint


def _cores(value: str | None) -> list[int] | None:
    if value is None or value == "all":
        return None
    if value == "none":
        return []
    try:
        return [int(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"{value!r}: expected 'all', 'none' or core numbers like 0,2") from None


def _emit_for_model(
    model_json: Path,
    archs: tuple[str, ...],
    root: Path,
    pipelines: tuple[str, ...] = (),
    interfaces: tuple[str, ...] = (),
    arch_params: tuple[str, ...] = (),
) -> list[Path]:
    """Emit the VHDL of *model_json* for each architecture into ``root/<arch>/vhdl`` (an
    architecture with pipelines once per pipeline of *pipelines*, a deep one into
    ``root/<arch>-deep``; the stream architecture once per bus interface of *interfaces*, an
    AXI4-Stream one into ``root/stream-axis``); each ``--arch-param`` of *arch_params* applies
    to the architectures that have its key (further ``-KEYVALUE`` parts of the folder name)."""
    from dsgen import archs as registry
    from dsgen.emit.vhdl import emit_vhdl
    from dsgen.model_file import load_model
    from dsgen.quantized.build import spec_from_model
    from dsgen.quantized.options import SpecOptions

    model = load_model(model_json)
    with_pipelines = archs_with_param("pipeline")
    out = []
    for arch in archs:
        a = registry.get(arch)
        own = tuple(i for i in arch_params if i.partition("=")[0].strip() in {**a.params, **a.optional_params})
        extra = [i.replace("=", "").replace(" ", "") for i in own if i.partition("=")[0].strip() != "pipeline"]
        for pipeline in (pipelines or ("standard",)) if arch in with_pipelines else ("standard",):
            for interface in (interfaces or ("axilite",)) if arch == "stream" else ("axilite",):
                name = "-".join([arch] + [x for x in (pipeline, interface) if x not in ("standard", "axilite")] + extra)
                d = root / name / "vhdl"
                overrides = arch_overrides(arch, own, pipeline if pipelines else None)
                options = SpecOptions(arch=arch, arch_params=overrides or None, interface=interface)
                spec = spec_from_model(model, options)
                emit_vhdl(spec, d)
                echo_progress(
                    f"synth: emitted arch {arch} ({pipeline}, {interface}) of {model_json} to {d} "
                    f"(spec {spec.spec_hash[:12]})"
                )
                out.append(d)
    return out


def tradeoff_points(reports: Sequence["ResourceReport"], clock_mhz: float = 100.0) -> list["DesignPoint"]:
    """The trade-off plot's points: each synthesized design (whole top, else its cores) at one
    result per initiation interval, and the paper's Table 3 accelerator."""
    from dsgen.hwsynth.report import PAPER_TABLE3
    from dsgen.plots.tradeoff import DesignPoint

    points = []
    for r in reports:
        figures = r.all_cores()
        if figures is None or r.initiation_interval is None:
            echo_progress(f"synth --plot: {r.vhdl_dir} left out (no synthesized unit, or no latency known)")
            continue
        counts = figures[1]
        points.append(
            DesignPoint(
                label=f"arch {r.arch or '?'}",
                results_per_s=clock_mhz * 1e6 / r.initiation_interval,
                lut=counts.get("lut"),
                dsp48e1=counts.get("dsp48e1"),
                note=f"latency {r.latency_cycles} cycles" if r.latency_cycles is not None else "",
            )
        )
    if not points:
        raise DsgenError("--plot: no design has synthesized figures (leave out --no-top or --cores none)")
    p = PAPER_TABLE3
    points.append(
        DesignPoint(
            label=f"paper Table 3 ({p.device})",
            results_per_s=clock_mhz * 1e6 / p.latency_cycles,
            lut=p.lut,
            dsp48e1=p.dsp48e1,
            reference=True,
            note=f"latency {p.latency_cycles} cycles",
        )
    )
    return points


@click.command("synth")
@click.argument("vhdl_dirs", nargs=-1, type=click.Path(file_okay=False, path_type=Path))
@click.option(
    "--model",
    "model_json",
    type=click.Path(dir_okay=False, exists=True, path_type=Path),
    default=None,
    help="Emit this model.json's VHDL for each --arch and synthesize it (instead of VHDL_DIRS).",
)
@arch_option("With --model: the architectures to emit and compare (repeatable; default all)", multiple=True)
@click.option(
    "--json",
    "json_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write the report as JSON (byte-stable: no timings; with several designs a list).",
)
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write the trade-off PNG: LUT and DSP48E1 against results per second at 100 MHz (log scales), "
    "every design beside the paper's Table 3 accelerator.",
)
@click.option(
    "--pipeline",
    "pipelines",
    type=click.Choice(["standard", "deep"]),
    multiple=True,
    help=f"With --model: the pipelines to emit and compare of each architecture that has them "
    f"({', '.join(archs_with_param('pipeline'))}; repeatable; default standard; deep: the faster clock, see "
    "'dsgen emit-vhdl --pipeline').",
)
@click.option(
    "--interface",
    "interfaces",
    type=click.Choice(["axilite", "axis"]),
    multiple=True,
    help="With --model: the stream architecture's bus interfaces to emit and compare (repeatable; default "
    "axilite; axis: the AXI4-Stream top anfis_axis, the column 'arch stream (axis)', see 'dsgen emit-vhdl "
    "--interface').",
)
@arch_param_option("With --model: applied to each --arch that has KEY")
@click.option("--top", default=None, help="Top entity of the whole-design run (default: the architecture's top).")
@click.option(
    "--cores",
    "cores_opt",
    default="all",
    show_default=True,
    help="Cores to synthesize on their own: 'all', 'none' or numbers like 0,2.",
)
@click.option("--no-top", is_flag=True, help="Skip the whole-top synthesis (the longest run).")
@click.option(
    "--jobs",
    type=click.IntRange(1, 64),
    default=1,
    show_default=True,
    help="Units synthesized at the same time (each Yosys run uses one CPU and up to a few GB).",
)
@click.option(
    "--work-dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Keep the intermediate files (emitted VHDL with --model, GHDL Verilog, fixed Verilog, Yosys "
    "scripts, logs, netlists) here.",
)
def synth_cmd(
    vhdl_dirs: tuple[Path, ...],
    model_json: Path | None,
    archs: tuple[str, ...],
    json_path: Path | None,
    plot_path: Path | None,
    pipelines: tuple[str, ...],
    interfaces: tuple[str, ...],
    arch_param_items: tuple[str, ...],
    top: str | None,
    cores_opt: str,
    no_top: bool,
    jobs: int,
    work_dir: Path | None,
) -> None:
    """Estimate the FPGA resources of VHDL_DIRS (folders written by 'dsgen emit-vhdl'), or of
    --model's design for each --arch, with 'ghdl --synth' and Yosys 'synth_xilinx -family xc7':
    LUT, FF, DSP48E1, RAMB18E1/RAMB36E1, CARRY4 and logic levels per core and for the whole top,
    beside the paper's Table 3; several designs are also compared side by side (latency,
    results per cycle, resources). These are Yosys estimates, not Vivado post-implementation
    numbers.

    \b
    dsgen synth --model model.json --jobs 2          # every architecture, compared
    dsgen synth --model model.json --arch paper --arch stream --arch serial --plot tradeoff.png
    dsgen synth --model model.json --interface axilite --interface axis   # + the AXI4-Stream top
    dsgen synth build/vhdl --cores 0 --no-top        # one core of an emitted folder
    """
    import tempfile

    from dsgen.hwsynth import synthesize_resources
    from dsgen.hwsynth.report import comparison_text
    from dsgen.io_util import atomic_write_json, check_outputs

    if model_json is not None and vhdl_dirs:
        raise DsgenError("give VHDL_DIRS or --model, not both")
    if model_json is None and not vhdl_dirs:
        raise DsgenError("nothing to synthesize: give VHDL_DIRS (from 'dsgen emit-vhdl') or --model model.json")
    if archs and model_json is None:
        raise DsgenError("--arch needs --model (an emitted folder already has its architecture)")
    twice = sorted({a for a in archs if archs.count(a) > 1})
    if twice:
        raise DsgenError(f"--arch {twice[0]} given twice: name each architecture once")
    with_pipelines = archs_with_param("pipeline")
    for what, values, takers in (("pipeline", pipelines, with_pipelines), ("interface", interfaces, ("stream",))):
        if values and model_json is None:
            raise DsgenError(f"--{what} needs --model (an emitted folder already has its {what})")
        if values and archs and not set(takers) & set(archs):
            raise DsgenError(
                f"--{what} is an option of the {' and '.join(takers)} architecture: add "
                + " or ".join(f"--arch {t}" for t in takers)
            )
        if len(set(values)) < len(values):
            raise DsgenError(f"--{what} given twice with the same value: name each {what} once")
    if arch_param_items:
        if model_json is None:
            raise DsgenError("--arch-param needs --model (an emitted folder already has its parameters)")
        chosen = archs or registered_archs()
        for item in arch_param_items:
            key = item.partition("=")[0].strip()
            if not set(archs_with_param(key)) & set(chosen):
                from dsgen import archs as registry

                listed = "; ".join(f"{a}: {registry.get(a).describe_params()}" for a in chosen)
                raise DsgenError(f"--arch-param {item}: no --arch has parameter {key!r} ({listed})")
    check_outputs(
        [model_json, *vhdl_dirs], files={"--json": json_path, "--plot": plot_path}, folders={"--work-dir": work_dir}
    )
    with tempfile.TemporaryDirectory(prefix="dsgen-synth-cli-") as tmp:
        root = work_dir if work_dir is not None else Path(tmp)
        dirs = (
            list(vhdl_dirs)
            if model_json is None
            else _emit_for_model(model_json, archs or registered_archs(), root, pipelines, interfaces, arch_param_items)
        )
        reports = []
        for i, d in enumerate(dirs):
            wdir = None
            if work_dir is not None:
                if model_json is not None:
                    wdir = d.parent / "units"
                else:
                    wdir = work_dir if len(dirs) == 1 else work_dir / f"design-{i}"
            reports.append(
                synthesize_resources(
                    d,
                    top=top,
                    progress=echo_progress,
                    cores=_cores(cores_opt),
                    include_top=not no_top,
                    work_dir=wdir,
                    jobs=jobs,
                )
            )
            click.echo(reports[-1].text_table(timings=True))
        if len(reports) > 1:
            click.echo(comparison_text(reports), nl=False)
        if json_path is not None:
            doc = reports[0].to_dict() if len(reports) == 1 else [r.to_dict() for r in reports]
            atomic_write_json(json_path, doc)
            click.echo(f"wrote {json_path}", err=True)
        if plot_path is not None:
            from dsgen.plots.tradeoff import plot_tradeoff

            plot_tradeoff(tradeoff_points(reports), plot_path)
            click.echo(f"wrote {plot_path}", err=True)
