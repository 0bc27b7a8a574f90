"""The result of a C verification run (:func:`dsgen.verify.c_run.verify_c`), shaped as
:class:`dsgen.verify.report.VhdlReport`: ``passed``, ``first_mismatch``, ``checks``,
``to_text``, ``to_dict`` (the JSON report's ``c`` section) and ``raise_for_failure``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterator, Mapping

from dsgen.errors import VerificationError


@dataclass(frozen=True, eq=False)
class CReport(Mapping[str, Any]):
    """Everything :func:`~dsgen.verify.c_run.verify_c` found.

    The fields of the JSON section are also readable by key (``report["vectors"]``): host and
    target builds, the integrity findings, the driver-path vectors and their first mismatch,
    the exhaustive sweep, the trip replay, the driver checks and ``checks`` (every check with
    ``pass``, ``FAIL`` or ``not run (why)``).
    """

    data: Mapping[str, Any]

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.data)

    def __len__(self) -> int:
        return len(self.data)

    @property
    def checks(self) -> dict[str, str]:
        return dict(self.data.get("checks", {}))

    @property
    def passed(self) -> bool:
        """True when no check that ran failed."""
        return bool(self.data.get("ok"))

    @property
    def first_mismatch(self) -> dict[str, Any] | None:
        """The first difference, in check order: an emitted file, a driver-path vector, a
        sweep code, a trip-log row (None if all agree)."""
        integ = self.data.get("integrity") or []
        if integ:
            return {"check": "integrity", **integ[0]}
        for check, key in (("driver_vectors", "first_mismatch"), ("trip_replay", "trip_first_mismatch")):
            if self.data.get(key):
                return {"check": check, **dict(self.data[key])}
        ex = self.data.get("exhaustive") or {}
        if ex.get("first_mismatch"):
            return {"check": "exhaustive", **dict(ex["first_mismatch"])}
        return None

    def to_dict(self) -> dict[str, Any]:
        """The JSON report's ``c`` section."""
        return dict(self.data)

    def to_text(self) -> str:
        """A few lines of text."""
        from dsgen.verify.c_run import summary

        return summary(dict(self.data))

    def raise_for_failure(self) -> None:
        """Raise :class:`VerificationError` (exit code 1) unless :attr:`passed`."""
        if self.passed:
            return
        failed = [k for k, v in self.checks.items() if v.startswith("FAIL")]
        first = self.first_mismatch
        raise VerificationError("C verification failed: " + ", ".join(failed) + (f"; first: {first}" if first else ""))
