"""Progress reporting shared by long-running work (training epochs, simulation).

Library functions take an optional ``progress`` callable; the CLI passes one that prints to
stderr. Scripts can pass their own, or nothing for silence.
"""

from __future__ import annotations

import sys
from typing import Callable, Protocol


class Progress(Protocol):
    def __call__(self, message: str) -> None: ...


def silent(message: str) -> None:  # noqa: ARG001 - the null reporter
    """A progress reporter that discards everything."""


def to_stderr(message: str) -> None:
    """A progress reporter that prints one line to stderr."""
    print(message, file=sys.stderr, flush=True)


ProgressFn = Callable[[str], None]
