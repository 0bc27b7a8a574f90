"""Rewrites of GHDL's Verilog netlist that make Yosys count like Vivado would.

``ghdl --synth --out=verilog`` (GHDL 2.0) writes a netlist in a small, regular dialect: one
operator per ``assign``, tagged with a comment (``// smul``, ``// sext``, ``// uext``,
``// memory``, ``// mem_rd``). Two of its habits make Yosys 0.23 ``synth_xilinx`` report
resources a Vivado run would not use:

* **signed multiplies.** ``signed(a) * signed(b)`` is written as an *unsigned* multiply of
  the operands sign-extended to the product width, ``{{16{a[15]}}, a} * {{16{b[15]}}, b}``.
  Yosys cannot narrow a sign-extended operand of an unsigned ``$mul`` and maps a 32 x 32
  multiplier: 3 DSP48E1 (and a few LUTs) for a 16 x 16 product. :func:`fold_signed_multiplies`
  rewrites each such product as ``$signed(a) * $signed(b)``: the same value (both operands are
  sign-extended to the product width and the product is truncated to it, exactly as before),
  but a signed ``$mul`` of the true widths, which maps to one DSP48E1 when it fits 25 x 18.
  Operands written as zero extensions (``{17'b0, x}``, an unsigned VHDL product, which GHDL
  also tags ``smul``) become ``$signed({1'b0, x})`` in a mixed product and are left alone
  when neither operand is sign-extended (Yosys narrows zero extensions itself).
* **ROM style.** GHDL drops VHDL ``rom_style`` attributes, so a 256-word ROM lands in LUTs.
  :func:`mark_block_roms` puts ``(* rom_style = "block" *)`` on the read-only memories with a
  clocked read port and at least ``min_depth`` words (the only ones a block RAM can hold);
  small or asynchronously read tables stay in LUTs.

:func:`find_pragma_comments` lists VHDL comments that GHDL reads as synthesis pragmas
(``-- synthesis ...``, ``-- pragma ...``, ``-- synopsys ...``): a comment that merely starts
with the word "Synthesis" can switch translation off or fail the synthesis.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

#: Fewest words of a ROM mapped to block RAM by :func:`mark_block_roms` (a RAMB18E1 holds
#: 512 x 36 .. 16k x 1; smaller tables are cheaper in LUTs, as Vivado also decides).
DEFAULT_BLOCK_ROM_MIN_DEPTH: int = 64

_OPERAND = r"\w+|\d+'b[01]+"
_CONST = re.compile(r"(?P<n>\d+)'b(?P<bits>[01]+)$")
_SMUL = re.compile(rf"^(?P<ind>\s*)assign (?P<y>\w+) = (?P<a>{_OPERAND}) \* (?P<b>{_OPERAND});\s*//\s*smul[^\n]*$", re.M)
_SEXT = re.compile(r"^\s*assign (?P<y>\w+) = \{\{(?P<n>\d+)\{(?P<src>\w+)\[(?P<msb>\d+)\]\}\}, (?P=src)\};\s*//\s*sext\s*$",
                   re.M)
_UEXT = re.compile(r"^\s*assign (?P<y>\w+) = \{(?P<n>\d+)'b0, (?P<src>\w+)\};\s*//\s*uext\s*$", re.M)
_DECL = re.compile(r"^\s*(?:wire|reg|input|output)\s*(?:signed\s*)?(?:\[(?P<msb>\d+):(?P<lsb>\d+)\])?\s*(?P<name>\w+)\s*[;,)]",
                   re.M)
_PORT = re.compile(r"^\s*\(?\s*(?:input|output)\s+(?:\[(?P<msb>\d+):(?P<lsb>\d+)\]\s*)?(?P<name>\w+)\s*[,)]", re.M)
_MEMORY = re.compile(r"^(?P<ind>\s*)reg \[(?P<msb>\d+):(?P<lsb>\d+)\] (?P<name>\w+)\[(?P<hi>\d+):(?P<lo>\d+)\] ; // memory\s*$",
                     re.M)
_MODULE = re.compile(r"^module (?P<name>\S+)", re.M)
_PRAGMA = re.compile(r"--\s*(synthesis|pragma|synopsys)\b", re.I)


@dataclass(frozen=True)
class MultiplyFix:
    """One rewritten product: ``y = a * b`` of ``a_width`` x ``b_width`` signed bits."""

    module: str
    net: str
    a: str
    b: str
    a_width: int
    b_width: int
    y_width: int


@dataclass(frozen=True)
class RomMark:
    """One memory given ``rom_style = "block"`` (``depth`` words of ``width`` bits)."""

    module: str
    name: str
    depth: int
    width: int


@dataclass
class FixLog:
    """What :func:`fix_ghdl_verilog` changed."""

    multiplies: list[MultiplyFix] = field(default_factory=list)
    roms: list[RomMark] = field(default_factory=list)
    roms_left: list[RomMark] = field(default_factory=list)  # ROMs kept in LUTs (small or async)

    def to_dict(self) -> dict:
        """A JSON-ready summary."""
        return {
            "signed_multiplies_folded": len(self.multiplies),
            "multiply_shapes": _shape_counts(self.multiplies),
            "block_roms": len(self.roms),
            "block_rom_shapes": _rom_counts(self.roms),
            "lut_roms": len(self.roms_left),
            "lut_rom_shapes": _rom_counts(self.roms_left),
        }


def _shape_counts(fixes: Iterable[MultiplyFix]) -> dict[str, int]:
    out: dict[str, int] = {}
    for f in fixes:
        key = f"{f.a_width}x{f.b_width}"
        out[key] = out.get(key, 0) + 1
    return dict(sorted(out.items()))


def _rom_counts(roms: Iterable[RomMark]) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in roms:
        key = f"{r.depth}x{r.width}"
        out[key] = out.get(key, 0) + 1
    return dict(sorted(out.items()))


def _split_modules(text: str) -> list[tuple[str, int, int]]:
    """``(module name, start, end)`` offsets of every module of *text*."""
    starts = [(m.group("name"), m.start()) for m in _MODULE.finditer(text)]
    out = []
    for i, (name, s) in enumerate(starts):
        e = starts[i + 1][1] if i + 1 < len(starts) else len(text)
        out.append((name, s, e))
    return out


def _widths(body: str) -> dict[str, int]:
    """Declared bit widths of the nets and ports of one module body."""
    w: dict[str, int] = {}
    for rx in (_DECL, _PORT):
        for m in rx.finditer(body):
            msb, lsb = m.group("msb"), m.group("lsb")
            w[m.group("name")] = abs(int(msb) - int(lsb)) + 1 if msb is not None else 1
    return w


def _fold_module(name: str, body: str) -> tuple[str, list[MultiplyFix]]:
    widths = _widths(body)
    sext = {m.group("y"): m.group("src") for m in _SEXT.finditer(body)
            if int(m.group("msb")) + 1 == widths.get(m.group("src"), -1)}
    uext = {m.group("y"): m.group("src") for m in _UEXT.finditer(body)}
    fixes: list[MultiplyFix] = []

    def const_signed(net: str) -> tuple[str, int] | None:
        """A negative binary constant as its shortest two's-complement form."""
        m = _CONST.match(net)
        if not m or len(m.group("bits")) != int(m.group("n")) or m.group("bits")[0] != "1":
            return None
        bits = m.group("bits")
        w = len(bits)
        while w > 1 and bits[-w] == bits[-w + 1]:
            w -= 1
        return f"$signed({w}'b{bits[-w:]})", w

    def operand(net: str) -> tuple[str, int]:
        c = const_signed(net)
        if c is not None:
            return c
        m = _CONST.match(net)
        if m:
            bits = m.group("bits").lstrip("0") or "0"
            return f"$signed({len(bits) + 1}'b0{bits})", len(bits) + 1
        if net in sext:
            src = sext[net]
            return f"$signed({src})", widths[src]
        if net in uext:
            src = uext[net]
            return f"$signed({{1'b0, {src}}})", widths.get(src, 0) + 1
        return f"$signed({net})", widths.get(net, 0)

    def rewrite(m: re.Match) -> str:
        a, b = m.group("a"), m.group("b")
        if not any(x in sext or const_signed(x) is not None for x in (a, b)):
            return m.group(0)  # unsigned (zero-extended) or full-width product: Yosys narrows it
        ea, wa = operand(a)
        eb, wb = operand(b)
        y = m.group("y")
        fixes.append(MultiplyFix(module=name, net=y, a=ea, b=eb, a_width=wa, b_width=wb,
                                 y_width=widths.get(y, 0)))
        return (f"{m.group('ind')}assign {y} = {ea} * {eb}; "
                f"// smul (dsgen: signed {wa}x{wb}, was {a} * {b})")

    return _SMUL.sub(rewrite, body), fixes


