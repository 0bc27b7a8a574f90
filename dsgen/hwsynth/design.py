"""What to synthesize in a folder written by ``dsgen emit-vhdl``.

Nothing here knows an architecture: the sources and their analysis order come from the
folder's ``sources.f``; a folder written by ``dsgen emit-vhdl`` describes itself in
``dsgen.json`` (architecture, synthesis top, number of cores, latency, initiation interval).
The entities are read from the sources: the *core* entity is the one with a ``core_g``
generic (one instance per cluster). A VHDL folder dsgen did not write (no manifest, no
``dsgen.json``) works too when it keeps these conventions: the top is the one entity nobody
instantiates, and the number of cores, latency and initiation interval are its package's
integer constants ``n_cores_c``, ``latency_c`` and ``initiation_interval_c``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from dsgen.emit import manifest as manifest_mod
from dsgen.emit import vhdl as vhdl_mod
from dsgen.emit.folder_info import FOLDER_INFO, read_folder_info
from dsgen.errors import DataError

_ENTITY = re.compile(r"^\s*entity\s+(\w+)\s+is\b", re.I | re.M)
_INSTANCE = re.compile(r"\bentity\s+work\s*\.\s*(\w+)", re.I)
_GENERIC = re.compile(r"^\s*(\w+)\s*:\s*(?:in\s+)?\w", re.M)
#: Integer package constants read from the sources (``constant <name> : <type> := <int>;``).
_INT_CONSTANTS: tuple[str, ...] = ("n_cores_c", "latency_c", "initiation_interval_c")
_INT_CONSTANT = re.compile(r"constant\s+(\w+)\s*:\s*\w+\s*:=\s*(\d+)\s*;", re.I)
_COMMENT = re.compile(r"--[^\n]*")

#: Name of the generic that selects a core's tables.
CORE_GENERIC: str = "core_g"


@dataclass(frozen=True)
class EntityInfo:
    """One entity declared in the emitted sources."""

    name: str
    path: Path
    generics: tuple[str, ...]
    instantiates: tuple[str, ...]


@dataclass(frozen=True)
class EmittedDesign:
    """An emitted VHDL folder, as far as synthesis needs it."""

    vhdl_dir: Path
    sources: tuple[Path, ...]
    arch: str | None
    top: str
    core_entity: str | None
    n_cores: int
    entities: dict[str, EntityInfo]
    modified: tuple[str, ...]  # files whose SHA-256 differs from the manifest
    latency_cycles: int | None = None  # package constant latency_c (start to done)
    initiation_interval: int | None = None  # package constant initiation_interval_c


def _entities_of(path: Path) -> list[EntityInfo]:
    text = _COMMENT.sub("", path.read_text(encoding="utf-8", errors="replace"))
    out = []
    starts = [(m.group(1), m.start(), m.end()) for m in _ENTITY.finditer(text)]
    for i, (name, s, e) in enumerate(starts):
        nxt = starts[i + 1][1] if i + 1 < len(starts) else len(text)
        chunk = text[e:nxt]
        # the entity header runs to its `end`; the architectures follow it
        end = re.search(rf"^\s*end\s+(?:entity\s+)?(?:{name}\s*)?;", chunk, re.I | re.M)
        header = chunk[: end.start()] if end else chunk
        generics: list[str] = []
        g = re.search(r"\bgeneric\s*\((.*?)\)\s*;\s*(?:port\b|$)", header, re.I | re.S)
        if g:
            generics = [m.group(1).lower() for m in _GENERIC.finditer(g.group(1))]
        inst = sorted({m.group(1).lower() for m in _INSTANCE.finditer(chunk)})
        out.append(EntityInfo(name=name.lower(), path=path, generics=tuple(generics), instantiates=tuple(inst)))
    return out


def read_design(vhdl_dir: str | Path, *, top: str | None = None) -> EmittedDesign:
    """Inspect *vhdl_dir* (see the module doc); *top* overrides the architecture's top."""
    d = Path(vhdl_dir)
    if not d.is_dir():
        raise DataError(f"{d}: not a folder (give the output folder of 'dsgen emit-vhdl')")
    sources = tuple(vhdl_mod.sources_in(d))
    for s in sources:
        if not s.is_file():
            raise DataError(
                f"{s}: listed in {vhdl_mod.SOURCES_LIST} but missing", source=str(d / vhdl_mod.SOURCES_LIST)
            )
    arch = None
    modified: tuple[str, ...] = ()
    info: dict | None = None
    if (d / FOLDER_INFO).is_file() or (d / manifest_mod.MANIFEST_NAME).is_file():  # written by dsgen
        info = read_folder_info(d, "vhdl")
        arch = str(info["arch"]) + (" deep" if info.get("pipeline") == "deep" else "")  # a label: "stream deep"
        if info.get("interface", "axilite") != "axilite":
            arch += f" ({info['interface']})"  # "stream (axis)": the AXI4-Stream top
        modified = tuple(manifest_mod.check_manifest(d))
    entities: dict[str, EntityInfo] = {}
    consts: dict[str, int] = {}
    for s in sources:
        for e in _entities_of(s):
            entities[e.name] = e
        if info is None:
            code = _COMMENT.sub("", s.read_text(encoding="utf-8", errors="replace"))
            for m in _INT_CONSTANT.finditer(code):
                if m.group(1).lower() in _INT_CONSTANTS:
                    consts[m.group(1).lower()] = int(m.group(2))
    if info is not None:
        consts = {
            # shared premises: one core entity computes every output (docs/datapath.md)
            "n_cores_c": 1 if info.get("shared_premises") else int(info["n_cores"]),
            "latency_c": int(info["latency_cycles"]),
            "initiation_interval_c": int(info["initiation_interval"]),
        }
    n_cores = consts.get("n_cores_c", 0)
    if not entities:
        raise DataError(f"{d}: no VHDL entity in the sources of {vhdl_mod.SOURCES_LIST}")
    if top is None:
        if info is not None:
            top = str(info["top"])
        else:
            used = {i for e in entities.values() for i in e.instantiates}
            roots = sorted(n for n in entities if n not in used)
            if len(roots) != 1:
                raise DataError(
                    f"{d}: cannot tell the top entity (candidates: {', '.join(roots) or 'none'}); pass --top"
                )
            top = roots[0]
    top = top.lower()
    if top not in entities:
        raise DataError(f"{d}: no entity {top!r} in the sources (entities: {', '.join(sorted(entities))})")
    cores = sorted(n for n, e in entities.items() if CORE_GENERIC in e.generics)
    if len(cores) > 1:
        raise DataError(f"{d}: several entities have a {CORE_GENERIC} generic: {', '.join(cores)}")
    core = cores[0] if cores else None
    if core is not None and n_cores < 1:
        raise DataError(f"{d}: the sources declare no 'constant n_cores_c' (number of cores)")
    return EmittedDesign(
        vhdl_dir=d,
        sources=sources,
        arch=arch,
        top=top,
        core_entity=core,
        n_cores=n_cores if core else 0,
        entities=entities,
        modified=modified,
        latency_cycles=consts.get("latency_c"),
        initiation_interval=consts.get("initiation_interval_c"),
    )
