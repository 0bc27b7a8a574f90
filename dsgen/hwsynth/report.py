"""The resource report of ``dsgen synth``: per unit counts, the paper's Table 3 beside them.

Every figure here is a **Yosys estimate** (``synth_xilinx`` for the 7-series family after
GHDL's VHDL front end), not a Vivado post-implementation number: Yosys neither places nor
routes, optimizes differently (no retiming, other LUT packing, no cross-boundary constant
folding of ROM contents into logic) and counts one RAMB18E1 per ROM where Vivado may pack
two ROMs into the two ports of one block.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from dsgen.hwsynth.depth import DepthReport
from dsgen.hwsynth.timing import TimingReport

LABEL: str = "Yosys estimates (synth_xilinx -family xc7 after ghdl --synth), not Vivado post-implementation numbers"


@dataclass(frozen=True)
class PaperResources:
    """The paper's Table 3: Vivado post-implementation resources of the three-core accelerator."""

    device: str = "XC7Z045-2FFG900"
    n_cores: int = 3
    lut: int = 13500
    ff: int = 15759
    bram36: int = 15
    dsp48e1: int = 294
    available: Mapping[str, int] = field(
        default_factory=lambda: {"lut": 218600, "ff": 437200, "bram36": 545, "dsp48e1": 900}
    )
    min_period_ns: float = 7.122
    latency_cycles: int = 53

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "source": "paper Table 3 (Vivado post-implementation)",
            "device": self.device,
            "n_cores": self.n_cores,
            "lut": self.lut,
            "ff": self.ff,
            "bram36": self.bram36,
            "dsp48e1": self.dsp48e1,
            "available": dict(self.available),
            "min_period_ns": self.min_period_ns,
            "latency_cycles": self.latency_cycles,
        }


#: The paper's figures (one source of truth).
PAPER_TABLE3 = PaperResources()

#: Columns of the table: (key in ``counts``, heading).
COLUMNS: tuple[tuple[str, str], ...] = (
    ("lut", "LUT"),
    ("ff", "FF"),
    ("dsp48e1", "DSP48E1"),
    ("ramb18e1", "RAMB18E1"),
    ("ramb36e1", "RAMB36E1"),
    ("bram36", "BRAM tiles"),
    ("carry4", "CARRY4"),
)


@dataclass(frozen=True)
class UnitResources:
    """The synthesis of one unit (a core or the top)."""

    name: str
    entity: str
    generics: Mapping[str, str | int]
    counts: Mapping[str, int | float]
    cells: Mapping[str, int]
    depth: DepthReport | None
    fixes: Mapping[str, Any]
    seconds: Mapping[str, float] = field(default_factory=dict)
    timing: TimingReport | None = None

    def to_dict(self, *, timings: bool = False) -> dict[str, Any]:
        """A JSON-ready dict (``timings``: add the tools' wall-clock seconds)."""
        out: dict[str, Any] = {
            "name": self.name,
            "entity": self.entity,
            "generics": dict(self.generics),
            "counts": dict(self.counts),
            "cells": dict(sorted(self.cells.items())),
            "logic_depth": self.depth.to_dict() if self.depth is not None else None,
            "logic_delay": self.timing.to_dict() if self.timing is not None else None,
            "fixes": dict(self.fixes),
        }
        if timings:
            out["seconds"] = {k: round(v, 2) for k, v in self.seconds.items()}
        return out


def _fmt(v: int | float | None) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not v.is_integer():
        return f"{v:,.1f}"
    return f"{int(v):,}"


