"""``dsgen data``: synthesize, validate and convert trip data."""

from __future__ import annotations

from pathlib import Path

import click

from dsgen.commands.common import input_format_from, input_format_options
from dsgen.data.csv_io import read_trips_csv, write_trips_csv


@click.group("data")
def data_group() -> None:
    """Trip data: the synthetic generator, validation and conversion to the canonical CSV."""


@data_group.command("synth")
@click.option("--out", "out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Canonical trip CSV to write.")
@click.option("--seed", type=int, default=None, help="Random seed (default: the embedded default's seed).")
@click.option("--trips", "n_trips", type=click.IntRange(1, 100000), default=48, show_default=True)
@click.option("--drivers", "n_drivers", type=click.IntRange(1, 100000), default=40, show_default=True)
def synth_cmd(out: Path, seed: int | None, n_trips: int, n_drivers: int) -> None:
    """Simulate naturalistic trips at 10 Hz (the embedded default data set)."""
    from dsgen.data.synth import DEFAULT_SEED, synthesize

    trips = synthesize(seed=DEFAULT_SEED if seed is None else seed, n_trips=n_trips, n_drivers=n_drivers)
    write_trips_csv(trips, out)
    click.echo(f"wrote {out}: {trips.n_samples} samples, {trips.n_trips} trips, {len(trips.drivers)} drivers "
               f"({trips.source})")


@data_group.command("validate")
@click.argument("trips_csv", type=click.Path(dir_okay=False, path_type=Path))
@input_format_options
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write the data as a canonical trip CSV (SI units, canonical names).")
def validate_cmd(trips_csv: Path, column_specs, unit_specs, range_rate_sign, delimiter, out: Path | None) -> None:
    """Check a trip CSV against the schema; optionally convert it to the canonical form."""
    trips = read_trips_csv(trips_csv, input_format_from(column_specs, unit_specs, range_rate_sign, delimiter))
    valid = int(trips.target_valid.sum())
    click.echo(f"{trips_csv}: ok, {trips.n_samples} samples, {trips.n_trips} trips, {len(trips.drivers)} drivers, "
               f"radar target valid on {100.0 * valid / max(trips.n_samples, 1):.1f} % of samples")
    if out is not None:
        write_trips_csv(trips, out)
        click.echo(f"wrote {out}")
