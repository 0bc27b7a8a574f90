"""The VHDL emitter: a design spec -> the package, the entities, ROM init files, testbenches.

In the manner of hls4ml, three things are kept apart:

* the IR, :class:`VhdlDesign` (built by :func:`build_design`): every name, width, table,
  schedule cycle and register binding the templates need, prepared here from the
  :class:`~dsgen.spec.design.DesignSpec` (templates do no arithmetic);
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
from typing import Any, Callable, Iterable, Sequence

from dsgen.emit import banner as banner_mod
from dsgen.emit import manifest as manifest_mod
from dsgen.emit import rom as rom_mod
from dsgen.emit.folder_info import FOLDER_INFO, folder_info_text, read_folder_info
from dsgen.errors import DsgenError, SpecError
from dsgen.io_util import atomic_folder
from dsgen import archs
from dsgen.archs import ConstantSpec, Schedule, TemplateSet
from dsgen.archs.paper import halving_steps
from dsgen.spec.design import DesignSpec
from dsgen.spec.regmap import Register
from dsgen.templates import environment

#: Banner of generic entities rendered without a spec (unit testbenches).
GENERIC_BANNER = "-- dsgen generic entity (rendered without a design spec, for unit tests)"
#: Default design name: the package is ``<design>_pkg``.
DEFAULT_DESIGN = "dsgen"
#: Folder of the ROM init files inside the output folder (and the VHDL default of rom_dir_g).
ROM_SUBDIR = "rom"
#: Folder of the testbenches inside the output folder.
TB_SUBDIR = "tb"
#: Compile-order lists written next to the sources.
SOURCES_LIST = "sources.f"
TB_SOURCES_LIST = "tb_sources.f"



#: Entities that depend only on their generics (no package); rendered once per design.
GENERIC_ENTITIES: tuple[str, ...] = ("mf_rom", "rule_product", "sum_of_products", "divider",
                                     "anfis_ctrl", "argmax")


# ---- small helpers -------------------------------------------------------------------------------
def prefix_representatives(n_inputs: int, n_mfs: int) -> tuple[int, ...]:
    """``rep[s * R + r]``: the first rule sharing rule r's MF indices of inputs 0..s.

    Rules are ordered with the last input fastest, so the rules with the same first ``s + 1``
    MF indices are the ``m**(n - 1 - s)`` consecutive ones from ``r - r % m**(n - 1 - s)``;
    their partial product ``p_(s+1)`` is one register (``rule_product``'s prefix sharing).
    Stages ``s = 0 .. max(n - 1, 1)``; for ``n = 1`` every rule is its own representative.
    """
    R = n_mfs**n_inputs
    stages = max(n_inputs - 1, 1)
    out: list[int] = []
    for s in range(stages + 1):
        group = n_mfs ** max(n_inputs - 1 - s, 0)
        out.extend(r - r % group for r in range(R))
    return tuple(out)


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
    chunks = [", ".join(str(v) for v in values[i:i + per_line]) for i in range(0, len(values), per_line)]
    return "(\n" + ",\n".join(indent + c for c in chunks) + ")"


def _vhdl_constant(c: ConstantSpec) -> "Constant":
    """An architecture's neutral constant as a package constant."""
    if isinstance(c.value, tuple):
        return Constant(c.name, f"integer_vector(0 to {len(c.value) - 1})", int_vector_literal(c.value), c.comment)
    return Constant(c.name, c.kind, str(c.value), c.comment)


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


def multiplier_count(spec: DesignSpec) -> dict[str, int]:
    """Multipliers (``*`` operators instantiated, one DSP48 each) per core and in total.

    Counted from the emitted structure: the rule-product stage ``s`` has one product per
    distinct prefix of ``s + 2`` MF indices (shared prefixes, ``m**(s + 2)``; none for
    n = 1), the N sum one per rule, the D sum none (``v = 1``), the divider none. The same
    for ``paper`` and ``stream`` (both keep every product of one vector in parallel).
    """
    n, m, R = spec.n_inputs, spec.n_mfs, spec.n_rules
    reps = prefix_representatives(n, m)
    rule = sum(len(set(reps[s * R:(s + 1) * R])) for s in range(1, n)) if n > 1 else 0
    per_core = rule + R
    return {"rule_product": rule, "sum_n": R, "sum_d": 0, "divider": 0, "per_core": per_core,
            "total": per_core * spec.n_cores}


def arch_templates(arch: str) -> TemplateSet:
    """The VHDL templates of architecture *arch* (its :mod:`dsgen.archs` entry)."""
    return archs.get(arch).templates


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


def _package_groups(spec: DesignSpec, sched: Schedule, design: str) -> list[ConstantGroup]:
    n, m, R, K = spec.n_inputs, spec.n_mfs, spec.n_rules, spec.n_cores
    stages = max(n - 1, 1)
    if n > 1:
        widths = [spec.mu_fmt.width] + [f.width for f in spec.prod_fmts]
        shifts = [0] + list(spec.prod_shifts)
    else:
        widths = [spec.mu_fmt.width, spec.w_fmt.width]
        shifts = [0, 0]
    if widths[-1] != spec.w_fmt.width:
        raise SpecError(f"w_fmt {spec.w_fmt} is not the last product format")
    half = halving_steps(R)
    rule_mf = [j for row in spec.rule_mf for j in row]
    pos = "positive"
    nat = "natural"
    lat = spec.latency
    groups = [
        ConstantGroup("dimensions", (
            Constant("n_inputs_c", pos, str(n), "n"),
            Constant("n_mfs_c", pos, str(m), "m, MFs per input"),
            Constant("n_rules_c", pos, str(R), "R = m**n"),
            Constant("n_cores_c", pos, str(K), "K, one core per cluster"),
            Constant("input_bits_c", pos, str(spec.input_bits), f"Wx, in_fmt {spec.in_fmt}"),
        )),
        ConstantGroup("word widths (formats (S,I,F) of docs/datapath.md)", (
            Constant("mu_width_c", pos, str(spec.mu_fmt.width), f"mu_fmt {spec.mu_fmt}"),
            Constant("w_width_c", pos, str(spec.w_fmt.width), f"w_fmt {spec.w_fmt}"),
            Constant("c_width_c", pos, str(spec.c_fmt.width), f"c_fmt {spec.c_fmt}"),
            Constant("n_width_c", pos, str(spec.n_fmt.width), f"n_fmt {spec.n_fmt}"),
            Constant("d_width_c", pos, str(spec.d_fmt.width), f"d_fmt {spec.d_fmt}"),
            Constant("y_width_c", pos, str(spec.y_fmt.width), f"y_fmt {spec.y_fmt}"),
            Constant("y_frac_bits_c", "integer", str(spec.y_fmt.frac_bits), "y = word * 2**-y_frac_bits_c"),
            Constant("class_width_c", pos, str(spec.class_bits), "class 1..K"),
        )),
        ConstantGroup("rule products: p_1 = mu, p_k = (p_(k-1) * mu) >> shift, k = 2..n", (
            Constant("prod_stages_c", pos, str(stages), "registered product stages, max(n - 1, 1)"),
            Constant("prod_max_width_c", pos, str(max(widths)), "widest stage"),
            Constant("stage_width_c", f"integer_vector(0 to {stages})", int_vector_literal(widths),
                     "width of p_1 .. p_n" if n > 1 else "n = 1: mu through one register"),
            Constant("stage_shift_c", f"integer_vector(0 to {stages})", int_vector_literal(shifts),
                     "right shift of p_k (index 0 unused)"),
            Constant("rule_mf_c", f"integer_vector(0 to {R * n - 1})", _wrap_vector(rule_mf, per_line=3 * n),
                     "MF index of input i in rule r at r * n + i (last input fastest)"),
            Constant("rule_prefix_c", f"integer_vector(0 to {(stages + 1) * R - 1})",
                     _wrap_vector(prefix_representatives(n, m), per_line=max(m, 9)),
                     "at s * R + r: the rule whose register holds rule r's p_(s+1) (shared prefixes)"),
        )),
        ConstantGroup("sum of products", (
            Constant("sop_steps_c", nat, str(len(half)), "halving accumulations, ceil(log2 R)"),
            Constant("sop_half_c", f"integer_vector(0 to {max(len(half), 1) - 1})", int_vector_literal(half),
                     "partner offset of each accumulation"),
        )),
        ConstantGroup("divider", (
            Constant("div_shift_c", "integer", str(spec.div_shift), "y = trunc(|N| * 2**div_shift_c / D)"),
            Constant("div_quotient_bits_c", pos, str(spec.div_quotient_bits), "one pipeline stage per bit"),
            Constant("div_dividend_bits_c", pos, str(spec.div_dividend_bits), "width of |N| * 2**div_shift_c"),
        )),
        ConstantGroup("latency (cycles) and the controller schedule (start accepted in cycle 0)", (
            Constant("lat_mf_rom_c", pos, str(lat.mf_rom)),
            Constant("lat_rule_product_c", pos, str(lat.rule_product)),
            Constant("lat_sum_of_products_c", pos, str(lat.sum_of_products)),
            Constant("lat_divider_c", pos, str(lat.divider)),
            Constant("lat_argmax_c", pos, str(lat.argmax)),
            Constant("latency_core_c", pos, str(sched.latency_core), "start to a core's done"),
            Constant("latency_c", pos, str(spec.latency_cycles), "start to the accelerator's done (LATENCY)"),
            Constant("initiation_interval_c", pos, str(archs.get(spec.arch).initiation_interval(spec.latency_cycles)),
                     "cycles between accepted feature vectors"),
            Constant("t_rst_c", nat, str(sched.t_rst), "rst"),
            Constant("t_mult_c", pos, str(sched.t_mult), "first CE_mult"),
            Constant("t_prod_c", pos, str(sched.t_prod), "CE with is_prod"),
            Constant("n_ce_c", pos, str(sched.n_ce), "cycles of CE"),
            Constant("t_div_c", pos, str(sched.t_div), "CE_div"),
        )),
        ConstantGroup("identification", (
            Constant("spec_hash_c", "string", f'"{spec.spec_hash}"', "SHA-256 of the design spec"),
            Constant("spec_hash32_c", "std_logic_vector(31 downto 0)", f'x"{spec.spec_hash32:08X}"',
                     "the SPEC_HASH register"),
            Constant("rom_dir_default_c", "string", f'"{ROM_SUBDIR}/"', "default folder of the ROM init files"),
        )),
    ]
    arch = archs.get(spec.arch)
    if arch.constants is not None:
        title, consts = arch.constants(spec)
        groups.append(ConstantGroup(title, tuple(_vhdl_constant(c) for c in consts)))
    regs = [Constant("axi_addr_width_c", pos, str(spec.regmap.addr_bits), "byte-address bits of the register map")]
    for r in spec.regmap:
        regs.append(Constant(f"reg_{r.name.lower()}_offset_c", nat, f"16#{r.offset:02X}#", f"{r.access} {r.name}"))
        if r.constant:
            regs.append(Constant(f"reg_{r.name.lower()}_value_c", "std_logic_vector(31 downto 0)",
                                 f'x"{r.reset:08X}"', r.description))
    groups.append(ConstantGroup("AXI4-Lite register map (byte offsets)", tuple(regs)))
    return groups


_FEATURE_RE = re.compile(r"FEATURE_(\d+)$")
_OUTPUT_RE = re.compile(r"OUTPUT_(\d+)$")


def _bits(msb: int, lsb: int, scalar: bool = False) -> str:
    """A VHDL index (``scalar``: a std_logic bit) or slice of a 32-bit word."""
    if scalar:
        if msb != lsb:
            raise SpecError(f"a one-bit field was expected at bits [{msb}:{lsb}]")
        return f"({lsb})"
    return f"({msb} downto {lsb})"


def _register_binding(spec: DesignSpec, r: Register) -> dict[str, Any]:
    """How the AXI decoder reads and writes register *r* (VHDL expressions of the top)."""
    read: list[dict[str, Any]] = []
    write: list[dict[str, Any]] = []
    fm = _FEATURE_RE.match(r.name)
    om = _OUTPUT_RE.match(r.name)
    if r.constant:
        read.append({"bits": "(31 downto 0)", "msb": 31, "lsb": 0, "expr": f"reg_{r.name.lower()}_value_c"})
    elif r.name == "CONTROL":
        targets = {"start": "start_r", "soft_reset": "soft_reset_r"}
        for f in r.fields:
            if f.name not in targets or f.width != 1 or not f.self_clearing:
                raise SpecError(f"VHDL emitter: CONTROL field {f.name} has no binding")
            write.append({"pulse": True, "lsb": f.lsb, "msb": f.msb, "byte": f.lsb // 8, "target": targets[f.name]})
    elif r.name == "STATUS":
        exprs = {"busy": ("busy_v", True), "done": ("done_v", True), "dz": ("dz_v", False)}
        for f in r.fields:
            if f.name not in exprs:
                raise SpecError(f"VHDL emitter: STATUS field {f.name} has no binding")
            if f.name == "dz" and f.width != spec.n_cores:
                raise SpecError("VHDL emitter: STATUS.dz must have one bit per core")
            expr, scalar = exprs[f.name]
            read.append({"bits": _bits(f.msb, f.lsb, scalar), "msb": f.msb, "lsb": f.lsb, "expr": expr})
    elif r.name == "CLASS":
        (f,) = r.fields
        if f.width != spec.class_bits:
            raise SpecError("VHDL emitter: CLASS field width != class_bits")
        read.append({"bits": _bits(f.msb, f.lsb), "msb": f.msb, "lsb": f.lsb, "expr": "class_v"})
    elif fm:
        i = int(fm.group(1))
        (f,) = r.fields
        if i >= spec.n_inputs or f.width != spec.input_bits:
            raise SpecError(f"VHDL emitter: {r.name} does not match the inputs")
        read.append({"bits": _bits(f.msb, f.lsb), "msb": f.msb, "lsb": f.lsb, "expr": f"feature({i})"})
        write.append({"pulse": False, "lsb": f.lsb, "msb": f.msb, "byte": f.lsb // 8, "target": f"feature_r({i})"})
    elif om:
        k = int(om.group(1))
        (f,) = r.fields
        if k >= spec.n_cores or f.width < spec.y_fmt.width:
            raise SpecError(f"VHDL emitter: {r.name} does not match the cores")
        read.append({"bits": _bits(f.msb, f.lsb), "msb": f.msb, "lsb": f.lsb,
                     "expr": f"std_logic_vector(resize(signed(y_all({k})), {f.width}))"})
    else:
        raise SpecError(f"VHDL emitter: register {r.name} has no binding")
    if r.access == "WO":
        read = []
    return {"name": r.name, "word": r.offset // 4, "offset": r.offset, "offset_hex": f"{r.offset:02X}",
            "access": r.access, "description": r.description, "read": read, "write": write,
            "writable": r.access in ("RW", "WO")}


def build_design(spec: DesignSpec, design: str = DEFAULT_DESIGN) -> VhdlDesign:
    """The IR of *spec* for the templates of ``spec.arch``."""
    arch = archs.get(spec.arch)
    if not spec.spec_hash:
        raise SpecError("the design spec has no spec_hash (build it with build_spec)")
    name = _vhdl_id(design)
    sched = arch.schedule(spec)
    K, n, m = spec.n_cores, spec.n_inputs, spec.n_mfs
    mu_files = [{"core": k, "inp": i, "mf": j, "name": mu_rom_name(k, i, j)}
                for k in range(K) for i in range(n) for j in range(m)]
    c_files = [{"core": k, "name": c_rom_name(k)} for k in range(K)]
    package = {
        "name": f"{name}_pkg",
        "groups": _package_groups(spec, sched, name),
        "mu_files": mu_files,
        "c_files": c_files,
        "latency_core": sched.latency_core,
        "latency_total": spec.latency_cycles,
    }
    axi = {"registers": [_register_binding(spec, r) for r in spec.regmap]}
    rom_files = {f"{ROM_SUBDIR}/{path}": text for path, text in rom_mod.rom_files(spec).items()}
    return VhdlDesign(name=name, arch=spec.arch, package=package, axi=axi, schedule=sched, rom_files=rom_files)


# ---- writing ---------------------------------------------------------------------------------------
def _out_name(template: str) -> str:
    """Emitted file name of *template* (a template in a subfolder keeps only its name)."""
    return template.rsplit("/", 1)[-1]


def render_design(spec: DesignSpec, design: str = DEFAULT_DESIGN) -> dict[str, str]:
    """Every emitted file of *spec* as ``{relative path: text}`` (sources in compile order)."""
    ir = build_design(spec, design)
    tpl = arch_templates(spec.arch)
    env = environment("vhdl")
    banner = banner_mod.banner(spec, comment="--")
    ctx = {"banner": banner.rstrip("\n"), "pkg": ir.package, "axi": ir.axi, "spec": spec}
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
    files[FOLDER_INFO] = folder_info_text("vhdl", spec, files, design=_vhdl_id(design), top=arch.templates.top,
                                          n_cores=spec.n_cores, latency_cycles=spec.latency_cycles,
                                          initiation_interval=arch.initiation_interval(spec.latency_cycles))
    files[manifest_mod.MANIFEST_NAME] = manifest_mod.manifest_of(spec, files, kind="vhdl")
    return files


def emit_vhdl(spec: DesignSpec, out_dir: str | Path, *, design: str = DEFAULT_DESIGN,
              force: bool = False) -> list[Path]:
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