@dataclass(frozen=True)
class ResourceReport:
    """Resource estimates of an emitted design (see the module doc)."""

    vhdl_dir: str
    arch: str | None
    top: str
    units: tuple[UnitResources, ...]
    tools: Mapping[str, str]
    notes: tuple[str, ...] = ()
    paper: PaperResources = PAPER_TABLE3
    latency_cycles: int | None = None  # start to done (package latency_c)
    initiation_interval: int | None = None  # cycles between accepted vectors (initiation_interval_c)

    @property
    def cores(self) -> tuple[UnitResources, ...]:
        """The per-core units."""
        return tuple(u for u in self.units if u.name.startswith("core "))

    @property
    def top_unit(self) -> UnitResources | None:
        """The whole-top unit, if it was synthesized."""
        for u in self.units:
            if u.name.startswith("top "):
                return u
        return None

    def cores_total(self) -> dict[str, int | float]:
        """Column sums over the cores (what the paper's three-core table compares with)."""
        keys = {k for u in self.cores for k in u.counts}
        return {k: sum(u.counts.get(k, 0) for u in self.cores) for k in sorted(keys)}

    def to_dict(self, *, timings: bool = False) -> dict[str, Any]:
        """A JSON-ready dict; without ``timings`` the same design gives the same bytes."""
        return {
            "label": LABEL,
            "vhdl_dir": self.vhdl_dir,
            "arch": self.arch,
            "top": self.top,
            "latency_cycles": self.latency_cycles,
            "initiation_interval": self.initiation_interval,
            "tools": dict(self.tools),
            "units": [u.to_dict(timings=timings) for u in self.units],
            "cores_total": self.cores_total() if self.cores else None,
            "paper_table3": self.paper.to_dict(),
            "notes": list(self.notes),
        }

    def all_cores(self) -> tuple[str, Mapping[str, int | float]] | None:
        """The figures of the design's cores together: the whole top when it was synthesized,
        else the sum of the cores that ran; with the words saying which."""
        top = self.top_unit
        if top is not None:
            return f"top {self.top}", top.counts
        if self.cores:
            n = len(self.cores)
            return f"sum of {n} core{'s' if n > 1 else ''}", self.cores_total()
        return None

    def text_table(self, *, timings: bool = False) -> str:
        """The human-readable table, the paper's Table 3 in the last row."""
        heads = ["unit"] + [h for _, h in COLUMNS] + ["logic levels", "logic delay ns"]
        rows: list[list[str]] = []
        for u in self.units:
            rows.append(
                [u.name]
                + [_fmt(u.counts.get(k)) for k, _ in COLUMNS]
                + [
                    str(u.depth.levels) if u.depth is not None else "-",
                    f"{u.timing.arrival_ns:.2f}" if u.timing is not None else "-",
                ]
            )
        if len(self.cores) > 1:
            tot = self.cores_total()
            rows.append([f"sum of {len(self.cores)} cores"] + [_fmt(tot.get(k)) for k, _ in COLUMNS] + ["-", "-"])
        p = self.paper
        paper_vals = {"lut": p.lut, "ff": p.ff, "dsp48e1": p.dsp48e1, "bram36": p.bram36}
        rows.append(
            [f"paper Table 3 ({p.n_cores} cores, Vivado)"]
            + [_fmt(paper_vals.get(k)) for k, _ in COLUMNS]
            + ["-", f"{p.min_period_ns} (period)"]
        )
        out = [
            LABEL + ".",
            f"design {self.vhdl_dir} (arch {self.arch or '?'}, top {self.top}); "
            + ", ".join(f"{k} {v}" for k, v in sorted(self.tools.items())),
            "",
            *aligned(heads, rows),
            "",
        ]
        out.append(
            f"paper: {p.device}, post-implementation (Vivado); BRAM tiles = RAMB36E1 + RAMB18E1 / 2 "
            f"(the paper's 'RAM blocks'); paper min. clock period {p.min_period_ns} ns, "
            f"latency {p.latency_cycles} cycles."
        )
        out.append(
            "LUT = LUT1..LUT6 + LUT6_2 + INV cells; FF = all FD* cells (registers packed into DSP48E1 / "
            "RAMB are not counted); logic levels = most primitives (LUT, MUXF7/8, CARRY4, unregistered "
            "DSP48E1) on one path between registers; logic delay = Yosys 'sta' with the xc7 cell delays "
            "(no routing, no setup: a lower bound on the clock period; the paper's figure is Vivado's "
            "post-route minimum period)."
        )
        for u in self.units:
            extra = []
            if u.depth is not None:
                extra.append(f"deepest path {u.depth.describe()}: {u.depth.start} -> {u.depth.end}")
            if u.timing is not None:
                extra.append(f"slowest path {u.timing.describe()}")
            f = u.fixes
            if f:
                extra.append(
                    f"{f.get('signed_multiplies_folded', 0)} signed multiplies folded "
                    f"{f.get('multiply_shapes', {})}, {f.get('block_roms', 0)} ROMs to block RAM "
                    f"{f.get('block_rom_shapes', {})}, {f.get('lut_roms', 0)} left in LUTs "
                    f"{f.get('lut_rom_shapes', {})}, {f.get('case_defaults_restored', 0)} case defaults "
                    "restored"
                )
            if timings and u.seconds:
                extra.append("time " + ", ".join(f"{k} {v:.1f} s" for k, v in u.seconds.items()))
            out.append(f"{u.name}: " + "; ".join(extra))
        for n in self.notes:
            out.append(f"note: {n}")
        return "\n".join(out) + "\n"


