"""``dsgen data``: synthesize, validate and convert trip data."""

from __future__ import annotations

from pathlib import Path

import click

from dsgen.cluster import SEED_RANGE
from dsgen.commands.common import input_format_from, input_format_options
from dsgen.data.csv_io import InputFormat, read_trips_csv, write_trips_csv
from dsgen.data.sampling import count_gaps
from dsgen.data.schema import GAP_PERIODS, SAMPLE_PERIOD_S, Trips


@click.group("data")
def data_group() -> None:
    """Trip data: the synthetic generator, validation and conversion to the canonical CSV."""


@data_group.command("synth")
@click.option(
    "--out", "out", type=click.Path(dir_okay=False, path_type=Path), required=True, help="Canonical trip CSV to write."
)
@click.option(
    "--seed", type=click.IntRange(*SEED_RANGE), default=None, help="Random seed (default: the embedded default's seed)."
)
@click.option("--trips", "n_trips", type=click.IntRange(1, 100000), default=48, show_default=True)
@click.option(
    "--drivers",
    "n_drivers",
    type=click.IntRange(1, 100000),
    default=40,
    show_default=True,
    help="Drivers; at most --trips (every driver drives at least one trip).",
)
def synth_cmd(out: Path, seed: int | None, n_trips: int, n_drivers: int) -> None:
    """Simulate naturalistic trips at 10 Hz (the embedded default data set)."""
    from dsgen.data.generator import DEFAULT_SEED, synthesize
    from dsgen.io_util import check_outputs

    check_outputs([], files={"--out": out})
    trips = synthesize(seed=DEFAULT_SEED if seed is None else seed, n_trips=n_trips, n_drivers=n_drivers)
    write_trips_csv(trips, out)
    click.echo(
        f"wrote {out}: {trips.n_samples} samples, {trips.n_trips} trips, {len(trips.drivers)} drivers ({trips.source})"
    )


@data_group.command("validate")
@click.argument("trips_csv", type=click.Path(dir_okay=False, path_type=Path))
@input_format_options
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write the data as a canonical trip CSV (SI units, canonical names).",
)
def validate_cmd(trips_csv: Path, column_specs, unit_specs, range_rate_sign, delimiter, out: Path | None) -> None:
    """Check a trip CSV against the schema; optionally convert it to the canonical form."""
    from dsgen.io_util import check_outputs

    check_outputs([trips_csv], files={"--out": out})
    fmt = input_format_from(column_specs, unit_specs, range_rate_sign, delimiter)
    trips = read_trips_csv(trips_csv, fmt)
    valid = int(trips.target_valid.sum())
    click.echo(
        f"{trips_csv}: ok, {trips.n_samples} samples, {trips.n_trips} trips, {len(trips.drivers)} drivers, "
        f"radar target valid on {100.0 * valid / max(trips.n_samples, 1):.1f} % of samples"
    )
    click.echo(_timing_line(trips, fmt))
    if out is not None:
        write_trips_csv(trips, out)
        click.echo(f"wrote {out}")


def _hz(period_s: float) -> str:
    return f"{period_s:g} s ({1.0 / period_s:g} Hz)"


def _timing_line(trips: Trips, fmt: InputFormat) -> str:
    """How the trips are sampled: the period (or what was resampled from what), and the gaps."""
    gaps = count_gaps(trips)
    gap_text = f"{gaps} time gap{'' if gaps == 1 else 's'} longer than {GAP_PERIODS * SAMPLE_PERIOD_S:g} s"
    if not fmt.resamples:
        return f"sample period {_hz(SAMPLE_PERIOD_S)}, {gap_text}"
    origin = "each trip's measured period" if fmt.sample_period_s is None else _hz(fmt.sample_period_s)
    return f"resampled from {origin} onto the {_hz(SAMPLE_PERIOD_S)} grid, {gap_text}"
