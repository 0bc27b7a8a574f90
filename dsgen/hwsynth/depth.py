"""Logic depth between registers of a netlist mapped to Xilinx 7-series primitives.

The figure is Vivado's *logic levels*: along a combinational path, every primitive counts
one level (LUT1..LUT6, INV, MUXF7, MUXF8, CARRY4, a DSP48E1 crossed without registers);
routing and the primitives' delays are not modelled (it is a count, not a timing report).
Paths start at a flip-flop output (``FD*``), a block RAM output, a DSP48E1 output register
(``PREG = 1``) or a module input, and end at a flip-flop, block RAM or registered DSP48E1
input, or a module output. A DSP48E1 input is registered when its ``AREG`` / ``BREG`` /
``CREG`` / ``DREG`` (or, for A, B and D, ``MREG``) parameter is set; a path through an
unregistered DSP48E1 counts it once.

:func:`logic_depth` reads the ``write_json`` netlist of one flattened module.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Mapping

#: Cell types that hold state: paths end at their inputs and start at their outputs.
SEQUENTIAL_PREFIXES: tuple[str, ...] = ("FD", "RAMB", "SRL", "LDCE", "LDPE")
#: Cells that pass a signal without logic (clock and I/O buffers): 0 levels.
BUFFER_TYPES: frozenset[str] = frozenset({"BUFG", "BUFGCTRL", "BUFH", "IBUF", "OBUF", "IOBUF", "OBUFT", "IBUFG"})
#: Combinational primitives counted one level each (others are counted too, and listed as unknown).
KNOWN_COMBINATIONAL: frozenset[str] = frozenset(
    {"LUT1", "LUT2", "LUT3", "LUT4", "LUT5", "LUT6", "LUT6_2", "INV", "MUXF7", "MUXF8", "CARRY4", "DSP48E1"}
)

_DSP_INPUT_REG = {
    "A": ("AREG", "MREG"),
    "ACIN": ("AREG", "MREG"),
    "B": ("BREG", "MREG"),
    "BCIN": ("BREG", "MREG"),
    "D": ("DREG", "MREG"),
    "C": ("CREG",),
    "PCIN": (),
    "CARRYIN": ("CARRYINREG",),
}
_DSP_CONTROL_PREFIXES = ("CE", "RST", "CLK", "OPMODE", "ALUMODE", "INMODE", "CARRYINSEL")


@dataclass(frozen=True)
class DepthReport:
    """The deepest combinational path of a netlist (see the module doc)."""

    levels: int
    composition: dict[str, int]
    start: str
    end: str
    unknown_cells: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "levels": self.levels,
            "composition": dict(sorted(self.composition.items())),
            "start": self.start,
            "end": self.end,
            "unknown_cells": list(self.unknown_cells),
        }

    def describe(self) -> str:
        """``"7 (CARRY4 3, LUT6 4)"``."""
        parts = ", ".join(f"{k} {v}" for k, v in sorted(self.composition.items()))
        return f"{self.levels} ({parts})" if parts else str(self.levels)


def _param_int(value: Any) -> int:
    """A Yosys JSON parameter (binary string or int) as an int."""
    if isinstance(value, int):
        return value
    text = str(value).strip()
    if re.fullmatch(r"[01xz]+", text):
        return int(text.replace("x", "0").replace("z", "0"), 2)
    try:
        return int(text)
    except ValueError:
        return 0


def _is_sequential(ctype: str) -> bool:
    return ctype.startswith(SEQUENTIAL_PREFIXES)


def _dsp_port_reg(port: str, params: Mapping[str, Any]) -> str:
    """How input *port* of a DSP48E1 is registered: ``"own"`` (its input register, or a
    control pin), ``"later"`` (the M or P register: the path crosses part of the DSP and ends
    inside it, one level) or ``"none"`` (the path goes through to P)."""
    if port.startswith(_DSP_CONTROL_PREFIXES):
        return "own"  # control pins: registered or static here; not a data path
    regs = _DSP_INPUT_REG.get(port)
    if regs is None:
        return "none"
    if regs and _param_int(params.get(regs[0], 0)) > 0:
        return "own"
    if any(_param_int(params.get(r, 0)) > 0 for r in regs[1:]) or _param_int(params.get("PREG", 0)) > 0:
        return "later"
    return "none"


def _dsp_output_registered(params: Mapping[str, Any]) -> bool:
    return _param_int(params.get("PREG", 0)) > 0


def logic_depth(module: Mapping[str, Any]) -> DepthReport:
    """The logic levels of *module* (one module of Yosys ``write_json`` output, flattened)."""
    cells: Mapping[str, Any] = module.get("cells", {})
    ports: Mapping[str, Any] = module.get("ports", {})
    driver: dict[Any, tuple[str, str]] = {}
    unknown: set[str] = set()
    for name, c in cells.items():
        dirs = c.get("port_directions", {})
        for port, bits in c.get("connections", {}).items():
            if dirs.get(port) == "output":
                for b in bits:
                    if isinstance(b, int):
                        driver[b] = (name, port)
        t = c["type"]
        if not (_is_sequential(t) or t in BUFFER_TYPES or t in KNOWN_COMBINATIONAL):
            unknown.add(t)

    # level of a cell output = levels of the path ending at it; memoized, iterative DFS
    level: dict[str, int] = {}
    best_in: dict[str, Any] = {}  # cell -> input bit of its deepest input (for the path)
    on_stack: set[str] = set()

    def cell_inputs(name: str) -> list[Any]:
        c = cells[name]
        dirs = c.get("port_directions", {})
        t = c["type"]
        out: list[Any] = []
        for port, bits in c.get("connections", {}).items():
            if dirs.get(port) != "input":
                continue
            if t == "DSP48E1" and _dsp_port_reg(port, c.get("parameters", {})) != "none":
                continue
            out.extend(b for b in bits if isinstance(b, int))
        return out

    def is_start(name: str) -> bool:
        c = cells[name]
        t = c["type"]
        if _is_sequential(t):
            return True
        return t == "DSP48E1" and _dsp_output_registered(c.get("parameters", {}))

    def own_levels(name: str) -> int:
        return 0 if cells[name]["type"] in BUFFER_TYPES else 1

    def bit_level(b: Any) -> int:
        d = driver.get(b)
        if d is None:
            return 0  # module input or constant
        return level[d[0]]

    def resolve(root: str) -> None:
        stack: list[tuple[str, int]] = [(root, 0)]
        while stack:
            name, state = stack.pop()
            if name in level:
                continue
            if is_start(name):
                level[name] = 0
                continue
            ins = cell_inputs(name)
            if state == 0:
                on_stack.add(name)
                stack.append((name, 1))
                for b in ins:
                    d = driver.get(b)
                    if d is None or d[0] in level:
                        continue
                    if d[0] in on_stack:
                        raise ValueError(f"combinational loop through cell {d[0]}")
                    stack.append((d[0], 0))
            else:
                on_stack.discard(name)
                deepest, arg = 0, None
                for b in ins:
                    lv = bit_level(b)
                    if arg is None or lv > deepest:
                        deepest, arg = lv, b
                level[name] = deepest + own_levels(name)
                best_in[name] = arg

    for name in cells:
        resolve(name)

    # endpoints: inputs of sequential cells and registered DSP inputs, and module outputs
    worst, worst_bit, worst_end, worst_extra = -1, None, "(none)", 0
    worst_at: tuple[str, str] | None = None
    for name, c in cells.items():
        t = c["type"]
        dirs = c.get("port_directions", {})
        seq = _is_sequential(t)
        for port, bits in c.get("connections", {}).items():
            if dirs.get(port) != "input":
                continue
            extra = 0
            if t == "DSP48E1":
                how = _dsp_port_reg(port, c.get("parameters", {}))
                if how == "none":
                    continue
                extra = 1 if how == "later" else 0
            elif not seq:
                continue
            for b in bits:
                if isinstance(b, int) and bit_level(b) + extra > worst:
                    worst, worst_bit, worst_extra = bit_level(b) + extra, b, extra
                    worst_at = (name, port)
    for pname, p in ports.items():
        if p.get("direction") in ("output", "inout"):
            for b in p.get("bits", []):
                if isinstance(b, int) and bit_level(b) > worst:
                    worst, worst_bit, worst_end = bit_level(b), b, f"output {pname}"
                    worst_at = None
    if worst < 0:
        return DepthReport(levels=0, composition={}, start="(none)", end="(none)", unknown_cells=tuple(sorted(unknown)))

    names: dict[Any, str] = {}
    for nname, nd in sorted(module.get("netnames", {}).items(), key=lambda kv: (len(kv[0]), kv[0])):
        if nd.get("hide_name", 0):
            continue
        for i, b in enumerate(nd.get("bits", [])):
            if isinstance(b, int) and b not in names:
                names[b] = f"{nname}[{i}]" if len(nd.get("bits", [])) > 1 else nname

    def label(cell: str) -> str:
        c = cells[cell]
        dirs = c.get("port_directions", {})
        for port, bits in sorted(c.get("connections", {}).items()):
            if dirs.get(port) == "output":
                for b in bits:
                    if b in names:
                        return f"{c['type']} {names[b]}"
        return f"{c['type']} {cell}"

    if worst_at is not None:
        worst_end = f"{label(worst_at[0])} ({worst_at[1]})"

    # walk the deepest path back to its start
    comp: dict[str, int] = {"DSP48E1": worst_extra} if worst_extra else {}
    b = worst_bit
    start = "input or constant"
    while b is not None:
        d = driver.get(b)
        if d is None:
            break
        name = d[0]
        t = cells[name]["type"]
        if is_start(name):
            start = label(name)
            break
        if own_levels(name):
            comp[t] = comp.get(t, 0) + 1
        b = best_in.get(name)
    return DepthReport(levels=worst, composition=comp, start=start, end=worst_end, unknown_cells=tuple(sorted(unknown)))