def aligned(heads: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """Plain-text table lines: the first column left-aligned, the others right-aligned."""
    widths = [max(len(r[i]) for r in [*rows, heads]) for i in range(len(heads))]

    def line(r: Sequence[str]) -> str:
        return "  ".join(c.ljust(widths[0]) if i == 0 else c.rjust(widths[i]) for i, c in enumerate(r)).rstrip()

    return [line(heads), line(["-" * w for w in widths]), *(line(r) for r in rows)]


def markdown_table(heads: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """The same table as markdown lines."""
    return ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads), *("| " + " | ".join(r) + " |" for r in rows)]


def _per_cycle(ii: int | None) -> str:
    if ii is None:
        return "-"
    return "1" if ii == 1 else f"1/{ii}"


def comparison(
    reports: Sequence[ResourceReport], *, clock_mhz: float = 100.0, extra_rows: Sequence[Sequence[str]] = ()
) -> tuple[list[str], list[list[str]]]:
    """Designs side by side with the paper's Table 3: (headings, rows), one column per design.

    Rows: latency (cycles and ns at *clock_mhz*), results per cycle and per second, then LUT,
    FF, DSP48E1, RAMB18E1 / RAMB36E1, BRAM tiles, logic levels and logic delay of the whole top
    when it was synthesized, else of the sum of the cores that ran (the last row, "figures
    from", says which; the paper's column is its three-core accelerator). ``extra_rows`` (a label and one value per design plus one for the paper) are added.
    """
    p = reports[0].paper if reports else PAPER_TABLE3
    names = [f"arch {r.arch or '?'}" for r in reports]
    if len(set(names)) < len(names):
        names = [f"{n} ({r.vhdl_dir})" for n, r in zip(names, reports)]
    heads = ["", *names, f"paper Table 3 ({p.device})"]
    period_ns = 1e3 / clock_mhz
    figures = [r.all_cores() for r in reports]
    paper_counts: dict[str, int | float] = {"lut": p.lut, "ff": p.ff, "dsp48e1": p.dsp48e1, "bram36": p.bram36}

    def row(label: str, values: Sequence[str], paper: str) -> list[str]:
        return [label, *values, paper]

    def lat(r: ResourceReport, scale: float = 1.0) -> str:
        return "-" if r.latency_cycles is None else _fmt(r.latency_cycles * scale)

    def per_second(ii: int | None) -> str:
        return "-" if ii is None else f"{clock_mhz / ii:,.2f} M"

    rows = [
        row("latency (cycles)", [lat(r) for r in reports], str(p.latency_cycles)),
        row(
            f"latency at {clock_mhz:g} MHz (ns)",
            [lat(r, period_ns) for r in reports],
            _fmt(p.latency_cycles * period_ns),
        ),
        row("results per cycle", [_per_cycle(r.initiation_interval) for r in reports], _per_cycle(p.latency_cycles)),
        row(
            f"results per s at {clock_mhz:g} MHz",
            [per_second(r.initiation_interval) for r in reports],
            per_second(p.latency_cycles),
        ),
    ]
    for key, head in (c for c in COLUMNS if c[0] != "carry4"):  # the paper's Table 3 has no CARRY4 row
        rows.append(row(head, [_fmt(f[1].get(key)) if f else "-" for f in figures], _fmt(paper_counts.get(key))))
    depths = []
    for r in reports:
        ds = [u.depth.levels for u in r.units if u.depth is not None]
        depths.append(str(max(ds)) if ds else "-")
    rows.append(row("logic levels (deepest path)", depths, "-"))
    delays = []
    for r in reports:
        ts = [u.timing.arrival_ns for u in r.units if u.timing is not None]
        delays.append(f"{max(ts):.2f}" if ts else "-")
    rows.append(row("logic delay ns (cells only, no routing)", delays, f"{p.min_period_ns} (post-route period)"))
    rows += [list(x) for x in extra_rows]
    rows.append(row("figures from", [f"Yosys, {f[0]}" if f else "-" for f in figures], "Vivado, post-implementation"))
    return heads, rows


def comparison_text(reports: Sequence[ResourceReport], *, clock_mhz: float = 100.0) -> str:
    """:func:`comparison` as aligned plain text, with the estimate label."""
    heads, rows = comparison(reports, clock_mhz=clock_mhz)
    return "\n".join([f"Architectures side by side ({LABEL}):", "", *aligned(heads, rows)]) + "\n"
