"""Options and helpers shared by several commands."""

from __future__ import annotations

from typing import Any, Callable

import click

from dsgen.data.csv_io import InputFormat


def input_format_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``--column``, ``--units``, ``--range-rate-sign`` and ``--delimiter`` to a command."""
    func = click.option("--delimiter", default=",", show_default=True, help="Field separator of the trip CSV.")(func)
    func = click.option(
        "--range-rate-sign", type=click.Choice(["+1", "-1"]), default="+1", show_default=True,
        help="+1 when the file's range rate is lead minus host speed (canonical), -1 when host minus lead.",
    )(func)
    func = click.option(
        "--units", "unit_specs", multiple=True, metavar="QTY=UNIT[,...]",
        help="Units of the file: time=s|ms|us, speed=m/s|km/h|mph|ft/s, range=m|ft|km|yd, range_rate=(speed units). "
             "Example: --units speed=mph,range=ft,range_rate=ft/s",
    )(func)
    func = click.option(
        "--column", "column_specs", multiple=True, metavar="CANONICAL=SOURCE",
        help="Map a canonical column to the file's column name, e.g. --column speed_mps=Speed. "
             "--column target_valid= means the file has none (valid where a range is present).",
    )(func)
    return func


def input_format_from(column_specs: tuple[str, ...], unit_specs: tuple[str, ...], range_rate_sign: str,
                      delimiter: str) -> InputFormat:
    """The :class:`InputFormat` the options of :func:`input_format_options` describe."""
    return InputFormat.from_options(column_specs, unit_specs, int(range_rate_sign), delimiter)


def echo_progress(message: str) -> None:
    """Progress lines go to stderr so stdout stays parseable; a pending Ctrl-C stops here."""
    from dsgen import interrupt

    interrupt.check()
    click.echo(message, err=True)
