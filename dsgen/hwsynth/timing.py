"""Logic delay of a mapped netlist: Yosys ``sta`` with the 7-series cell timing models.

Yosys ships Vivado-derived delays for the xc7 primitives as ``specify`` blocks in
``+/xilinx/cells_sim.v`` (LUT1..LUT6, MUXF7/8, CARRY4, the flip-flops, DSP48E1 and RAMB18E1 /
RAMB36E1 with their register settings). :func:`logic_delay` reads a unit's ``write_json``
netlist with those models and runs ``sta``: the latest arrival time over all register inputs,
the path that reaches it, cell by cell (``sta`` also counts nets nothing reads, such as the unused
outputs of a carry chain, as end points: such a path is marked ``unconnected``; it is at most a
carry-chain step longer than the real one). It is the **cell delay only**: no routing (on a 7-series
part routing is often as much again), no clock skew, no setup time. So it is a lower bound on
the clock period (an upper bound on Fmax), not a Vivado timing report; it still tells where the
long paths are and compares architectures on the same scale.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dsgen.errors import ToolError
from dsgen.hwsynth.yosys import Yosys, run_yosys

#: The cell library with ``specify`` timing, as a Yosys share path.
CELL_TIMING_LIBRARY: str = "+/xilinx/cells_sim.v"

_LATEST = re.compile(r"^Latest arrival time in '([^']+)' is (\d+):\s*$", re.M)
_STEP = re.compile(r"^\s+(\d+)\s+(.+?)\s+\(([^()]+)\)\s*$")


@dataclass(frozen=True)
class TimingReport:
    """The latest arrival (ps, cell delays only) and its path, from the start to the end point."""

    arrival_ps: int
    path: tuple[tuple[int, str, str], ...]  # (arrival ps, cell, "TYPE.arc" or "<primary input>")
    unconnected_end: bool = False  # the path ends at a net nothing reads (an unused carry output)

    @property
    def arrival_ns(self) -> float:
        """The arrival in ns."""
        return self.arrival_ps / 1000.0

    def cells(self) -> list[str]:
        """The cell types crossed (``TYPE.in->out`` arcs), start to end, e.g. ``["RAMB18E1", "DSP48E1"]``."""
        return [arc.split(".", 1)[0] for _, _, arc in self.path if "->" in arc]

    @property
    def endpoint(self) -> str:
        """The pin the path ends at (``"DSP48E1.A"``, ``"FDRE.D"``), ``"unconnected"`` or ``""``."""
        if self.unconnected_end:
            return "unconnected"
        return self.path[-1][2] if self.path and "->" not in self.path[-1][2] else ""

    def describe(self) -> str:
        """``"5.53 ns: RAMB18E1 -> DSP48E1 -> DSP48E1.A"`` (a run of one cell type as ``CARRY4 x8``)."""
        runs: list[list[Any]] = []
        for c in self.cells():
            if runs and runs[-1][0] == c:
                runs[-1][1] += 1
            else:
                runs.append([c, 1])
        chain = [c if n == 1 else f"{c} x{n}" for c, n in runs] + ([self.endpoint] if self.endpoint else [])
        return f"{self.arrival_ns:.2f} ns: " + " -> ".join(chain) if chain else f"{self.arrival_ns:.2f} ns"

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "arrival_ps": self.arrival_ps,
            "unconnected_end": self.unconnected_end,
            "path": [{"arrival_ps": t, "cell": c, "arc": a} for t, c, a in self.path],
        }


def parse_sta_log(text: str, top: str, *, source: str = "yosys sta") -> TimingReport:
    """The :class:`TimingReport` of module *top* in the log of a Yosys ``sta`` run."""
    for m in _LATEST.finditer(text):
        if m.group(1).lstrip("\\") != top.lstrip("\\"):
            continue
        steps: list[tuple[int, str, str]] = []
        dangling = False
        for line in text[m.end() :].splitlines()[1:]:
            if not line.strip():
                break
            dangling = dangling or "does not terminate in a recognised endpoint" in line
            s = _STEP.match(line)
            if s:
                steps.append((int(s.group(1)), s.group(2), s.group(3)))
        return TimingReport(arrival_ps=int(m.group(2)), path=tuple(reversed(steps)), unconnected_end=dangling)
    raise ToolError(f"{source}: no 'Latest arrival time' for module {top!r}")


def logic_delay(
    yosys: Yosys, netlist_json: str | Path, top: str, work_dir: str | Path, name: str, *, timeout: float | None = 1800
) -> TimingReport:
    """Run ``sta`` on module *top* of *netlist_json* (see the module doc); log ``<name>.log``."""
    wdir = Path(work_dir)
    script = (
        "\n".join(
            [
                f"read_json {Path(netlist_json).resolve()}",
                f"read_verilog -lib -specify -overwrite {CELL_TIMING_LIBRARY}",
                f"hierarchy -top {top}",
                "sta",
            ]
        )
        + "\n"
    )
    run_yosys(yosys, script, wdir, name, timeout=timeout)
    log = wdir / f"{name}.log"
    return parse_sta_log(log.read_text(encoding="utf-8", errors="replace"), top, source=str(log))