def fold_signed_multiplies(text: str) -> tuple[str, list[MultiplyFix]]:
    """Rewrite GHDL's sign-extended unsigned products as signed ones (see the module doc)."""
    parts: list[str] = []
    fixes: list[MultiplyFix] = []
    pos = 0
    for name, s, e in _split_modules(text):
        parts.append(text[pos:s])
        body, f = _fold_module(name, text[s:e])
        parts.append(body)
        fixes.extend(f)
        pos = e
    parts.append(text[pos:])
    return "".join(parts), fixes


def _mark_module(name: str, body: str, min_depth: int) -> tuple[str, list[RomMark], list[RomMark]]:
    marked: list[RomMark] = []
    left: list[RomMark] = []

    def rewrite(m: re.Match) -> str:
        mem = m.group("name")
        depth = abs(int(m.group("hi")) - int(m.group("lo"))) + 1
        width = abs(int(m.group("msb")) - int(m.group("lsb"))) + 1
        rom = RomMark(module=name, name=mem, depth=depth, width=width)
        esc = re.escape(mem)
        written = re.search(rf"^\s*{esc}\[[^\]]*\]\s*<=", body, re.M) is not None
        if written:
            return m.group(0)  # a RAM: not ours to restyle
        sync_read = re.search(rf"^\s*\w+\s*<=\s*{esc}\[", body, re.M) is not None
        if not sync_read or depth < min_depth:
            left.append(rom)
            return m.group(0)
        marked.append(rom)
        return f'{m.group("ind")}(* rom_style = "block" *)\n{m.group(0)}'

    return _MEMORY.sub(rewrite, body), marked, left


