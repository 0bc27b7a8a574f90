"""The VHDL emitter: a design spec -> the package, the entities, ROM init files, testbenches.

In the manner of hls4ml, three things are kept apart:

* the IR, :class:`VhdlDesign` (built by :func:`build_design`): every name, width, table,
  schedule cycle and register binding the templates need, prepared here from the
  :class:`~dsgen.quantized.design.DesignSpec` (templates do no arithmetic);
* the templates, ``templates/vhdl/*.vhd.j2`` (layout only);
* the writer, :func:`emit_vhdl`, which renders the templates of ``spec.arch`` (its
  :mod:`dsgen.archs` entry: templates, schedule, extra package constants), writes the
  folder whole and lists every file with its SHA-256 in a manifest.

A new architecture is a new :mod:`dsgen.archs` entry and its templates; nothing here changes.

The generic entities (``mf_rom``, ``rule_product``, ``sum_of_products``, ``divider``,
``anfis_ctrl``, ``argmax``) depend only on their generics; ``anfis_core``,
``accelerator`` and the top ``anfis_axi`` read the package ``<design>_pkg``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

from dsgen import archs
from dsgen.archs import Schedule, TemplateSet
from dsgen.archs.paper import halving_steps  # noqa: F401 - re-exported
from dsgen.emit import banner as banner_mod
from dsgen.emit import manifest as manifest_mod
from dsgen.emit import rom as rom_mod
from dsgen.emit.folder_info import FOLDER_INFO, folder_info_text, read_folder_info
from dsgen.emit.ir import (  # noqa: F401
    ROM_SUBDIR,
    Const,
    FieldRead,
    RegisterBinding,
    build_ir,
    multiplier_count,
    prefix_representatives,
    register_binding,
)
from dsgen.errors import SpecError
from dsgen.io_util import atomic_folder
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.regmap import Register
from dsgen.templates import environment

#: Banner of generic entities rendered without a spec (unit testbenches).
GENERIC_BANNER = "-- dsgen generic entity (rendered without a design spec, for unit tests)"
#: Default design name: the package is ``<design>_pkg``.
DEFAULT_DESIGN = "dsgen"
#: Folder of the testbenches inside the output folder.
TB_SUBDIR = "tb"
#: Compile-order lists written next to the sources.
SOURCES_LIST = "sources.f"
TB_SOURCES_LIST = "tb_sources.f"


#: Entities that depend only on their generics (no package); rendered once per design.
GENERIC_ENTITIES: tuple[str, ...] = ("mf_rom", "rule_product", "sum_of_products", "divider", "anfis_ctrl", "argmax")


# ---- small helpers -------------------------------------------------------------------------------
def int_vector_literal(values: Iterable[int]) -> str:
    """A VHDL ``integer_vector`` aggregate (named for one element, a dummy ``(0 => 0)`` when empty)."""
    vals = [int(v) for v in values]
    if not vals:
        return "(0 => 0)"
    if len(vals) == 1:
        return f"(0 => {vals[0]})"
    return "(" + ", ".join(str(v) for v in vals) + ")"


def _wrap_vector(values: Sequence[int], per_line: int = 16, indent: str = "      ") -> str:
    if len(values) <= per_line:
        return int_vector_literal(values)
    chunks = [", ".join(str(v) for v in values[i : i + per_line]) for i in range(0, len(values), per_line)]
    return "(\n" + ",\n".join(indent + c for c in chunks) + ")"


def render_generic_entity(name: str, banner: str = GENERIC_BANNER) -> str:
    """Render generic entity *name* (one of :data:`GENERIC_ENTITIES`) with *banner*."""
    if name not in GENERIC_ENTITIES:
        raise ValueError(f"{name} is not a generic entity ({GENERIC_ENTITIES})")
    return environment("vhdl").get_template(f"{name}.vhd.j2").render(banner=banner)


# ---- the IR ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Constant:
    """One package constant."""

    name: str
    type: str
    value: str
    comment: str = ""


@dataclass(frozen=True)
class ConstantGroup:
    title: str
    constants: tuple[Constant, ...]


@dataclass(frozen=True)
class VhdlDesign:
    """Everything the templates of one design read (see the module doc)."""

    name: str
    arch: str
    package: dict[str, Any]
    axi: dict[str, Any]
    schedule: Schedule
    rom_files: dict[str, str]  # relative path -> text
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def package_name(self) -> str:
        return self.package["name"]


def arch_templates(arch: str) -> TemplateSet:
    """The VHDL templates of architecture *arch* (its :mod:`dsgen.archs` entry)."""
    return archs.get(arch).templates


def _stream_deep(spec: DesignSpec) -> bool:
    """Whether *spec* is a deep stream pipeline (``--pipeline deep``)."""
    from dsgen.archs.stream import is_deep

    return spec.arch == "stream" and is_deep(spec.arch_params)


def design_templates(spec: DesignSpec) -> TemplateSet:
    """The templates of *spec*: its architecture's (with the deep pipeline's rule products for
    a deep ``stream`` design, :func:`dsgen.archs.stream.deep_templates`), plus the AXI4-Stream
    top and its testbench for ``interface: axis`` (:func:`dsgen.archs.stream.axis_templates`)."""
    base = arch_templates(spec.arch)
    if _stream_deep(spec):
        from dsgen.archs.stream import deep_templates

        base = deep_templates(base)
    if spec.interface == "axis":
        from dsgen.archs.stream import axis_templates

        return axis_templates(base)
    return base


#: AXI4-Stream top: width of TUSER (passed through with its beat, any meaning).
AXIS_USER_BITS: int = 8
#: AXI4-Stream TDATA widths the AXI DMA's stream ports take (PG021), in bits.
AXIS_TDATA_WIDTHS: tuple[int, ...] = (32, 64, 128, 256, 512, 1024)
#: Registers the AXI4-Lite control port of the AXI4-Stream top serves (the constant ones too).
AXIS_CONTROL_REGISTERS: tuple[str, ...] = ("CONTROL", "STATUS", "CLASS")


def _tdata_bits(bits: int, what: str) -> int:
    for w in AXIS_TDATA_WIDTHS:
        if bits <= w:
            return w
    raise SpecError(f"{what} needs {bits} TDATA bits, more than an AXI DMA stream carries ({AXIS_TDATA_WIDTHS[-1]})")


def axis_layout(spec: DesignSpec) -> dict[str, Any]:
    """The AXI4-Stream top's widths: ``s_bits`` (S_AXIS_TDATA: code i at bits
    ``[(i + 1) Wx - 1 : i Wx]``, zeros above), ``m_bits`` (M_AXIS_TDATA: 32-bit word k < K the
    sign-extended y of core k, word K the class, word K + 1 the dz bits, bit k for core k,
    zeros above), ``user_bits`` (TUSER), ``depth`` (the output FIFO's entries: latency + 3,
    so a vector is accepted every cycle while M_AXIS_TREADY stays high)."""
    return {
        "s_bits": _tdata_bits(spec.n_inputs * spec.input_bits, "S_AXIS (the input codes)"),
        "m_bits": _tdata_bits(32 * (spec.n_cores + 2), "M_AXIS (every core's y, the class, the dz bits)"),
        "m_words": spec.n_cores + 2,
        "user_bits": AXIS_USER_BITS,
        "depth": spec.latency_cycles + 3,
    }


def _vhdl_id(name: str) -> str:
    ident = re.sub(r"[^0-9a-zA-Z]+", "_", name).strip("_").lower()
    if not ident or not ident[0].isalpha():
        raise SpecError(f"design name {name!r} is not a VHDL identifier (start with a letter)")
    return ident


def mu_rom_name(core: int, inp: int, mf: int) -> str:
    """File name (inside ``rom/``) of the MF ROM of core *core*, input *inp*, MF *mf*."""
    return rom_mod.mu_rom_filename(core, inp, mf)


def c_rom_name(core: int) -> str:
    """File name (inside ``rom/``) of the consequent ROM of core *core*."""
    return rom_mod.c_rom_filename(core)


def _bits(msb: int, lsb: int, scalar: bool = False) -> str:
    """A VHDL index (``scalar``: a std_logic bit) or slice of a 32-bit word."""
    if scalar:
        if msb != lsb:
            raise SpecError(f"a one-bit field was expected at bits [{msb}:{lsb}]")
        return f"({lsb})"
    return f"({msb} downto {lsb})"


def _vhdl_const(c: Const) -> Constant:
    """A neutral constant as a VHDL package constant (type and literal)."""
    if c.kind == "vector":
        values = tuple(int(v) for v in c.value)  # type: ignore[union-attr]
        literal = _wrap_vector(values, per_line=c.per_line) if c.per_line else int_vector_literal(values)
        return Constant(c.name, f"integer_vector(0 to {max(len(values), 1) - 1})", literal, c.comment)
    if c.kind == "offset":
        return Constant(c.name, "natural", f"16#{int(c.value):02X}#", c.comment)  # type: ignore[arg-type]
    if c.kind == "word32":
        return Constant(c.name, "std_logic_vector(31 downto 0)", f'x"{int(c.value):08X}"', c.comment)  # type: ignore[arg-type]
    if c.kind == "string":
        return Constant(c.name, "string", f'"{c.value}"', c.comment)
    return Constant(c.name, c.kind, str(c.value), c.comment)


#: VHDL expression of each register-field source of the AXI top (:class:`FieldRead`).
_READ_EXPR: dict[str, str] = {"busy": "busy_v", "done": "done_v", "dz": "dz_v", "class": "class_v"}
#: VHDL signal each written field drives (:class:`FieldWrite`).
_WRITE_TARGET: dict[str, str] = {"start": "start_r", "soft_reset": "soft_reset_r"}


def _read_expr(b: RegisterBinding, f: FieldRead) -> str:
    if f.source == "constant":
        return f"reg_{b.name.lower()}_value_c"
    if f.source == "feature":
        return f"feature({f.index})"
    if f.source == "output":
        return f"std_logic_vector(resize(signed(y_all({f.index})), {f.msb - f.lsb + 1}))"
    return _READ_EXPR[f.source]


def _vhdl_register(b: RegisterBinding) -> dict[str, Any]:
    """How the AXI decoder of the top reads and writes register *b* (VHDL expressions)."""
    read = [
        {"bits": _bits(f.msb, f.lsb, f.scalar), "msb": f.msb, "lsb": f.lsb, "expr": _read_expr(b, f)} for f in b.reads
    ]
    write = [
        {
            "pulse": f.pulse,
            "lsb": f.lsb,
            "msb": f.msb,
            "byte": f.lsb // 8,
            "target": f"feature_r({f.index})" if f.target == "feature" else _WRITE_TARGET[f.target],
        }
        for f in b.writes
    ]
    return {
        "name": b.name,
        "word": b.offset // 4,
        "offset": b.offset,
        "offset_hex": f"{b.offset:02X}",
        "access": b.access,
        "description": b.description,
        "read": read,
        "write": write,
        "writable": b.access in ("RW", "WO"),
    }


def _register_binding(spec: DesignSpec, r: Register) -> dict[str, Any]:
    """The template dict of register *r* (:func:`dsgen.emit.ir.register_binding`, formatted)."""
    return _vhdl_register(register_binding(spec, r))


def build_design(spec: DesignSpec, design: str = DEFAULT_DESIGN) -> VhdlDesign:
    """What the templates of ``spec.arch`` read: the neutral IR (:func:`dsgen.emit.ir.build_ir`)
    formatted as VHDL (types, literals, expressions)."""
    ir = build_ir(spec)
    name = _vhdl_id(design)
    K, n, m = spec.n_cores, spec.n_inputs, spec.n_mfs
    mu_files = [
        {"core": k, "inp": i, "mf": j, "name": mu_rom_name(k, i, j)}
        for k in range(K)
        for i in range(n)
        for j in range(m)
    ]
    c_files = [{"core": k, "name": c_rom_name(k)} for k in range(K)]
    lin_files = [{"core": k, "name": rom_mod.lin_rom_filename(k)} for k in range(K)] if spec.is_linear else []
    package = {
        "name": f"{name}_pkg",
        "groups": [ConstantGroup(g.title, tuple(_vhdl_const(c) for c in g.constants)) for g in ir.groups],
        "mu_files": mu_files,
        "c_files": c_files,
        "lin_files": lin_files,
        "latency_core": ir.schedule.latency_core,
        "latency_total": spec.latency_cycles,
    }
    axi = {"registers": [_vhdl_register(b) for b in ir.registers]}
    # "deep": a deep stream pipeline (the stream templates add its registers where it is set)
    extra: dict[str, Any] = {"deep": _stream_deep(spec)}
    if spec.interface == "axis":
        consts = {r.name for r in spec.regmap.registers if r.constant}
        regs = [_vhdl_register(b) for b in ir.registers if b.name in consts or b.name in AXIS_CONTROL_REGISTERS]
        extra["axis"] = {**axis_layout(spec), "registers": regs}
    return VhdlDesign(
        name=name, arch=spec.arch, package=package, axi=axi, schedule=ir.schedule, rom_files=ir.rom_files, extra=extra
    )


# ---- writing ---------------------------------------------------------------------------------------
def _out_name(template: str) -> str:
    """Emitted file name of *template* (a template in a subfolder keeps only its name)."""
    return template.rsplit("/", 1)[-1]


def render_design(spec: DesignSpec, design: str = DEFAULT_DESIGN) -> dict[str, str]:
    """Every emitted file of *spec* as ``{relative path: text}`` (sources in compile order)."""
    ir = build_design(spec, design)
    tpl = design_templates(spec)
    env = environment("vhdl")
    banner = banner_mod.banner(spec, comment="--")
    ctx = {"banner": banner.rstrip("\n"), "pkg": ir.package, "axi": ir.axi, "spec": spec, **ir.extra}
    files: dict[str, str] = {}
    sources: list[str] = []
    pkg_path = f"{ir.package_name}.vhd"
    files[pkg_path] = env.get_template(f"{tpl.package}.vhd.j2").render(**ctx)
    sources.append(pkg_path)
    for ent in tpl.entities:
        path = f"{_out_name(ent)}.vhd"
        files[path] = env.get_template(f"{ent}.vhd.j2").render(**ctx)
        sources.append(path)
    tb_sources: list[str] = []
    for tb in tpl.testbenches:
        path = f"{TB_SUBDIR}/{_out_name(tb)}.vhd"
        files[path] = env.get_template(f"{tb}.vhd.j2").render(**ctx)
        tb_sources.append(path)
    files.update(ir.rom_files)
    from dsgen.emit.regdesc import register_descriptions  # regmap.json and <design>.svd (issue 10)

    files.update(register_descriptions(spec, ir.name))
    files[SOURCES_LIST] = "".join(f"{p}\n" for p in sources)
    files[TB_SOURCES_LIST] = "".join(f"{p}\n" for p in tb_sources)
    return files


def emitted_files(spec: DesignSpec, design: str = DEFAULT_DESIGN) -> dict[str, str]:
    """Every file :func:`emit_vhdl` writes, manifest (last) included: ``{relative path: text}``.

    The folder's description (:data:`~dsgen.emit.folder_info.FOLDER_INFO`) records the design
    name, so verification can render the folder again and compare every byte.
    """
    files = render_design(spec, design)
    arch = archs.get(spec.arch)
    axis = spec.interface == "axis"
    files[FOLDER_INFO] = folder_info_text(
        "vhdl",
        spec,
        files,
        design=_vhdl_id(design),
        top=design_templates(spec).top,
        n_cores=spec.n_cores,
        latency_cycles=spec.latency_cycles,
        initiation_interval=arch.initiation_interval(spec.latency_cycles),
        **({"interface": "axis"} if axis else {}),
        **({"pipeline": "deep"} if _stream_deep(spec) else {}),
        **({"shared_premises": True} if spec.shared_premises else {}),
    )
    files[manifest_mod.MANIFEST_NAME] = manifest_mod.manifest_of(spec, files, kind="vhdl")
    return files


def emit_vhdl(
    spec: DesignSpec, out_dir: str | Path, *, design: str = DEFAULT_DESIGN, force: bool = False
) -> list[Path]:
    """Write the VHDL of *spec* into *out_dir*; return every written path (manifest last).

    Files: ``<design>_pkg.vhd`` and one ``<entity>.vhd`` per entity (compile order in
    ``sources.f``, top ``anfis_axi``), ``tb/*.vhd`` (``tb_sources.f``), ``rom/*`` (ROM init
    files read by textio at elaboration, and ``.coe`` copies) and the manifest listing every
    file with its SHA-256. The same spec gives byte-identical files.

    The folder is written whole or not at all (:func:`dsgen.io_util.atomic_folder`): an
    earlier emission in *out_dir* is replaced as a whole, a foreign non-empty folder is
    refused unless *force*.
    """
    out = Path(out_dir).resolve()
    files = emitted_files(spec, design)
    with atomic_folder(out, marker=manifest_mod.MANIFEST_NAME, force=force) as tmp:
        for rel, text in files.items():
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8", newline="\n")
    return [out / rel for rel in files]


def emitted_design(vhdl_dir: str | Path) -> str:
    """The design name recorded in an emitted folder's description (DsgenError if there is none)."""
    return str(read_folder_info(vhdl_dir, "vhdl").get("design") or DEFAULT_DESIGN)


def sources_in(vhdl_dir: str | Path, list_name: str = SOURCES_LIST) -> list[Path]:
    """The sources listed (in compile order) in ``vhdl_dir/<list_name>``."""
    d = Path(vhdl_dir)
    lst = d / list_name
    if not lst.is_file():
        raise SpecError(f"{lst}: not found (is {d} a folder written by 'dsgen emit-vhdl'?)")
    return [d / ln.strip() for ln in lst.read_text(encoding="utf-8").splitlines() if ln.strip()]
