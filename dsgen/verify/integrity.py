"""Checks of an emitted folder that run before, and independently of, any simulation or build.

A simulation exercises only the ROM words and code paths its vectors reach, and GHDL never
reads the ``.coe`` copies that Vivado's Block Memory Generator loads, so a changed file can
pass a short simulation. These checks cannot be fooled that way:

* :func:`compare_with_render`: every file the spec (and model and options) generate, byte
  for byte against the folder, regardless of what the folder's manifest says (a manifest can
  be recomputed); a difference names the file and its first differing line;
* :func:`check_rom_files`: every word of every ``.mem`` and ``.coe`` ROM image parsed and
  compared with the spec's integer tables; a difference names the file, the word (address),
  its line and the stage (MF ROM or consequent ROM, core, input, MF, rule);
* :func:`check_c_tables`: the MF and consequent tables of the C accelerator model parsed
  from ``host/accel_model.c`` and compared with the same tables.

Each returns :class:`Finding` objects (empty: the check passed).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from dsgen.emit import rom as rom_mod
from dsgen.emit.manifest import MANIFEST_NAME
from dsgen.errors import DataError
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.fixed import FixFormat

#: Characters of a line quoted in a finding.
_QUOTE = 60


@dataclass(frozen=True)
class Finding:
    """One difference between an emitted folder and what its spec generates.

    Attributes:
        check: the check that found it (``files``, ``rom``, ``c_tables``).
        path: the file, relative to the folder.
        message: what differs (word, line, stage, expected and actual values).
    """

    check: str
    path: str
    message: str

    def describe(self) -> str:
        return f"{self.path}: {self.message}"

    def to_dict(self) -> dict[str, str]:
        return {"check": self.check, "path": self.path, "message": self.message}


def _quote(line: str) -> str:
    return repr(line if len(line) <= _QUOTE else line[:_QUOTE] + "...")


def first_difference(expected: str, actual: str) -> str:
    """Where *actual* first differs from *expected*: ``line N: expected '...', found '...'``."""
    exp, act = expected.splitlines(keepends=True), actual.splitlines(keepends=True)
    for n, (e, a) in enumerate(zip(exp, act), start=1):
        if e != a:
            return f"line {n}: expected {_quote(e.rstrip(chr(10)))}, found {_quote(a.rstrip(chr(10)))}"
    if len(exp) != len(act):
        return f"{len(act)} lines, expected {len(exp)}"
    return "line ends or encoding differ"


def compare_with_render(folder: str | os.PathLike[str], expected: Mapping[str, str]) -> list[Finding]:
    """Every file of *expected* (``{relative path: text}``) against the folder's bytes."""
    root = Path(folder)
    out: list[Finding] = []
    for rel in sorted(expected, key=lambda r: (r == MANIFEST_NAME, r)):  # the manifest last
        p = root / rel
        want = expected[rel].encode("utf-8")
        try:
            got = p.read_bytes()
        except FileNotFoundError:
            out.append(Finding("files", rel, "missing"))
            continue
        except OSError as exc:
            out.append(Finding("files", rel, f"unreadable ({exc.strerror or exc})"))
            continue
        if got != want:
            text = got.decode("utf-8", errors="replace")
            out.append(
                Finding("files", rel, "differs from what the spec generates, " + first_difference(expected[rel], text))
            )
    return out


# ---------------------------------------------------------------------------------------- ROM words
def _mem_words(text: str) -> list[tuple[int, str]]:
    """``[(line number, word text)]`` of a ``.mem`` image (the ``//`` banner skipped)."""
    return [(n, ln) for n, ln in enumerate(text.splitlines(), start=1) if not ln.startswith("//")]