def mark_block_roms(text: str, min_depth: int = DEFAULT_BLOCK_ROM_MIN_DEPTH
                    ) -> tuple[str, list[RomMark], list[RomMark]]:
    """Put ``rom_style = "block"`` on ROMs with a clocked read and >= *min_depth* words.

    Returns the new text, the marked ROMs and the ROMs left to LUTs.
    """
    parts: list[str] = []
    marked: list[RomMark] = []
    left: list[RomMark] = []
    pos = 0
    for name, s, e in _split_modules(text):
        parts.append(text[pos:s])
        body, mk, lf = _mark_module(name, text[s:e], min_depth)
        parts.append(body)
        marked.extend(mk)
        left.extend(lf)
        pos = e
    parts.append(text[pos:])
    return "".join(parts), marked, left


def fix_ghdl_verilog(text: str, *, signed_multiplies: bool = True, block_roms: bool = True,
                     block_rom_min_depth: int = DEFAULT_BLOCK_ROM_MIN_DEPTH) -> tuple[str, FixLog]:
    """Apply both rewrites (each can be switched off to measure its effect)."""
    log = FixLog()
    if signed_multiplies:
        text, log.multiplies = fold_signed_multiplies(text)
    if block_roms:
        text, log.roms, log.roms_left = mark_block_roms(text, block_rom_min_depth)
    return text, log


@dataclass(frozen=True)
class PragmaComment:
    """A VHDL comment that GHDL reads as a synthesis pragma."""

    path: str
    line: int
    text: str


def find_pragma_comments(paths: Iterable[str | Path]) -> list[PragmaComment]:
    """Comments starting with ``synthesis``, ``pragma`` or ``synopsys`` in VHDL *paths*."""
    out: list[PragmaComment] = []
    for p in paths:
        for n, line in enumerate(Path(p).read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
            if _PRAGMA.search(line):
                out.append(PragmaComment(path=str(p), line=n, text=line.strip()))
    return out
