"""The language-neutral emission IR: what is built, not how a language spells it.

:func:`build_ir` turns a :class:`~dsgen.quantized.design.DesignSpec` into a :class:`DesignIR`:
the design's named integer constants (dimensions, widths, the product structure, the sums'
steps, the divider, latency and the controller schedule, identification, the architecture's
own constants, the register map), the register bindings (which signal each field of each
register reads or drives), the schedule and the ROM images. Writers format it: the VHDL
writer (:mod:`dsgen.emit.vhdl`) maps a constant's ``kind`` to a VHDL type and literal and a
binding's ``source`` to a VHDL expression; a Verilog writer would reuse everything here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Sequence, Union

from dsgen import archs
from dsgen.archs import ConstantSpec, Schedule
from dsgen.archs.paper import halving_steps
from dsgen.emit import rom as rom_mod
from dsgen.errors import SpecError
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.regmap import Register

#: Folder of the ROM init files inside an emitted folder.
ROM_SUBDIR = "rom"

ConstValue = Union[int, tuple[int, ...], str]

#: Kinds of constant: the integer kinds of :class:`dsgen.archs.ConstantSpec` and these.
KINDS: tuple[str, ...] = ("positive", "natural", "integer", "vector", "offset", "word32", "string")


@dataclass(frozen=True)
class Const:
    """One named constant of the design.

    ``kind``: ``positive``/``natural``/``integer`` (an int), ``vector`` (a tuple of ints;
    ``per_line`` entries per line when the writer wraps it), ``offset`` (a byte address),
    ``word32`` (a 32-bit register word), ``string``.
    """

    name: str
    kind: str
    value: ConstValue
    comment: str = ""
    per_line: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise SpecError(f"constant {self.name}: unknown kind {self.kind!r}")


@dataclass(frozen=True)
class ConstGroup:
    title: str
    constants: tuple[Const, ...]


@dataclass(frozen=True)
class FieldRead:
    """A register field the bus reads: bits ``msb..lsb`` of the word come from ``source``.

    ``source``: ``constant`` (the register's constant value), ``busy``, ``done``, ``dz``,
    ``class``, ``feature`` (input ``index``'s latched code), ``output`` (core ``index``'s y,
    sign-extended to the field). ``scalar``: a one-bit field read from a single bit.
    """

    msb: int
    lsb: int
    source: str
    index: int | None = None
    scalar: bool = False


@dataclass(frozen=True)
class FieldWrite:
    """A register field the bus writes: bits ``msb..lsb`` drive ``target`` (``start``,
    ``soft_reset``: one-cycle pulses; ``feature``: input ``index``'s code register)."""

    msb: int
    lsb: int
    target: str
    pulse: bool
    index: int | None = None


@dataclass(frozen=True)
class RegisterBinding:
    """How the bus slave implements one register of the map."""

    name: str
    offset: int
    access: str
    description: str
    reads: tuple[FieldRead, ...]
    writes: tuple[FieldWrite, ...]


@dataclass(frozen=True)
class DesignIR:
    """Everything a writer needs to emit one design (see the module doc)."""

    arch: str
    schedule: Schedule
    groups: tuple[ConstGroup, ...]
    registers: tuple[RegisterBinding, ...]
    rom_files: dict[str, str]  # relative path -> text


# ---- structure ------------------------------------------------------------------------------------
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


def rule_prefix_representatives(rule_mf: Sequence[Sequence[int]], ops: Sequence[str] | None = None) -> tuple[int, ...]:
    """:func:`prefix_representatives` of any rule list (``docs/rules.md``): ``rep[s * R + r]`` is
    the first rule whose tables of inputs 0..s are rule r's (the grid's order gives the same) and,
    with *ops* (each rule's stage op, OR rules), whose op is rule r's from stage 1 on."""
    n = len(rule_mf[0])
    out: list[int] = []
    for s in range(max(n - 1, 1) + 1):
        first: dict[tuple, int] = {}
        out.extend(
            first.setdefault((tuple(row[: s + 1]), ops[r] if ops is not None and s > 0 else ""), r)
            for r, row in enumerate(rule_mf)
        )
    return tuple(out)


def spec_prefix_representatives(spec: DesignSpec) -> tuple[int, ...]:
    """The shared prefixes of *spec*'s rules (the grid's :func:`prefix_representatives`)."""
    if spec.rule_connectives:
        return rule_prefix_representatives(spec.rule_mf, spec.rule_ops)
    if spec.is_grid:
        return prefix_representatives(spec.n_inputs, spec.n_mfs)
    return rule_prefix_representatives(spec.rule_mf)


def multiplier_count(spec: DesignSpec) -> dict[str, int]:
    """Multipliers (``*`` operators instantiated, one DSP48 each) per core and in total.

    Counted from the emitted structure: the rule-product stage ``s`` has one product per
    distinct prefix of ``s + 2`` MF indices (shared prefixes, ``m**(s + 2)``; none for
    n = 1), the N sum one per rule, the D sum none (``v = 1``), the divider none. The same
    for ``paper`` and ``stream`` (both keep every product of one vector in parallel). With
    ``shared_premises`` (``paper``, ``stream``) the rule products are built once and the N sums once per
    output: ``total`` is ``rule_product + K R`` (``per_core`` still counts one output alone).
    """
    n, R = spec.n_inputs, spec.n_rules
    reps = spec_prefix_representatives(spec)
    rule = sum(len(set(reps[s * R : (s + 1) * R])) for s in range(1, n)) if n > 1 else 0
    per_core = rule + R
    return {
        "rule_product": rule,
        "sum_n": R,
        "sum_d": 0,
        "divider": 0,
        "per_core": per_core,
        "total": rule + R * spec.n_cores if spec.shared_premises else per_core * spec.n_cores,
    }


# ---- constants ------------------------------------------------------------------------------------
def _arch_const(c: ConstantSpec) -> Const:
    return Const(c.name, c.kind, c.value, c.comment)


def linear_acc_width(spec: DesignSpec) -> int:
    """Width of the first-order consequent's running sum in the VHDL: a product
    ``lin_ri * code_i`` (``c_fmt`` times an unsigned code) alone can exceed ``f_fmt`` (``f`` is
    bounded with its constant term), so the sum is formed wide and ``f`` is its low ``f_fmt`` bits
    (exact: every ``f_r`` fits ``f_fmt``)."""
    assert spec.f_fmt is not None
    term = spec.c_fmt.width + spec.input_bits + 1
    return max(spec.f_fmt.width, term + spec.n_inputs.bit_length())


def package_constants(spec: DesignSpec, sched: Schedule) -> tuple[ConstGroup, ...]:
    """The named constants of *spec* (see the module doc), in groups, in package order."""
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
    rule_mf = tuple(j for row in spec.rule_mf for j in row)
    lat = spec.latency
    arch = archs.get(spec.arch)
    pos, nat = "positive", "natural"
    groups = [
        ConstGroup(
            "dimensions",
            (
                Const("n_inputs_c", pos, n, "n"),
                Const("n_mfs_c", pos, m, "m, MFs per input"),
                Const("n_rules_c", pos, R, "R = m**n"),
                Const("n_cores_c", pos, K, "K, one core per cluster"),
                Const("input_bits_c", pos, spec.input_bits, f"Wx, in_fmt {spec.in_fmt}"),
            ),
        ),
        ConstGroup(
            "word widths (formats (S,I,F) of docs/datapath.md)",
            (
                Const("mu_width_c", pos, spec.mu_fmt.width, f"mu_fmt {spec.mu_fmt}"),
                Const("w_width_c", pos, spec.w_fmt.width, f"w_fmt {spec.w_fmt}"),
                Const("c_width_c", pos, spec.c_fmt.width, f"c_fmt {spec.c_fmt}"),
            )
            + (
                (
                    Const("f_width_c", pos, spec.f_fmt.width, f"f_fmt {spec.f_fmt}, first-order consequents"),
                    Const(
                        "lin_acc_width_c",
                        pos,
                        linear_acc_width(spec),
                        "partial sums of f_r = c_r + sum_i lin_ri * code_i (any sign mix)",
                    ),
                )
                if spec.f_fmt is not None
                else ()
            )
            + (
                Const("n_width_c", pos, spec.n_fmt.width, f"n_fmt {spec.n_fmt}"),
                Const("d_width_c", pos, spec.d_fmt.width, f"d_fmt {spec.d_fmt}"),
                Const("y_width_c", pos, spec.y_fmt.width, f"y_fmt {spec.y_fmt}"),
                Const("y_frac_bits_c", "integer", spec.y_fmt.frac_bits, "y = word * 2**-y_frac_bits_c"),
                Const("class_width_c", pos, spec.class_bits, "class 1..K"),
            ),
        ),
        ConstGroup(
            "rule products: p_1 = mu, p_k = (p_(k-1) * mu) >> shift, k = 2..n",
            (
                Const("prod_stages_c", pos, stages, "registered product stages, max(n - 1, 1)"),
                Const("prod_max_width_c", pos, max(widths), "widest stage"),
                Const(
                    "stage_width_c",
                    "vector",
                    tuple(widths),
                    "width of p_1 .. p_n" if n > 1 else "n = 1: mu through one register",
                ),
                Const("stage_shift_c", "vector", tuple(shifts), "right shift of p_k (index 0 unused)"),
                Const(
                    "rule_mf_c",
                    "vector",
                    rule_mf,
                    "MF index of input i in rule r at r * n + i (last input fastest)",
                    per_line=3 * n,
                ),
                Const(
                    "rule_prefix_c",
                    "vector",
                    spec_prefix_representatives(spec),
                    "at s * R + r: the rule whose register holds rule r's p_(s+1) (shared prefixes)",
                    per_line=max(m, 9),
                ),
            )
            + (
                (
                    Const(
                        "rule_or_c",
                        "vector",
                        spec.rule_or_words,
                        f"0: an AND rule ({spec.and_method}); an OR rule ({spec.or_method}): "
                        + ("V_r, w = V_r - p_n" if spec.or_method == "probor" else "1"),
                        per_line=16,
                    ),
                )
                if spec.rule_connectives
                else ()
            ),
        ),
        ConstGroup(
            "sum of products",
            (
                Const("sop_steps_c", nat, len(half), "halving accumulations, ceil(log2 R)"),
                Const("sop_half_c", "vector", half, "partner offset of each accumulation"),
            ),
        ),
        ConstGroup(
            "divider",
            (
                Const("div_shift_c", "integer", spec.div_shift, "y = trunc(|N| * 2**div_shift_c / D)"),
                Const("div_quotient_bits_c", pos, spec.div_quotient_bits, "one pipeline stage per bit"),
                Const("div_dividend_bits_c", pos, spec.div_dividend_bits, "width of |N| * 2**div_shift_c"),
            )
            + (
                (Const("y_dz_c", "vector", spec.y_dz, "y of core k when no rule fires (D = 0): its range's midpoint"),)
                if spec.y_dz
                else ()
            )
            + (
                (Const("d_one_c", "positive", spec.d_one, "wtsum: the divisor 1.0 of w_fmt (y = N)"),)
                if spec.defuzz == "wtsum"
                else ()
            ),
        ),
        ConstGroup(
            "latency (cycles) and the controller schedule (start accepted in cycle 0)",
            (
                Const("lat_mf_rom_c", pos, lat.mf_rom),
                Const("lat_rule_product_c", pos, lat.rule_product),
                Const("lat_sum_of_products_c", pos, lat.sum_of_products),
                Const("lat_divider_c", pos, lat.divider),
                Const("lat_argmax_c", pos, lat.argmax),
                Const("latency_core_c", pos, sched.latency_core, "start to a core's done"),
                Const("latency_c", pos, spec.latency_cycles, "start to the accelerator's done (LATENCY)"),
                Const(
                    "initiation_interval_c",
                    pos,
                    arch.initiation_interval(spec.latency_cycles),
                    "cycles between accepted feature vectors",
                ),
                Const("t_rst_c", nat, sched.t_rst, "rst"),
                Const("t_mult_c", pos, sched.t_mult, "first CE_mult"),
                Const("t_prod_c", pos, sched.t_prod, "CE with is_prod"),
                Const("n_ce_c", pos, sched.n_ce, "cycles of CE"),
                Const("t_div_c", pos, sched.t_div, "CE_div"),
            ),
        ),
        ConstGroup(
            "identification",
            (
                Const("spec_hash_c", "string", spec.spec_hash, "SHA-256 of the design spec"),
                Const("spec_hash32_c", "word32", spec.spec_hash32, "the SPEC_HASH register"),
                Const("rom_dir_default_c", "string", f"{ROM_SUBDIR}/", "default folder of the ROM init files"),
            ),
        ),
    ]
    if arch.constants is not None:
        title, consts = arch.constants(spec)
        groups.append(ConstGroup(title, tuple(_arch_const(c) for c in consts)))
    regs = [Const("axi_addr_width_c", pos, spec.regmap.addr_bits, "byte-address bits of the register map")]
    for r in spec.regmap:
        regs.append(Const(f"reg_{r.name.lower()}_offset_c", "offset", r.offset, f"{r.access} {r.name}"))
        if r.constant:
            regs.append(Const(f"reg_{r.name.lower()}_value_c", "word32", r.reset, r.description))
    groups.append(ConstGroup("AXI4-Lite register map (byte offsets)", tuple(regs)))
    return tuple(groups)


# ---- register bindings ----------------------------------------------------------------------------
_FEATURE_RE = re.compile(r"FEATURE_(\d+)$")
_OUTPUT_RE = re.compile(r"OUTPUT_(\d+)$")


def _one_bit(name: str, msb: int, lsb: int) -> None:
    if msb != lsb:
        raise SpecError(f"register field {name}: a one-bit field was expected at bits [{msb}:{lsb}]")


def register_binding(spec: DesignSpec, r: Register) -> RegisterBinding:
    """Which signal each field of register *r* reads or drives (SpecError for a register or
    field the accelerator has no signal for, or of a width that does not match the spec)."""
    reads: list[FieldRead] = []
    writes: list[FieldWrite] = []
    fm = _FEATURE_RE.match(r.name)
    om = _OUTPUT_RE.match(r.name)
    if r.constant:
        reads.append(FieldRead(31, 0, "constant"))
    elif r.name == "CONTROL":
        for f in r.fields:
            if f.name not in ("start", "soft_reset") or f.width != 1 or not f.self_clearing:
                raise SpecError(f"CONTROL field {f.name} has no binding")
            writes.append(FieldWrite(f.msb, f.lsb, f.name, pulse=True))
    elif r.name == "STATUS":
        for f in r.fields:
            if f.name not in ("busy", "done", "dz"):
                raise SpecError(f"STATUS field {f.name} has no binding")
            if f.name == "dz" and f.width != spec.n_cores:
                raise SpecError("STATUS.dz must have one bit per core")
            scalar = f.name != "dz"
            if scalar:
                _one_bit(f"STATUS.{f.name}", f.msb, f.lsb)
            reads.append(FieldRead(f.msb, f.lsb, f.name, scalar=scalar))
    elif r.name == "CLASS":
        (f,) = r.fields
        if f.width != spec.class_bits:
            raise SpecError("CLASS field width != class_bits")
        reads.append(FieldRead(f.msb, f.lsb, "class"))
    elif fm:
        i = int(fm.group(1))
        (f,) = r.fields
        if i >= spec.n_inputs or f.width != spec.input_bits:
            raise SpecError(f"{r.name} does not match the inputs")
        reads.append(FieldRead(f.msb, f.lsb, "feature", i))
        writes.append(FieldWrite(f.msb, f.lsb, "feature", pulse=False, index=i))
    elif om:
        k = int(om.group(1))
        (f,) = r.fields
        if k >= spec.n_cores or f.width < spec.y_fmt.width:
            raise SpecError(f"{r.name} does not match the cores")
        reads.append(FieldRead(f.msb, f.lsb, "output", k))
    else:
        raise SpecError(f"register {r.name} has no binding")
    if r.access == "WO":
        reads = []
    return RegisterBinding(r.name, r.offset, r.access, r.description, tuple(reads), tuple(writes))


def build_ir(spec: DesignSpec) -> DesignIR:
    """The neutral IR of *spec* (:class:`SpecError` for a spec without a hash)."""
    if not spec.spec_hash:
        raise SpecError("the design spec has no spec_hash (build it with build_spec)")
    sched = archs.get(spec.arch).schedule(spec)
    return DesignIR(
        arch=spec.arch,
        schedule=sched,
        groups=package_constants(spec, sched),
        registers=tuple(register_binding(spec, r) for r in spec.regmap),
        rom_files={f"{ROM_SUBDIR}/{p}": t for p, t in rom_mod.rom_files(spec).items()},
    )
