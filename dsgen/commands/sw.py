"""``dsgen emit-c`` and ``dsgen personalize``: the software half of dsgen (the PS application).

Thin layers over :func:`dsgen.emit.c.emit_c` and :func:`dsgen.personalize.personalize`.
"""

from __future__ import annotations

from pathlib import Path

import click

from dsgen.commands.common import echo_progress, force_option, input_format_from, input_format_options, spec_option
from dsgen.emit.c_decls import POLL_LIMIT_PER_LATENCY_CYCLE, POLL_LIMIT_RANGE
from dsgen.personalize import DEFAULT_LEARNING_SEGMENTS, LEARNING_SEGMENTS_RANGE
from dsgen.quantized.regmap import DEFAULT_BASE_ADDRESS, address_rule


class _BaseAddress(click.ParamType):
    """An AXI4-Lite base address, decimal or 0x hex, checked by :class:`~dsgen.emit.c_decls.BoardOptions`."""

    name = "ADDRESS"

    def convert(self, value, param, ctx) -> int:
        if isinstance(value, int):
            return value
        try:
            address = int(value, 0)
        except ValueError:
            self.fail(f"{value!r} is not an integer (decimal or 0x hex)", param, ctx)
        from dsgen.emit.c_decls import BoardOptions
        from dsgen.errors import DsgenError

        try:
            BoardOptions(base_address=address)
        except DsgenError as exc:
            self.fail(str(exc), param, ctx)
        return address


_learning_segments_option = click.option(
    "--learning-segments",
    type=click.IntRange(*LEARNING_SEGMENTS_RANGE),
    default=None,
    help=f"Valid classifications of a drive before the first THW is sent (default: {DEFAULT_LEARNING_SEGMENTS}).",
)


@click.command("emit-c")
@click.argument("model_json", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Folder to write the C application into (created if missing).",
)
@spec_option
@_learning_segments_option
@click.option(
    "--poll-limit",
    type=click.IntRange(*POLL_LIMIT_RANGE),
    default=None,
    help=f"STATUS reads before the driver times out (default: {POLL_LIMIT_PER_LATENCY_CYCLE} x the latency in cycles).",
)
@click.option(
    "--base-address",
    type=_BaseAddress(),
    default=None,
    help=f"AXI4-Lite base address of the accelerator in xparameters.h, decimal or 0x hex: {address_rule()}, "
    f"outside the vehicle-bus mailbox's block and the DDR image (default 0x{DEFAULT_BASE_ADDRESS:08X}).",
)
@force_option
def emit_c_cmd(
    model_json: Path,
    out: Path,
    spec_json: Path | None,
    learning_segments: int | None,
    poll_limit: int | None,
    base_address: int | None,
    force: bool,
) -> None:
    """Write the bare-metal C application for MODEL_JSON: AXI driver, vehicle-bus HAL, streaming
    features, THW planes, main loop, host mocks and a Makefile (make host / make target).

    A generic model (inputs other than the driving-style features, e.g. from fis import or
    anfis fit) gets the accelerator's C only: the driver (make target: a bare-metal library),
    the bit-exact C model, the mock AXI layer and the host vector and sweep programs.

    The folder is written whole or not at all; an earlier emission there is replaced whole."""
    from dataclasses import replace

    from dsgen.emit.c import emit_c
    from dsgen.emit.c_decls import BoardOptions, CAppOptions
    from dsgen.errors import DsgenError
    from dsgen.io_util import check_outputs
    from dsgen.model_file import driving_style_problem, load_model
    from dsgen.quantized.resolve import spec_for_model

    check_outputs([model_json, spec_json], folders={"--out": out})
    model = load_model(model_json)
    app = driving_style_problem(model) is None
    if not app and learning_segments is not None:
        raise DsgenError(
            "--learning-segments is an option of the driving-style application; a generic model gets the "
            "accelerator's C only"
        )
    spec = spec_for_model(model, spec_json, model_source=str(model_json))
    opts = CAppOptions()
    if learning_segments is not None:
        opts = replace(opts, learning_segments=learning_segments)
    if poll_limit is not None:
        opts = replace(opts, poll_limit=poll_limit)
    if base_address is not None:
        opts = replace(opts, board=replace(BoardOptions(), base_address=base_address))
    paths = emit_c(spec, model if app else None, out, options=opts, progress=echo_progress, force=force)
    what = "" if app else "; a generic model: the accelerator's C only (driver, C model, mock AXI), no application"
    click.echo(f"wrote {len(paths)} files to {out} (spec {spec.spec_hash[:12]}{what}); build with: make -C {out} host")


@click.command("personalize")
@click.argument("trips_csv", required=False, type=click.Path(path_type=Path))
@click.option(
    "--model",
    "model_json",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="The trained model (model.json).",
)
@click.option(
    "--log",
    "log_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write the classification log (the C host program's format) to this CSV.",
)
@spec_option
@_learning_segments_option
@input_format_options
def personalize_cmd(
    trips_csv: Path | None,
    model_json: Path,
    log_path: Path | None,
    spec_json: Path | None,
    learning_segments: int | None,
    column_specs,
    unit_specs,
    range_rate_sign,
    delimiter,
) -> None:
    """Replay TRIPS_CSV through the PS application's logic in Python: streaming segments,
    bit-accurate classification, personalized THW per drive (one drive per trip).

    Prints one line per trip (segments, last class, THW in force at the end). TRIPS_CSV
    omitted: the embedded synthetic default. For a line-by-line comparison with the C host
    program, give both the same canonical trip CSV.
    """
    from dsgen.io_util import check_outputs
    from dsgen.model_file import load_model, require_driving_style
    from dsgen.personalize import personalize, write_log
    from dsgen.pipeline import load_trips
    from dsgen.quantized.resolve import spec_for_model

    check_outputs([trips_csv, model_json, spec_json], files={"--log": log_path})
    model = load_model(model_json)
    require_driving_style(model, "personalize")
    spec = spec_for_model(model, spec_json, model_source=str(model_json))
    loaded = load_trips(trips_csv, input_format_from(column_specs, unit_specs, range_rate_sign, delimiter))
    result = personalize(loaded.trips, model, spec, learning_segments=learning_segments or DEFAULT_LEARNING_SEGMENTS)
    if log_path is not None:
        write_log(result, log_path)
    trips = loaded.trips
    click.echo("trip_id,driver_id,segments,last_class,thw_s")
    per_trip: dict[str, list] = {}
    for row in result.rows:
        per_trip.setdefault(row.trip_id, []).append(row)
    for k, name in enumerate(trips.trip_names):
        rows = per_trip.get(name, [])
        last = rows[-1].cls if rows else 0
        click.echo(f"{name},{trips.driver_of_trip[k]},{len(rows)},{last},{result.final_thw_s[k]:.3f}")
    click.echo(
        f"# {result.n_drives} drives, {len(result.rows)} segments classified, {result.n_sent} THW values sent"
        + (f"; log {log_path}" if log_path else ""),
        err=True,
    )
    echo_progress(f"personalize: model {model_json}, spec {spec.spec_hash[:12]}")
