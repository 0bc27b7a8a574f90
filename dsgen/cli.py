"""The ``dsgen`` command line: a thin layer over the Python API (parse, call, print)."""

from __future__ import annotations

import sys

import click

from dsgen import __version__
from dsgen.errors import DsgenError


class _Group(click.Group):
    """A click group that turns :class:`DsgenError` into one line on stderr and an exit code."""

    def invoke(self, ctx: click.Context):  # type: ignore[override]
        try:
            return super().invoke(ctx)
        except DsgenError as exc:
            click.echo(f"error: {exc}", err=True)
            ctx.exit(exc.exit_code)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="dsgen")
def cli() -> None:
    """dsgen: driving-style sensor generator for a personalized ACC on a Xilinx Zynq.

    From naturalistic trips to steady car-following features, k-means driving styles,
    JAX-trained ANFIS classifiers, parametric VHDL and bare-metal C, verified bit for bit.
    """


def main() -> None:
    """Console-script entry point."""
    cli(prog_name="dsgen")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