def _coe_words(text: str) -> list[tuple[int, str]] | str:
    """``[(line number, hex word)]`` of a ``.coe`` image, or the reason it is malformed."""
    lines = text.splitlines()
    body = [(n, ln.strip()) for n, ln in enumerate(lines, start=1) if ln.strip() and not ln.lstrip().startswith(";")]
    if (
        len(body) < 2
        or body[0][1] != "memory_initialization_radix=16;"
        or body[1][1] != "memory_initialization_vector="
    ):
        return "expected 'memory_initialization_radix=16;' and 'memory_initialization_vector=' after the banner"
    words: list[tuple[int, str]] = []
    for k, (n, ln) in enumerate(body[2:]):
        last = k == len(body) - 3
        end = ";" if last else ","
        if not ln.endswith(end):
            return f"line {n}: expected a hex word ending in '{end}', found {_quote(ln)}"
        words.append((n, ln[:-1]))
    return words


def _decode(word: str, radix: int, width: int, signed: bool) -> int | None:
    digits = width if radix == 2 else (width + 3) // 4
    alphabet = "01" if radix == 2 else "0123456789abcdefABCDEF"
    if len(word) != digits or set(word) - set(alphabet):
        return None
    v = int(word, radix)
    if v >> width:
        return None
    if signed and v >> (width - 1):
        v -= 1 << width
    return v


def rom_tables(spec: DesignSpec) -> dict[str, tuple[str, tuple[int, ...], FixFormat]]:
    """``{file stem: (stage description, words, format)}`` of every ROM image of *spec*."""
    tables: dict[str, tuple[str, tuple[int, ...], FixFormat]] = {}
    mf = spec.mf_rom_array()  # a narrower input's missing tables are zeros (docs/rules.md)
    for k in range(spec.n_cores):
        for i in range(spec.n_inputs):
            for j in range(spec.n_mfs):
                stem = rom_mod.mu_rom_filename(k, i, j).rsplit(".", 1)[0]
                tables[stem] = (
                    f"stage mu (MF ROM of core {k}, input {i}, MF {j}), code",
                    tuple(int(v) for v in mf[k, i, j]),
                    spec.mu_fmt,
                )
        stem = rom_mod.c_rom_filename(k).rsplit(".", 1)[0]
        tables[stem] = (f"stage c (consequent ROM of core {k}), rule", tuple(spec.c_rom[k]), spec.c_fmt)
        if spec.is_linear:
            stem = rom_mod.lin_rom_filename(k).rsplit(".", 1)[0]
            words = tuple(int(v) for row in spec.lin_rom[k] for v in row)
            tables[stem] = (f"stage f (first-order coefficient ROM of core {k}), rule * n + input", words, spec.c_fmt)
    return tables


def check_rom_files(spec: DesignSpec, rom_dir: str | Path, rel_prefix: str = "rom/") -> tuple[list[Finding], int]:
    """Every word of every ``.mem`` and ``.coe`` image in *rom_dir* against the spec's tables.

    Returns the findings (at most one per file: its first differing word) and the number of
    words compared.
    """
    root = Path(rom_dir)
    findings: list[Finding] = []
    compared = 0
    for stem, (stage, words, fmt) in rom_tables(spec).items():
        for ext, radix in (("mem", 2), ("coe", 16)):
            rel = f"{rel_prefix}{stem}.{ext}"
            try:
                text = (root / f"{stem}.{ext}").read_text(encoding="utf-8")
            except FileNotFoundError:
                findings.append(Finding("rom", rel, f"missing ({stage.split(',')[0]})"))
                continue
            except (OSError, UnicodeDecodeError) as exc:
                findings.append(Finding("rom", rel, f"unreadable ({exc})"))
                continue
            parsed = _mem_words(text) if ext == "mem" else _coe_words(text)
            if isinstance(parsed, str):
                findings.append(Finding("rom", rel, parsed))
                continue
            for addr, (line, word) in enumerate(parsed):
                if addr >= len(words):
                    findings.append(
                        Finding(
                            "rom",
                            rel,
                            f"line {line}: word {addr} beyond the {len(words)} words of {stage.split(',')[0]}",
                        )
                    )
                    break
                got = _decode(word, radix, fmt.width, bool(fmt.signed))
                compared += 1
                if got != words[addr]:
                    shown = "a malformed word" if got is None else str(got)
                    findings.append(
                        Finding(
                            "rom",
                            rel,
                            f"word {addr} (line {line}, {stage} {addr}): expected "
                            f"{words[addr]}, the file holds {shown} ({_quote(word)})",
                        )
                    )
                    break
            else:
                if len(parsed) != len(words):
                    findings.append(Finding("rom", rel, f"{len(parsed)} words, {stage.split(',')[0]} has {len(words)}"))
    return findings, compared


