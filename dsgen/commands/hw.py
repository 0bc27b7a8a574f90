"""``dsgen emit-vhdl`` and ``dsgen verify``: the hardware half of dsgen.

Thin layers over :func:`dsgen.emit.vhdl.emit_vhdl` and :func:`dsgen.verify.run.verify_vhdl`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

import click

from dsgen.cluster import SEED_RANGE
from dsgen.commands.common import (
    arch_option,
    arch_overrides,
    arch_param_option,
    archs_with_param,
    check_spec_params,
    echo_progress,
    force_option,
    spec_option,
)

if TYPE_CHECKING:  # pragma: no cover
    from dsgen.model_file import TrainedModel
    from dsgen.quantized.design import DesignSpec


def interface_option(when: str) -> Callable[..., Any]:
    """``--interface``: the top's bus interface (recorded in the spec, so in its hash)."""
    return click.option(
        "--interface",
        type=click.Choice(["axilite", "axis"]),
        default=None,
        help=f"{when}: axilite, the AXI4-Lite top anfis_axi; axis, the AXI4-Stream top anfis_axis (S_AXIS feature "
        "codes, M_AXIS results, TVALID/TREADY backpressure, an AXI4-Lite control port; --arch stream).",
    )


def check_interface_arch(interface: str | None, arch: str) -> None:
    """Refuse ``--interface axis`` with an *arch* that does not take a vector every cycle, naming
    the architectures that do (:class:`~dsgen.errors.SpecError`, one line)."""
    from dsgen import archs
    from dsgen.errors import SpecError
    from dsgen.quantized.design import check_interface

    if interface != "axis":
        return

    def takes_axis(name: str) -> bool:
        try:
            check_interface("axis", name)
        except SpecError:
            return False
        return True

    if not takes_axis(arch):
        ok = " or ".join(f"--arch {a}" for a in archs.names() if takes_axis(a))
        raise SpecError(f"--interface axis needs {ok} (a vector every cycle), not --arch {arch}")


def pipeline_option(when: str) -> Callable[..., Any]:
    """``--pipeline``: the stream architecture's pipeline depth (``deep``: recorded in the spec)."""
    from dsgen.archs.stream import PIPELINES

    deep_on = ", ".join(f"--arch {a}" for a in archs_with_param("pipeline"))
    return click.option(
        "--pipeline",
        type=click.Choice(list(PIPELINES)),
        default=None,
        help=f"{when}: standard, or deep ({deep_on}): the ROM words registered, two registers per DSP product "
        "(M, P), adder trees of fan-in 2 and one quotient bit per divider register: a faster clock for more cycles.",
    )


def _spec(
    model: "TrainedModel",
    spec_json: Path | None,
    model_json: Path,
    arch: str | None,
    interface: str | None,
    pipeline: str | None = None,
    arch_params: Sequence[str] = (),
) -> "DesignSpec":
    """The spec of the command: read from --spec (its interface and architecture parameters
    must be --interface's, --pipeline's and --arch-param's when given) or built with the default
    options for --arch, --interface, --pipeline and --arch-param (:func:`arch_overrides`)."""
    from dsgen.errors import SpecError
    from dsgen.quantized.resolve import spec_for_model

    if spec_json is None:
        overrides = arch_overrides(arch or "paper", arch_params, pipeline)
        check_interface_arch(interface, arch or "paper")
        if interface not in (None, "axilite") or overrides:
            from dsgen.quantized.build import spec_from_model
            from dsgen.quantized.options import SpecOptions

            return spec_from_model(
                model,
                SpecOptions(arch=arch or "paper", interface=interface or "axilite", arch_params=overrides or None),
            )
    spec = spec_for_model(model, spec_json, model_source=str(model_json), arch=arch)
    if interface is not None and spec.interface != interface:
        raise SpecError(
            f"--interface {interface} given, but the spec is for interface {spec.interface}", source=str(spec_json)
        )
    if spec_json is not None:
        check_spec_params(
            spec.arch_params, spec.arch, arch_overrides(spec.arch, arch_params, pipeline), source=str(spec_json)
        )
    return spec


@click.command("emit-vhdl")
@click.argument("model_json", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Folder to write the VHDL into (created if missing).",
)
@spec_option
@click.option("--design", default="dsgen", show_default=True, help="Design name: the package is <design>_pkg.")
@arch_option("Architecture when no --spec is given (default paper)")
@interface_option("Bus interface of the top when no --spec is given (default axilite)")
@pipeline_option("Pipeline when no --spec is given (default standard)")
@arch_param_option("When no --spec is given (with --spec: must be the spec's)")
@force_option
def emit_vhdl_cmd(
    model_json: Path,
    out: Path,
    spec_json: Path | None,
    design: str,
    arch: str | None,
    interface: str | None,
    pipeline: str | None,
    arch_param_items: tuple[str, ...],
    force: bool,
) -> None:
    """Write the VHDL of MODEL_JSON: package, cores, AXI4-Lite top (anfis_axi), ROM init files,
    testbenches and a SHA-256 manifest. Compile order: sources.f (then tb_sources.f).

    The folder is written whole or not at all; an earlier emission there is replaced whole."""
    from dsgen.emit.vhdl import design_templates, emit_vhdl
    from dsgen.io_util import check_not_input
    from dsgen.model_file import load_model

    check_not_input(out, (model_json, spec_json), folder=True)
    spec = _spec(load_model(model_json), spec_json, model_json, arch, interface, pipeline, arch_param_items)
    paths = emit_vhdl(spec, out, design=design, force=force)
    click.echo(
        f"wrote {len(paths)} files to {out} (spec {spec.spec_hash[:12]}, arch {spec.arch}, "
        f"top {design_templates(spec).top}, "
        f"latency {spec.latency_cycles} cycles)"
    )


