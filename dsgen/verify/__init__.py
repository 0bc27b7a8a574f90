"""Verification of the generated hardware against the bit-accurate reference.

``vectors`` (test vectors and expected values), ``ghdl`` (running the simulator),
``compare`` (stage-by-stage comparison), ``report`` (text and JSON), ``run``
(:func:`verify_vhdl`, the ``dsgen verify`` command's API).
"""

from __future__ import annotations

from typing import Any

__all__ = ["verify_vhdl", "VhdlReport"]


def __getattr__(name: str) -> Any:  # lazy: importing dsgen.verify.<module> stays cheap
    if name == "verify_vhdl":
        from dsgen.verify.run import verify_vhdl

        return verify_vhdl
    if name == "VhdlReport":
        from dsgen.verify.report import VhdlReport

        return VhdlReport
    raise AttributeError(name)
