"""``stream``: fully pipelined (II = 1), a new feature vector every clock.

The sums of products through an adder tree of ``sop_fan_in`` registers per level, a divider
resolving ``div_bits_per_stage`` quotient bits per register (radix-2^b restoring steps): the
same integers in every stage as ``paper`` (exact N and D; the radix-2 quotient), so the
reference's stage functions are the paper's. Shares ``mf_rom``, ``rule_product``,
``argmax``, the package, the AXI top and the testbenches; its own sums, divider, core and
accelerator (entity ``accelerator``, same ports) live in ``templates/vhdl/stream/``. The
general model (min AND, max and probor OR rules, rule weights, wtsum, first-order consequents:
:func:`lin_read_cycle`) in both pipelines, at no extra latency. ``docs/datapath.md``, section ``stream``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping

from dsgen.archs import paper
from dsgen.archs.base import Architecture, ConstantSpec, Schedule, TemplateSet, pipeline_schedule
from dsgen.errors import SpecError

if TYPE_CHECKING:  # pragma: no cover
    from dsgen.quantized.design import DesignSpec, StageLatency

#: Default parameters: registers summed per adder-tree register; quotient bits per divider register.
PARAMS: dict[str, int] = {"sop_fan_in": 4, "div_bits_per_stage": 4}
#: ``pipeline``: 0 the standard pipeline, 1 the deep one (``--pipeline deep``; left out of the
#: spec at 0, so the standard designs keep their hash).
OPTIONAL_PARAMS: dict[str, int] = {"pipeline": 0}
#: The ``--pipeline`` names, by the value of the ``pipeline`` parameter.
PIPELINES: tuple[str, ...] = ("standard", "deep")
#: The deep pipeline's parameters: fan-in 2 (one adder per tree register) and one quotient bit
#: per divider register (a non-restoring step: one carry chain, no multiplexer after it), with
#: the deep templates' registers (the ROM's output, M and P per product, the split sums):
#: every register-to-register path within one DSP48E1 or about half a 48-bit carry chain
#: (Yosys sta, cell delays: ``benchmarks/hardware.md``).
DEEP_PARAMS: dict[str, int] = {"pipeline": 1, "sop_fan_in": 2, "div_bits_per_stage": 1}
#: The deep pipeline's goal for the slowest register-to-register path, cell delays only (Yosys
#: sta): 400 MHz, the block RAM's limit on a -1 Zynq-7000 (its clock-to-out, 2.45 ns, is the floor).
DEEP_TARGET_NS: float = 2.5
#: Deep pipeline: registers per product (rule products and the N, D sums: M and P).
DEEP_PRODUCT_REGS: int = 2
#: Deep pipeline: the divider's extra registers: two for |N| (the low half with its carry, then
#: the high half), one at the output (the saturation decisions and -q, then y).
DEEP_DIVIDER_REGS: int = 3
#: Deep pipeline: the adder tree's sums in two halves, the high halves one cycle behind (one
#: register more for N and D).
DEEP_SPLIT_SUM_REGS: int = 1
#: Deep pipeline: registers of the argmax (the pairwise compares, then the class).
DEEP_ARGMAX_REGS: int = 2
#: Deep pipeline: registers of the MF ROM read (the block RAM and its output register).
DEEP_ROM_REGS: int = 2


def is_deep(params: Mapping[str, int]) -> bool:
    """Whether *params* (``spec.arch_params`` of a stream design) ask for the deep pipeline."""
    return ARCH.param(params, "pipeline") == 1


def pipeline_params(pipeline: str) -> dict[str, int]:
    """The ``arch_params`` overrides of ``--pipeline NAME`` (none for ``standard``): what
    ``--arch-param pipeline=NAME`` gives (``Architecture.parse_params``)."""
    if pipeline not in PIPELINES:
        raise SpecError(f"pipeline {pipeline!r}: expected one of {', '.join(PIPELINES)}")
    return {k: v for k, v in ARCH.parse_params([f"pipeline={pipeline}"]).items() if ARCH.optional_params.get(k) != v}


def sop_lengths(n_rules: int, fan_in: int) -> tuple[int, ...]:
    """Registers per level of the sum of products: ``R``, ``ceil(R / f)``, ..., 1."""
    out = [n_rules]
    while out[-1] > 1:
        out.append(-(-out[-1] // fan_in))
    return tuple(out)


def div_stages(div_quotient_bits: int, bits_per_stage: int) -> int:
    """Quotient registers of the divider: ``ceil(Q / bits_per_stage)``."""
    return -(-div_quotient_bits // bits_per_stage)


def lin_levels(n_inputs: int, params: Mapping[str, int]) -> int:
    """Adder-tree levels of the first-order consequents ``f_r = c_r + sum_i lin_ri * code_i``:
    none in the standard pipeline (one register: the products and their sum in one cycle, as
    ``paper``), ``ceil(log2(n + 1))`` fan-in-2 levels over the ``n`` products and ``c_r`` in
    the deep one (after the products' M and P registers)."""
    return (n_inputs).bit_length() if is_deep(params) else 0


def lin_cycles(n_inputs: int, params: Mapping[str, int]) -> int:
    """Registers from the codes to ``f``: 1 (standard), M, P and the tree levels (deep)."""
    return DEEP_PRODUCT_REGS + lin_levels(n_inputs, params) if is_deep(params) else 1


def lin_read_cycle(spec: "DesignSpec") -> int:
    """The cycle after entry in which the first-order consequents read the (delayed) codes: ``f``
    is computed so that it is valid exactly when ``w`` is (``t_prod``, the N products load), which
    costs no latency (the products of the rules take at least as many cycles) and only code delay
    registers (``n`` codes, not ``R`` words of ``f``)."""
    at = schedule(spec).t_prod - lin_cycles(spec.n_inputs, spec.arch_params)
    if at < 0:  # pragma: no cover - t_prod >= lin_cycles for every n (mf_rom + rule_product)
        raise SpecError(f"first-order consequents: {lin_cycles(spec.n_inputs, spec.arch_params)} registers do not fit "
                        f"before the products (cycle {schedule(spec).t_prod})")  # fmt: skip
    return at


#: The values each parameter takes: the adder tree's fan-in 2..16, 1..8 quotient bits per
#: divider register, a pipeline of :data:`PIPELINES` (checked by ``Architecture.resolve_params``).
PARAM_RANGES: dict[str, tuple[int, int]] = {
    "sop_fan_in": (2, 16),
    "div_bits_per_stage": (1, 8),
    "pipeline": (0, len(PIPELINES) - 1),
}


def latency(n_inputs: int, n_rules: int, div_quotient_bits: int, params: Mapping[str, int]) -> "StageLatency":
    """Cycles per stage: products, one register per adder-tree level, divider registers + 2;
    the deep pipeline adds the ROM's output register and a second register per product."""
    from dsgen.quantized.design import StageLatency

    regs = DEEP_PRODUCT_REGS if is_deep(params) else 1
    return StageLatency(
        mf_rom=DEEP_ROM_REGS if is_deep(params) else 1,
        rule_product=regs * (n_inputs - 1) if n_inputs > 1 else 1,
        sum_of_products=len(sop_lengths(n_rules, params["sop_fan_in"]))
        + (regs - 1 + DEEP_SPLIT_SUM_REGS if is_deep(params) else 0),
        divider=div_stages(div_quotient_bits, params["div_bits_per_stage"])
        + 2
        + (DEEP_DIVIDER_REGS if is_deep(params) else 0),
        argmax=DEEP_ARGMAX_REGS if is_deep(params) else 1,
    )


def schedule(spec: "DesignSpec") -> Schedule:
    """The pipeline schedule: the cycle each stage's input is valid.

    ``t_mult``: mu valid (first product stage), ``t_prod``: w valid (the sums' product
    registers load), ``n_ce``: registers of the sums (products + adder-tree levels),
    ``t_div``: N and D valid (the divider's input register loads).
    """
    lat, p = spec.latency, spec.arch_params
    expected = latency(spec.n_inputs, spec.n_rules, spec.div_quotient_bits, p)
    if lat.sum_of_products != expected.sum_of_products:
        raise SpecError(
            f"sum_of_products latency {lat.sum_of_products} != product registers + adder-tree levels "
            f"= {expected.sum_of_products}"
        )
    if lat.divider != expected.divider:
        raise SpecError(f"divider latency {lat.divider} != ceil(Q / {p['div_bits_per_stage']}) + 2 (+ 3 deep)")
    if not is_deep(p):
        return pipeline_schedule(spec)
    if (lat.mf_rom, lat.rule_product) != (expected.mf_rom, expected.rule_product):
        raise SpecError(f"deep pipeline: mf_rom, rule_product latencies {lat.mf_rom}, {lat.rule_product} != "
                        f"{expected.mf_rom}, {expected.rule_product}")  # fmt: skip
    return pipeline_schedule(spec, product_cycles=DEEP_PRODUCT_REGS)


def constants(spec: "DesignSpec") -> tuple[str, tuple[ConstantSpec, ...]]:
    """The package constants of the adder tree and the multi-bit divider (and of the deep
    pipeline's extra registers)."""
    p = spec.arch_params
    lens = sop_lengths(spec.n_rules, p["sop_fan_in"])
    deep = (
        (
            ConstantSpec("stream_prod_regs_c", "positive", DEEP_PRODUCT_REGS, "deep pipeline: registers per product"),
            ConstantSpec(
                "stream_code_delays_c",
                "positive",
                max(DEEP_PRODUCT_REGS * (spec.n_inputs - 2), 1, lin_read_cycle(spec) if spec.is_linear else 0),
                "deep pipeline: code delay registers (ROMs of inputs >= 2 read late)"
                + (", the first-order consequents' codes" if spec.is_linear else ""),
            ),
        )
        if is_deep(p)
        else ()
    )
    linear = (
        (
            ConstantSpec(
                "stream_lin_at_c",
                "natural",
                lin_read_cycle(spec),
                "first-order consequents: cycle their registers read the (delayed) codes",
            ),
            ConstantSpec(
                "stream_lin_levels_c",
                "natural",
                lin_levels(spec.n_inputs, p),
                "first-order consequents: adder-tree levels",
            ),
        )
        if spec.is_linear
        else ()
    )
    return (
        "stream pipeline: sums through an adder tree, a multi-bit divider",
        deep
        + linear
        + (
            ConstantSpec("stream_sop_fan_in_c", "positive", p["sop_fan_in"], "registers summed per tree register"),
            ConstantSpec("stream_sop_levels_c", "natural", len(lens) - 1, "adder-tree levels after the products"),
            ConstantSpec("stream_sop_len_c", "vector", lens, "registers per level (level 0: the products)"),
            ConstantSpec(
                "stream_div_bits_c", "positive", p["div_bits_per_stage"], "quotient bits per divider register"
            ),
            ConstantSpec(
                "stream_div_stages_c",
                "positive",
                div_stages(spec.div_quotient_bits, p["div_bits_per_stage"]),
                "divider quotient registers",
            ),
        ),
    )


ARCH = Architecture(
    name="stream",
    config_id=1,
    summary="fully pipelined: adder trees and a multi-bit divider, one vector per cycle",
    params=PARAMS,
    latency=latency,
    initiation_interval=lambda latency_cycles: 1,
    schedule=schedule,
    templates=TemplateSet(
        package="package",
        entities=(
            "mf_rom",
            "rule_product",
            "argmax",
            "stream/stream_sop",
            "stream/stream_divider",
            "stream/stream_core",
            "stream/accelerator",
            "anfis_axi",
        ),
        testbenches=("tb_accelerator", "tb_anfis_axi", "stream/tb_stream"),
        top="anfis_axi",
    ),
    reference=paper.reference_stages,
    constants=constants,
    streaming_testbench="tb_stream",
    optional_params=OPTIONAL_PARAMS,
    param_ranges=PARAM_RANGES,
    param_names={"pipeline": PIPELINES},
    param_presets={"pipeline": {1: {k: v for k, v in DEEP_PARAMS.items() if k != "pipeline"}}},
)


#: The AXI4-Stream top of an ``interface: axis`` design and its backpressure testbench
#: (``templates/vhdl/axis/``); the AXI4-Lite top and every other file stay in the folder.
AXIS_TOP: str = "anfis_axis"
AXIS_ENTITY: str = "axis/anfis_axis"
AXIS_TESTBENCH: str = "axis/tb_axis"


#: The deep pipeline's rule products (M and P register per product) replace ``rule_product``.
DEEP_RULE_PRODUCT: str = "stream/stream_rule_product"


def deep_templates(base: TemplateSet) -> TemplateSet:
    """*base* with the deep pipeline's rule products in place of ``rule_product``."""
    return TemplateSet(
        package=base.package,
        entities=tuple(DEEP_RULE_PRODUCT if e == "rule_product" else e for e in base.entities),
        testbenches=base.testbenches,
        top=base.top,
    )


def axis_templates(base: TemplateSet) -> TemplateSet:
    """*base* with the AXI4-Stream top added after its entities (the synthesis top) and its
    testbench after its testbenches."""
    return TemplateSet(
        package=base.package,
        entities=base.entities + (AXIS_ENTITY,),
        testbenches=base.testbenches + (AXIS_TESTBENCH,),
        top=AXIS_TOP,
    )
