"""``dsgen spec`` and ``dsgen fidelity``: the quantized design spec and its fidelity to the float model."""

from __future__ import annotations

from pathlib import Path

import click

from dsgen.commands.common import arch_option, arch_overrides, arch_param_option, echo_progress, spec_option
from dsgen.commands.hw import check_interface_arch, interface_option, pipeline_option
from dsgen.quantized.options import INT_RANGES, MU_NORMALIZE, SpecOptions

_DEFAULTS = SpecOptions()


def _int_option(name: str, help_text: str):
    """The ``dsgen spec`` option of integer :class:`SpecOptions` field *name*: its range is
    ``INT_RANGES[name]``, the validator's (click shows it in --help and in the refusal)."""
    return click.option(
        f"--{name.replace('_', '-')}", type=click.IntRange(*INT_RANGES[name]), default=None, help=help_text
    )


@click.command("spec")
@click.argument("model_json", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True, help="Spec JSON to write.")
@arch_option("Hardware architecture", default=_DEFAULTS.arch)
@_int_option("input_bits", f"Width of the input codes (default {_DEFAULTS.input_bits}).")
@_int_option("mu_bits", "Width of the MF ROM words (default: derived).")
@click.option(
    "--mu-normalize",
    type=click.Choice(list(MU_NORMALIZE)),
    default=None,
    help=f"Scaling of the MF ROM words (default {_DEFAULTS.mu_normalize}; none = the paper's literal tables).",
)
@_int_option("prod_bits", "Width of the rule-product stages (default: derived).")
@_int_option("c_bits", f"Width of the signed consequents (default {_DEFAULTS.c_bits}).")
@_int_option("y_bits", f"Width of the signed output y (default {_DEFAULTS.y_bits}).")
@pipeline_option("Pipeline (default standard)")
@arch_param_option("Recorded in the spec and its hash")
@interface_option(f"Bus interface of the top (default {_DEFAULTS.interface})")
def spec_cmd(
    model_json: Path,
    out: Path,
    arch: str,
    input_bits,
    mu_bits,
    mu_normalize,
    prod_bits,
    c_bits,
    y_bits,
    pipeline,
    interface,
    arch_param_items,
) -> None:
    """Quantize MODEL_JSON into an immutable, hashed design spec (formats, tables, register map).

    Widths left out are derived by range analysis so nothing can overflow; an override that
    can overflow is refused. Pass the spec to `emit-vhdl --spec` and `verify --spec`.
    """
    from dataclasses import replace

    from dsgen.io_util import check_outputs
    from dsgen.model_file import load_model
    from dsgen.quantized.build import spec_from_model
    from dsgen.quantized.design import save_spec
    from dsgen.quantized.options import SpecOptions

    given = dict(
        arch=arch,
        input_bits=input_bits,
        mu_bits=mu_bits,
        mu_normalize=mu_normalize,
        prod_bits=prod_bits,
        c_bits=c_bits,
        y_bits=y_bits,
        interface=interface,
    )
    check_interface_arch(interface, arch)
    given["arch_params"] = arch_overrides(arch, arch_param_items, pipeline) or None
    options = replace(SpecOptions(), **{k: v for k, v in given.items() if v is not None})
    check_outputs([model_json], files={"--out": out})
    spec = spec_from_model(load_model(model_json), options)
    save_spec(spec, out)
    click.echo(spec.summary())
    click.echo(f"wrote {out} (spec {spec.spec_hash[:12]})")


@click.command("fidelity")
@click.argument("model_json", type=click.Path(dir_okay=False, path_type=Path))
@spec_option
@click.option(
    "--json",
    "json_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write the fidelity figures as JSON.",
)
def fidelity_cmd(model_json: Path, spec_json: Path | None, json_path: Path | None) -> None:
    """Fixed point against floating point over every input code (2^24 for the default model)."""
    from dsgen.errors import VerificationError
    from dsgen.fidelity import fidelity, width_advice
    from dsgen.io_util import atomic_write_json, check_outputs
    from dsgen.model_file import load_model
    from dsgen.quantized.resolve import spec_for_model

    check_outputs([model_json, spec_json], files={"--json": json_path})
    model = load_model(model_json)
    spec = spec_for_model(model, spec_json, model_source=str(model_json))
    report = fidelity(spec, model.anfis, progress=echo_progress, output_ranges=model.output_ranges)
    click.echo(report.summary())
    ok = report.meets()
    click.echo(f"targets ({report.targets_text()}): {'met' if ok else 'NOT met'}")
    if json_path is not None:
        atomic_write_json(json_path, {"spec_hash": spec.spec_hash, **report.to_dict(), "targets_met": ok})
    if not ok:
        raise VerificationError(
            f"the fixed-point design misses the fidelity targets (see above); {width_advice(spec, model.anfis, report)}"
        )
