"""``ghdl --synth`` of one unit: the netlist GHDL's synthesis gives, and the latches it reports.

The GHDL runner itself (find a backend, analyse, run) is :mod:`dsgen.verify.ghdl`; this is the
synthesis half, used by the tests that prove every entity synthesizes without latches (the
resource flow, :mod:`dsgen.hwsynth.flow`, drives GHDL's Verilog output and Yosys).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

from dsgen.errors import ToolError
from dsgen.verify.ghdl import STD_FLAG, Ghdl, _first_error, _run, analyse

#: Patterns in ``ghdl --synth`` output that reveal an inferred latch.
LATCH_PATTERN = re.compile(r"latch", re.IGNORECASE)


@dataclass(frozen=True)
class SynthResult:
    """Output of ``ghdl --synth`` for one top unit."""

    top: str
    netlist: str
    messages: str

    @property
    def latches(self) -> list[str]:
        """Lines of the messages that mention a latch."""
        return [ln for ln in self.messages.splitlines() if LATCH_PATTERN.search(ln)]


def synthesize(
    ghdl: Ghdl,
    sources: Sequence[Path],
    top: str,
    work_dir: Path,
    *,
    generics: Mapping[str, str | int] | None = None,
    run_dir: Path | None = None,
    timeout: float | None = 600,
) -> SynthResult:
    """Analyse *sources* and run ``ghdl --synth --std=08`` on *top*; raise ToolError if it fails.

    GHDL 2.0 refuses to infer a latch (``latch infered for net ...``) unless ``--latches``
    is given, so a design with a latch fails here; :attr:`SynthResult.latches` also scans the
    messages of a successful run.
    """
    work_dir = Path(work_dir).resolve()
    analyse(ghdl, sources, work_dir)
    return synth_unit(ghdl, top, work_dir, generics=generics, run_dir=run_dir, timeout=timeout)


def synth_unit(
    ghdl: Ghdl,
    top: str,
    work_dir: Path,
    *,
    generics: Mapping[str, str | int] | None = None,
    run_dir: Path | None = None,
    timeout: float | None = 600,
) -> SynthResult:
    """``ghdl --synth --std=08`` on *top*, already analysed into *work_dir* (see :func:`synthesize`)."""
    work_dir = Path(work_dir).resolve()
    cmd = [
        ghdl.exe,
        "--synth",
        STD_FLAG,
        f"--workdir={work_dir}",
        *[f"-g{k}={v}" for k, v in (generics or {}).items()],
        top,
    ]
    proc = _run(cmd, Path(run_dir or work_dir), "synthesis", timeout)
    if proc.returncode != 0:
        raise ToolError(f"ghdl --synth {top} failed: {_first_error(proc.stderr + proc.stdout)}")
    return SynthResult(top=top, netlist=proc.stdout, messages=proc.stderr)