@click.command("verify")
@click.argument("model_json", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--vhdl",
    "vhdl_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="The folder written by 'dsgen emit-vhdl' for this model: simulate it with GHDL.",
)
@click.option(
    "--c",
    "c_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="The folder written by 'dsgen emit-c' for this model: build it with gcc and run it.",
)
@spec_option
@click.option(
    "--vectors",
    "n_vectors",
    type=click.IntRange(1, 10_000_000),
    default=10000,
    show_default=True,
    help="Test vectors (corner codes, smallest-D inputs, MF centres, then seeded random), the same for GHDL and the C.",
)
@click.option(
    "--seed", type=click.IntRange(*SEED_RANGE), default=0, show_default=True, help="Seed of the random vectors."
)
@click.option(
    "--json",
    "json_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write (or update) the 'vhdl' and 'c' sections of this JSON report.",
)
@click.option(
    "--wave",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Waveform of the accelerator testbench: FILE.vcd (VCD) or FILE.ghw (GHW).",
)
@click.option(
    "--jobs", type=click.IntRange(1, 64), default=None, help="Simulator processes (default: one per CPU, at most 2)."
)
@click.option("--no-fidelity", is_flag=True, help="Skip the fidelity sweep against the float model.")
@click.option(
    "--netlist",
    is_flag=True,
    help="Also synthesize the --vhdl folder's accelerator as 'dsgen synth' does (GHDL + Yosys xc7) and simulate "
    "the mapped netlist (--netlist-sim) on the first --netlist-vectors of the same vectors (slow: minutes).",
)
@click.option(
    "--netlist-sim",
    type=click.Choice(["icarus", "verilator"]),
    default="icarus",
    show_default=True,
    help="Netlist simulator: icarus (Icarus Verilog, four-state: an x/z bit fails; seconds to compile, "
    "slow per vector on a large netlist) or verilator (two-state, minutes to compile a large netlist, "
    "then far faster per vector: the default model's netlists, benchmarks/netlist.md).",
)
@click.option(
    "--netlist-vectors",
    type=click.IntRange(1, 10_000_000),
    default=200,
    show_default=True,
    help="Vectors through the netlist simulation (the first ones of --vectors; at most that many).",
)
@click.option(
    "--cosim",
    is_flag=True,
    help="Also co-simulate: the --c folder's driver and application linked into the GHDL simulation of the --vhdl "
    "folder's AXI4-Lite top (VHPIDIRECT): --cosim-vectors classifications, the trip replay, init against the real "
    "ID/SPEC_HASH registers, a driver of another spec refused, stuck-busy and SLVERR fault knobs.",
)
@click.option(
    "--cosim-vectors",
    type=click.IntRange(1, 10_000_000),
    default=None,
    help="Classifications through the co-simulation (the first ones of the verify vectors; default: --vectors). "
    "About 0.3 ms of wall time per bus transaction (docs/cosim.md).",
)
@arch_option("Architecture when no --spec is given (default: the one recorded in the --vhdl folder, else paper)")
@interface_option(
    "Bus interface when no --spec is given (default: the one recorded in the --vhdl folder, else axilite)"
)
@pipeline_option("Pipeline when no --spec is given (default: the one recorded in the --vhdl folder, else standard)")
@arch_param_option("When no --spec is given (with --spec: must be the spec's)")
def verify_cmd(
    model_json: Path,
    vhdl_dir: Path | None,
    c_dir: Path | None,
    spec_json: Path | None,
    n_vectors: int,
    seed: int,
    json_path: Path | None,
    wave: Path | None,
    jobs: int | None,
    no_fidelity: bool,
    netlist: bool,
    netlist_vectors: int,
    netlist_sim: str,
    cosim: bool,
    cosim_vectors: int | None,
    arch: str | None,
    interface: str | None,
    pipeline: str | None,
    arch_param_items: tuple[str, ...],
) -> None:
    """Verify the generated hardware (--vhdl) and software (--c) against the bit-accurate reference.

    --vhdl: simulate with GHDL and compare every stage (mu, w, f of a first-order design, N, D,
    y, dz, class, latency); drive the AXI4-Lite top with a bus-functional model. --c: build the
    C on the host and for the ARM target, run the driver path over the mock AXI layer on the
    same vectors, sweep every input code through the C model and check the fault cases; replay
    the default trips through a driving-style model's application (a generic model's folder,
    the accelerator's C alone: the bare-metal driver library's symbols are checked instead).
    --cosim (a driving-style model): the same driver and application against the simulated
    AXI4-Lite top (docs/cosim.md). Exit 1 on any mismatch.
    """
    from dsgen.errors import DsgenError, VerificationError
    from dsgen.model_file import load_model
    from dsgen.verify.report import write_json_section
    from dsgen.verify.vectors import make_vectors

    if vhdl_dir is None and c_dir is None:
        raise DsgenError("nothing to verify: give --vhdl DIR (from emit-vhdl) and/or --c DIR (from emit-c)")
    if netlist and vhdl_dir is None:
        raise DsgenError("--netlist simulates the synthesized --vhdl folder: give --vhdl DIR")
    if cosim and (vhdl_dir is None or c_dir is None):
        raise DsgenError("--cosim links the --c folder's programs into the simulation of the --vhdl folder: give both")
    if netlist:
        from dsgen.hwsynth.netlist_sim import find_tools

        find_tools(netlist_sim)  # a missing GHDL, Yosys or simulator is named before any long run
    from dsgen.io_util import check_outputs

    check_outputs([model_json, spec_json, vhdl_dir, c_dir], files={"--json": json_path, "--wave": wave})
    model = load_model(model_json)
    if cosim:
        from dsgen.model_file import require_driving_style

        require_driving_style(model, "verify --cosim")  # it replays the trips through the application
    if arch is None and spec_json is None and vhdl_dir is not None:
        from dsgen.verify.run import emitted_arch

        arch = emitted_arch(vhdl_dir)
    if interface is None and spec_json is None and vhdl_dir is not None:
        from dsgen.emit.folder_info import read_folder_info

        try:
            interface = str(read_folder_info(vhdl_dir, "vhdl").get("interface", "axilite"))
        except DsgenError:
            interface = None  # not an emitted folder: verify_vhdl names the problem
    given_pipeline = any(item.partition("=")[0].strip() == "pipeline" for item in arch_param_items)
    if pipeline is None and not given_pipeline and spec_json is None and vhdl_dir is not None:
        from dsgen.emit.folder_info import read_folder_info

        try:
            pipeline = str(read_folder_info(vhdl_dir, "vhdl").get("pipeline", "standard"))
        except DsgenError:
            pipeline = None
    spec = _spec(model, spec_json, model_json, arch, interface, pipeline, arch_param_items)
    origin = f"the spec {spec_json}" if spec_json is not None else f"the model {model_json}"
    failed: list[str] = []
    if vhdl_dir is not None:
        from dsgen.verify.run import verify_vhdl

        report = verify_vhdl(
            spec,
            vhdl_dir,
            n_vectors=n_vectors,
            seed=seed,
            wave=wave,
            progress=echo_progress,
            cores=None if no_fidelity else model.anfis,
            jobs=jobs,
            spec_origin=origin,
        )
        if netlist:
            import dataclasses

            from dsgen.hwsynth.netlist_sim import verify_netlist
            from dsgen.verify.netlist import first_vectors

            nl_report = verify_netlist(
                spec,
                vhdl_dir,
                vectors=first_vectors(spec, make_vectors(spec, n_vectors, seed=seed), netlist_vectors),
                progress=echo_progress,
                simulator=netlist_sim,
            )
            report = dataclasses.replace(report, netlist=nl_report.to_dict())
        click.echo(report.to_text())
        if json_path is not None:
            write_json_section(json_path, "vhdl", report.to_dict())
        try:
            report.raise_for_failure()
        except VerificationError as exc:
            failed.append(str(exc))
    if c_dir is not None:
        from dsgen.verify.c_run import verify_c

        c_report = verify_c(
            spec, model, c_dir, vectors=make_vectors(spec, n_vectors, seed=seed), progress=echo_progress
        )
        click.echo(c_report.to_text())
        if json_path is not None:
            write_json_section(json_path, "c", c_report.to_dict())
        try:
            c_report.raise_for_failure()
        except VerificationError as exc:
            failed.append(f"{exc} (see the C lines above)")
    if cosim and vhdl_dir is not None and c_dir is not None:
        from dsgen.verify.cosim import cosim_section

        cosim_text, cosim_report = cosim_section(
            spec, model, vhdl_dir, c_dir, min(n_vectors, cosim_vectors or n_vectors), seed, echo_progress
        )
        click.echo(cosim_text)
        if json_path is not None:
            write_json_section(json_path, "cosim", cosim_report)
        if not cosim_report["ok"]:
            failed.append("co-simulation failed (see the cosim lines above)")
    if json_path is not None:
        click.echo(f"wrote {json_path}")
    if failed:
        raise VerificationError("; ".join(failed))
    click.echo(
        "verification passed: "
        + " and ".join(
            n
            for n, d in (
                ("VHDL (GHDL)", vhdl_dir),
                (f"netlist (Yosys, {'iverilog' if netlist_sim == 'icarus' else netlist_sim})", netlist or None),
                ("C (gcc)", c_dir),
                ("C driver with the RTL (co-simulation)", cosim or None),
            )
            if d is not None
        )
        + " bit-exact"
    )