# ---------------------------------------------------------------------------------------- C tables
_C_COMMENT = re.compile(r"/\*.*?\*/", re.DOTALL)


def _c_array(text: str, name: str) -> list[int] | None:
    """The integers of ``static const ... NAME[...] = { ... };`` in order (None: not found)."""
    m = re.search(rf"\b{re.escape(name)}\s*(?:\[[^\]]*\])+\s*=\s*\{{", text)
    if not m:
        return None
    end = text.find("};", m.end())
    if end < 0:
        return None
    body = _C_COMMENT.sub(" ", text[m.end() : end])
    out: list[int] = []
    for tok in re.split(r"[{},]", body):
        tok = tok.strip()
        if not tok:
            continue
        if tok == "(-9223372036854775807LL - 1LL)":
            out.append(-(1 << 63))
            continue
        mm = re.fullmatch(r"(-?\d+)(?:U|LL)", tok)
        if not mm:
            raise DataError(f"table {name}: unexpected token {_quote(tok)}")
        out.append(int(mm.group(1)))
    return out


def check_c_tables(
    spec: DesignSpec, c_dir: str | os.PathLike[str], rel: str = "host/accel_model.c"
) -> tuple[list[Finding], int]:
    """The C model's ``MfRom[core][input][code][mf]`` and ``CRom[core][rule]`` (first order also
    ``LinRom[core][rule][input]``, OR rules ``RuleOr[rule]``) against the spec.

    Returns the findings (the first differing entry of each table) and the entries compared.
    """
    path = Path(c_dir) / rel
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return [Finding("c_tables", rel, "missing")], 0
    except (OSError, UnicodeDecodeError) as exc:
        return [Finding("c_tables", rel, f"unreadable ({exc})")], 0
    mf = spec.mf_rom_array()  # (K, n, m, Q)
    tables = (
        ("MfRom", np.transpose(mf, (0, 1, 3, 2)), "[core][input][code][mf]"),
        ("CRom", spec.c_rom_array(), "[core][rule]"),
    ) + ((("LinRom", spec.lin_rom_array(), "[core][rule][input]"),) if spec.is_linear else ())
    if spec.rule_connectives:  # OR rules: 1 per OR rule (docs/datapath.md, OR rules)
        tables += (("RuleOr", np.asarray(spec.rule_or_words), "[rule]"),)
    findings: list[Finding] = []
    compared = 0
    for name, want, layout in tables:
        try:
            got = _c_array(text, name)
        except DataError as exc:
            findings.append(Finding("c_tables", rel, str(exc)))
            continue
        if got is None:
            findings.append(Finding("c_tables", rel, f"table {name} not found"))
            continue
        flat = want.reshape(-1)
        compared += min(len(got), flat.size)
        if len(got) != flat.size:
            findings.append(
                Finding("c_tables", rel, f"table {name}{layout}: {len(got)} entries, the spec has {flat.size}")
            )
            continue
        diff = np.flatnonzero(np.asarray(got, dtype=object) != flat.astype(object))
        if diff.size:
            idx = np.unravel_index(int(diff[0]), want.shape)
            where = "".join(f"[{int(v)}]" for v in idx)
            findings.append(
                Finding(
                    "c_tables",
                    rel,
                    f"table {name}{where} ({layout}): expected {int(flat[diff[0]])}, "
                    f"the file holds {got[int(diff[0])]}",
                )
            )
    return findings, compared
