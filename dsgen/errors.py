"""User-facing errors.

Anything a user can cause (a bad file, a bad option, data that does not qualify) raises
:class:`DsgenError`. The CLI prints its message as one line and exits non-zero; it never
shows a traceback for it. Programming errors stay ordinary exceptions.
"""

from __future__ import annotations


class DsgenError(Exception):
    """An error caused by user input, reported as one clear line."""

    exit_code: int = 2

    def __init__(self, message: str, *, source: str | None = None, line: int | None = None,
                 column: str | None = None) -> None:
        self.source = source
        self.line = line
        self.column = column
        where = [str(source)] if source is not None else []
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column '{column}'")
        self.bare_message = message
        super().__init__(f"{', '.join(where)}: {message}" if where else message)


class DataError(DsgenError):
    """Input data is malformed or does not satisfy the schema."""


class NoSegmentsError(DsgenError):
    """No steady car-following segment qualifies in the given trips."""


class ModelFileError(DsgenError):
    """A model.json file is malformed or incompatible."""


class SpecError(DsgenError):
    """A design-spec option is invalid (for example a width that can overflow)."""


class ToolError(DsgenError):
    """An external tool (GHDL, gcc, yosys) is missing or failed."""


class VerificationError(DsgenError):
    """Generated hardware or software disagrees with the reference."""

    exit_code = 1
