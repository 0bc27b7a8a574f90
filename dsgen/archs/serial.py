"""``serial``: the area-minimal architecture, one multiply-accumulate unit per core at most.

The same integers in every stage as ``paper`` (the reference's stage functions are the
paper's: MF words, ``p_k = (p_{k-1} * mu_k) >> s_k``, exact ``N`` and ``D``, the radix-2
restoring quotient with its D = 0 and overflow cases, the argmax), computed one operation
per clock by a micro-programmed sequencer:

* **Lanes.** The ``K`` cores are served by ``K / cores_per_mac`` lanes (the reuse knob,
  :data:`PARAMS`): a lane has one multiplier (one DSP48E1 for the default widths), one
  block-RAM ROM holding the MF tables and consequents of its cores, the product registers
  ``P_1..P_n`` of the current rule prefix and the ``N`` and ``D`` accumulators. Its program
  (:func:`core_program`, the same for every lane, run once per core of the lane) walks the
  rules in order (last input fastest) and recomputes only the products whose prefix changed:
  ``LOAD P_1 = mu_{0,j_0}``, ``MUL_k P_{k+1} = (P_k * mu_{k,j_k}) >> s_k`` (k = 1..n-1), and
  per rule ``MAC N += P_n * c_r, D += P_n``: ``m + m**2 + .. + m**n + R`` operations per core
  (66 for n = m = 3).
* **One divider** for the whole accelerator: a sequential radix-2 restoring divider (one
  quotient bit per cycle, the reference's :func:`dsgen.reference.divider` step by step) takes
  the cores' ``N`` and ``D`` in core order as they become final; a running argmax over its
  outputs gives the class (strict ``>``: ties to the lowest core, as the reference).

The general model (``docs/datapath.md``): a rule list walks its rules and recomputes from the
first input whose table changes; min AND makes ``MUL`` a compare; an OR rule's level ``k`` is op
``n + k`` (max, or probor's product; a probor MAC takes ``V_r - P_n``); wtsum loads the divider
with ``d_one`` or 0; first order forms ``f_r`` from the latched codes at each MAC.

``cores_per_mac = 1`` (default): one lane per core, ``K`` multipliers; ``cores_per_mac = K``:
one multiplier for the whole accelerator, the cores one after the other. It must divide ``K``.

Timing (cycle 0: start accepted; everything is static, so the latency is exact): the codes are
latched in cycle 0; program step ``s`` reads its ROM word in cycle ``1 + s`` (the address is
the step's constant base plus, for an MF read, the code of its input), the word is registered
in cycle ``2 + s`` and the operation executes in cycle ``3 + s``. Core ``k`` (local index
``j = k mod cores_per_mac`` in its lane) has its ``N`` and ``D`` from cycle
``3 + (j + 1) P`` (``P`` operations per core). Division ``k`` loads in cycle
``L_k = max(L_{k-1} + Q + 1, ready_k)``, runs ``Q`` restoring steps and writes ``y_k``, ``dz_k``
and the running class in cycle ``L_k + Q + 1`` (which may load the next division); ``done`` is
high one cycle after the last one: latency ``L_{K-1} + Q + 2``. Stage latencies
(:class:`~dsgen.quantized.design.StageLatency`): ``mf_rom`` 3 (start to the first ROM word at
the multiplier), ``rule_product`` n (to the first rule weight), ``sum_of_products`` the rest of
the lane program (to the last core's ``N`` and ``D``), ``divider`` to the last quotient,
``argmax`` 1 (the output register of y, dz, class and done). For the default model:
3 + 3 + 63 + 96 + 1 = 166 cycles.

**Shared premises** (spec field ``shared_premises``: the K networks have the same MF ROMs, a
multi-output FIS): one lane serves every output, the product chain of each rule prefix runs
once and each rule has K MACs, one per output (:func:`shared_program`: ``N_k += P_n * c_rk``
into the lane's accumulator ``N_k``; ``D += P_n`` at the MAC of output 0 only, one ``D``);
``m + .. + m**n + K R`` operations in all (instead of ``K`` times ``m + .. + m**n + R``, or ``K``
lanes), one multiplier, one set of MF tables in the lane ROM. ``cores_per_mac`` must be 1
(the default) or K: both mean this one lane. Output k's ``N_k`` is final after its last MAC
(step ``steps - K + k``); the divider and the running argmax are unchanged.

The lane ROM (:func:`rom_layout`): word ``((j n + i) m + f) 2**Wx + q`` is ``mu[i][f][q]`` of
the lane's local core ``j``, word ``c_base + j R + r`` the consequent ``c_r``; MF words are
zero-extended, consequents sign-extended to ``max(W_mu + 1, W_c)`` bits, the multiplier's signed
B operand. The VHDL builds it at elaboration from the emitted ``rom/`` files, the ones every
architecture writes, so ``dsgen verify`` checks the same files. Templates:
``templates/vhdl/serial/``; the AXI4-Lite top and the testbenches are shared.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping, Sequence

from dsgen.archs import paper
from dsgen.archs.base import Architecture, ConstantSpec, Schedule, TemplateSet
from dsgen.errors import SpecError
from dsgen.quantized.regmap import MAX_CORES

if TYPE_CHECKING:  # pragma: no cover
    from dsgen.quantized.design import DesignSpec, StageLatency

#: The stage ops of an OR rule's levels (op ``n + k``): max, or probor's product of its complement
#: tables (its MAC uses ``w = V_r - P_n``: ``serial_or_top_c``); an AND level (op ``k``) is min or prod.
OR_LEVEL_OPS: tuple[str, ...] = ("max", "probor")
#: Default parameters: cores served by one multiply-accumulate lane (1: one MAC per core).
PARAMS: dict[str, int] = {"cores_per_mac": 1}
#: Cycles from start to the first operation (code latch, ROM read, ROM word register).
PIPELINE_CYCLES: int = 3
#: Largest ``cores_per_mac`` accepted: the register map's most cores (it must divide K anyway).
MAX_CORES_PER_MAC: int = MAX_CORES


@dataclass(frozen=True)
class Step:
    """One operation of a lane program.

    ``op``: ``0`` load ``P_1`` (``mu`` of input 0), ``k = 1..n-1`` product level ``k``
    (``P_{k+1} = (P_k * mu_k) >> s_k``), ``n`` the MAC of rule ``sel`` (``N += P_n * c``,
    ``D += P_n``). ``addr``: the ROM word (MF reads: the table's first word, the code of input
    ``op`` is added). ``core``: the lane's local core. ``sel``: the MF index (reads) or the
    rule (MAC). ``first``/``last``: the first/last MAC of the core.
    """

    op: int
    addr: int
    core: int
    sel: int
    first: bool = False
    last: bool = False


#: A rule list (``docs/rules.md``): per rule, the table of each input (``None``: the grid).
Rules = Sequence[Sequence[int]] | None
#: Per rule the op of its stages where the rules' ops differ (OR rules; ``None``: one op for all).
Ops = Sequence[str] | None


def rule_digits(n_inputs: int, n_mfs: int, rules: Rules = None) -> tuple[tuple[int, ...], ...]:
    """The table of each input in each rule: *rules*, or the grid's (last input fastest)."""
    if rules is not None:
        return tuple(tuple(int(v) for v in row) for row in rules)
    n, m = n_inputs, n_mfs
    return tuple(tuple((r // m ** (n - 1 - i)) % m for i in range(n)) for r in range(m**n))


def ops_per_core(n_inputs: int, n_mfs: int, rules: Rules = None, ops: Ops = None) -> int:
    """Operations of one core: the loads and products of every changed prefix, one MAC per rule
    (the grid: ``m + m**2 + .. + m**n`` and ``m**n``)."""
    if rules is None and ops is None:
        return sum(n_mfs**k for k in range(1, n_inputs + 1)) + n_mfs**n_inputs
    prev: tuple[int, ...] | None = None
    count = 0
    for r, digits in enumerate(rule_digits(n_inputs, n_mfs, rules)):
        count += n_inputs + 1 - (0 if prev is None else _first_changed(digits, prev, ops, r))
        prev = digits
    return count


def _first_changed(digits: tuple[int, ...], prev: tuple[int, ...], ops: Ops = None, r: int = 0) -> int:
    """The first level rule *r* (tables *digits*) cannot take from rule r - 1 (tables *prev*):
    the first table that differs, at most level 1 when the two rules' ops differ (``P_1`` is a
    table word, ``P_2`` on the op's result)."""
    first = next(i for i in range(len(digits)) if digits[i] != prev[i])
    return min(first, 1) if ops is not None and ops[r] != ops[r - 1] else first


def rom_layout(
    n_inputs: int, n_mfs: int, input_bits: int, cores: int, rules: Rules = None, shared: bool = False
) -> tuple[int, int]:
    """``(c_base, depth)`` of a lane ROM holding *cores* cores (see the module doc); *shared*:
    one set of MF tables for all of them (shared premises)."""
    c_base = (1 if shared else cores) * n_inputs * n_mfs * (1 << input_bits)
    return c_base, c_base + cores * len(rule_digits(n_inputs, n_mfs, rules))


def mf_addr(n_inputs: int, n_mfs: int, input_bits: int, core: int, inp: int, mf: int) -> int:
    """First word of the MF table ``(core, inp, mf)`` of a lane ROM."""
    return ((core * n_inputs + inp) * n_mfs + mf) << input_bits


def core_program(
    n_inputs: int, n_mfs: int, input_bits: int, core: int, cores: int, rules: Rules = None, ops: Ops = None
) -> tuple[Step, ...]:
    """The operations of local core *core* of a lane of *cores* cores, in execution order.

    Rules in the reference's order (the grid: last input fastest; a rule list: its order);
    before the MAC of rule r, the products of every level from the first whose table differs
    from rule r - 1's (all of them for r = 0). With *ops*, an OR rule's level ``k`` is op
    ``n + k`` (the lane applies the OR rule's op; its MF read is of input k).
    """
    n, m = n_inputs, n_mfs
    c_base, _ = rom_layout(n, m, input_bits, cores, rules)
    table = rule_digits(n, m, rules)
    R = len(table)
    steps: list[Step] = []
    prev: tuple[int, ...] | None = None
    for r in range(R):
        digits = table[r]
        first_changed = 0 if prev is None else _first_changed(digits, prev, ops, r)
        for level in range(first_changed, n):
            op = n + level if ops is not None and level > 0 and ops[r] in OR_LEVEL_OPS else level
            steps.append(Step(op, mf_addr(n, m, input_bits, core, level, digits[level]), core, digits[level]))
        steps.append(Step(n, c_base + core * R + r, core, r, first=r == 0, last=r == R - 1))
        prev = digits
    return tuple(steps)


def obs_index(step: Step, n_inputs: int, n_mfs: int, n_rules: int | None = None) -> int:
    """The lane's observation register *step* writes: MF word ``(core n + i) m + f`` (reads,
    ``i = op``, ``f = sel``) or rule weight ``core R + r`` (MACs; ``R`` default the grid's
    ``m**n``); the lane's ``mu_o``/``w_o`` order."""
    if step.op != n_inputs:  # an MF read: input op (an OR level n + k: input k)
        return (step.core * n_inputs + step.op % n_inputs) * n_mfs + step.sel
    return step.core * (n_mfs**n_inputs if n_rules is None else n_rules) + step.sel


def shared_program(
    n_inputs: int, n_mfs: int, input_bits: int, cores: int, rules: Rules = None, ops: Ops = None
) -> tuple[Step, ...]:
    """The program of the one lane of *cores* outputs on shared premises (module doc): the
    products of core 0's :func:`core_program` (MF tables of local core 0), and at each of its
    MACs (rule r) one MAC per output k, reading ``c_rk``."""
    n, m = n_inputs, n_mfs
    c_base, _ = rom_layout(n, m, input_bits, cores, rules, shared=True)
    R = len(rule_digits(n, m, rules))
    steps: list[Step] = []
    for s in core_program(n, m, input_bits, 0, 1, rules, ops):
        if s.op != n:  # a load, product or OR level
            steps.append(s)
            continue
        r = s.sel
        steps += [Step(n, c_base + k * R + r, k, r, first=s.first, last=s.last) for k in range(cores)]
    return tuple(steps)


def lane_program(
    n_inputs: int,
    n_mfs: int,
    input_bits: int,
    cores: int,
    rules: Rules = None,
    ops: Ops = None,
    shared: bool = False,
) -> tuple[Step, ...]:
    """The program of a lane of *cores* cores: each core's :func:`core_program` in turn
    (*shared*: :func:`shared_program`)."""
    if shared:
        return shared_program(n_inputs, n_mfs, input_bits, cores, rules, ops)
    return tuple(s for j in range(cores) for s in core_program(n_inputs, n_mfs, input_bits, j, cores, rules, ops))


#: ``cores_per_mac`` in 1..MAX_CORES_PER_MAC (checked by ``Architecture.resolve_params``; that
#: it divides K is checked with the spec).
PARAM_RANGES: dict[str, tuple[int, int]] = {"cores_per_mac": (1, MAX_CORES_PER_MAC)}


def _check_cores(n_cores: int, c: int) -> None:
    if n_cores % c:
        ok = [d for d in range(1, n_cores + 1) if n_cores % d == 0]
        raise SpecError(f"serial parameter cores_per_mac={c} must divide the number of cores {n_cores} (one of {ok})")


@dataclass(frozen=True)
class Timing:
    """The static timing of one design (cycle 0: start accepted; see the module doc)."""

    ops: int  # operations per core, P
    steps: int  # lane program length, cores_per_mac * P
    ready: tuple[int, ...]  # per core: first cycle its N and D are final
    loads: tuple[int, ...]  # per core: the cycle its division loads
    latency: int  # start to done

    @property
    def outputs(self) -> tuple[int, ...]:
        """Per core: the cycle y_k, dz_k (and the running class) are written."""
        q = self.latency - self.loads[-1] - 2
        return tuple(load + q + 1 for load in self.loads)


def timing(
    n_inputs: int,
    n_mfs: int,
    div_quotient_bits: int,
    n_cores: int,
    params: Mapping[str, int],
    rules: Rules = None,
    ops: Ops = None,
    shared: bool = False,
) -> Timing:
    """The :class:`Timing` of a design (:class:`SpecError` if ``cores_per_mac`` does not divide K;
    *shared*: one lane for the K outputs on shared premises, ``cores_per_mac`` 1 or K)."""
    c = params["cores_per_mac"]
    Q = div_quotient_bits
    if shared:
        if c not in (1, n_cores):
            raise SpecError(
                f"serial parameter cores_per_mac={c}: the {n_cores} outputs share their premises and one lane "
                f"computes them all (cores_per_mac 1 or {n_cores})"
            )
        P = ops_per_core(n_inputs, n_mfs, rules, ops) + (n_cores - 1) * len(rule_digits(n_inputs, n_mfs, rules))
        ready = tuple(PIPELINE_CYCLES + P - n_cores + k + 1 for k in range(n_cores))  # after output k's last MAC
        steps = P
    else:
        _check_cores(n_cores, c)
        P = ops_per_core(n_inputs, n_mfs, rules, ops)
        steps = c * P
        ready = tuple(PIPELINE_CYCLES + ((k % c) + 1) * P for k in range(n_cores))
    loads: list[int] = []
    for k in range(n_cores):
        loads.append(ready[k] if k == 0 else max(loads[-1] + Q + 1, ready[k]))
    return Timing(ops=P, steps=steps, ready=ready, loads=tuple(loads), latency=loads[-1] + Q + 2)


def latency(n_inputs: int, n_rules: int, div_quotient_bits: int, params: Mapping[str, int]) -> "StageLatency":
    """Not defined without the number of cores (the divider is shared): see :func:`cores_latency`."""
    raise SpecError("the serial architecture's latency depends on the number of cores (Architecture.stage_latency)")


def cores_latency(
    n_inputs: int,
    n_mfs: int,
    div_quotient_bits: int,
    n_cores: int,
    params: Mapping[str, int],
    rules: Rules = None,
    ops: Ops = None,
    shared: bool = False,
) -> "StageLatency":
    """Cycles per stage (see the module doc), from :func:`timing`."""
    from dsgen.quantized.design import StageLatency

    t = timing(n_inputs, n_mfs, div_quotient_bits, n_cores, params, rules, ops, shared)
    sums_end = PIPELINE_CYCLES + t.steps  # the last core's N and D are final
    return StageLatency(
        mf_rom=PIPELINE_CYCLES,
        rule_product=n_inputs,
        sum_of_products=t.steps - n_inputs,
        divider=t.loads[-1] + div_quotient_bits + 1 - sums_end,
        argmax=1,
    )


def schedule(spec: "DesignSpec") -> Schedule:
    """The schedule constants: first operation, first MAC, program cycles after the first w,
    first division load, last quotient (checked against the spec's latency)."""
    lat = spec.latency
    t = timing(
        spec.n_inputs,
        spec.n_mfs,
        spec.div_quotient_bits,
        spec.n_cores,
        spec.arch_params,
        _spec_rules(spec),
        _spec_ops(spec),
        spec.shared_premises,
    )
    if t.latency != spec.latency_cycles or lat.core != t.latency - lat.argmax:
        raise SpecError(f"serial timing gives {t.latency} cycles, the spec {spec.latency_cycles}")
    return Schedule(
        t_rst=0,
        t_mult=PIPELINE_CYCLES,
        t_prod=PIPELINE_CYCLES + spec.n_inputs,
        n_ce=t.steps - spec.n_inputs,
        t_div=t.loads[0],
        latency_core=lat.core,
    )


def _bits(v: int) -> int:
    """Bits of an unsigned field holding 0..v (at least 1)."""
    return max(1, int(v).bit_length())


def _spec_rules(spec: "DesignSpec") -> Rules:
    """*spec*'s rule list, ``None`` for the grid."""
    return None if spec.is_grid else spec.rule_mf


def _spec_ops(spec: "DesignSpec") -> Ops:
    """*spec*'s per-rule stage ops when some rule is OR, else ``None``."""
    return spec.rule_ops if spec.rule_connectives else None


def constants(spec: "DesignSpec") -> tuple[str, tuple[ConstantSpec, ...]]:
    """The package constants of the lanes, the lane program and the divider."""
    n, m, K = spec.n_inputs, spec.n_mfs, spec.n_cores
    shared = spec.shared_premises
    c = K if shared else spec.arch_params["cores_per_mac"]  # shared premises: one lane for every output
    rules, ops = _spec_rules(spec), _spec_ops(spec)
    prog = lane_program(n, m, spec.input_bits, c, rules, ops, shared)
    c_base, depth = rom_layout(n, m, spec.input_bits, c, rules, shared)
    t = timing(n, m, spec.div_quotient_bits, K, spec.arch_params, rules, ops, shared)
    rom_width = max(spec.mu_fmt.width + 1, spec.c_fmt.width)
    obs = tuple(obs_index(s, n, m, spec.n_rules) for s in prog)
    return (
        "serial: lanes of one multiply-accumulate unit, a lane program, one sequential divider",
        (
            ConstantSpec("serial_cores_per_lane_c", "positive", c, "cores per MAC lane (cores_per_mac)"),
            ConstantSpec("serial_lanes_c", "positive", K // c, "MAC lanes (multipliers)"),
            ConstantSpec("serial_ops_per_core_c", "positive", t.ops, "lane operations per core"),
            ConstantSpec("serial_steps_c", "positive", t.steps, "lane program length"),
            ConstantSpec("serial_rom_depth_c", "positive", depth, "words of a lane ROM"),
            ConstantSpec("serial_rom_addr_bits_c", "positive", _bits(depth - 1), "lane ROM address bits"),
            ConstantSpec("serial_rom_width_c", "positive", rom_width, "lane ROM word: max(W_mu + 1, W_c), signed"),
            ConstantSpec("serial_c_base_c", "natural", c_base, "first consequent word of a lane ROM"),
            ConstantSpec(
                "serial_mf_base_c",
                "vector",
                tuple(
                    mf_addr(n, m, spec.input_bits, j, i, f)
                    for j in range(1 if shared else c)
                    for i in range(n)
                    for f in range(m)
                ),
                "first word of MF table (local core j, input i, MF f) at (j * n + i) * m + f",
            ),
            ConstantSpec(
                "serial_op_bits_c",
                "positive",
                _bits(2 * n - 1 if ops is not None else n),
                "op field: 0 load, 1..n-1 product, n MAC" + (", n+1..2n-1 OR level" if ops is not None else ""),
            ),
            ConstantSpec("serial_obs_bits_c", "positive", _bits(max(obs)), "obs field: observation register"),
            ConstantSpec("serial_core_bits_c", "positive", _bits(c - 1), "local core field"),
            ConstantSpec("serial_prog_op_c", "vector", tuple(s.op for s in prog), "per step: op"),
            ConstantSpec("serial_prog_addr_c", "vector", tuple(s.addr for s in prog), "per step: ROM word base"),
            ConstantSpec("serial_prog_core_c", "vector", tuple(s.core for s in prog), "per step: local core"),
            ConstantSpec("serial_prog_obs_c", "vector", obs, "per step: the MF word / rule weight it observes"),
            ConstantSpec("serial_prog_first_c", "vector", tuple(int(s.first) for s in prog), "per step: first MAC"),
            ConstantSpec("serial_prog_last_c", "vector", tuple(int(s.last) for s in prog), "per step: last MAC"),
            ConstantSpec("serial_div_cnt_bits_c", "positive", _bits(spec.div_quotient_bits), "divider step counter"),
            ConstantSpec(
                "serial_div_saturates_c",
                "natural",
                int(spec.div_quotient_bits >= spec.y_fmt.width),
                "1: a Q-bit quotient can exceed y_fmt and is clamped",
            ),
        )
        + (
            (
                ConstantSpec(
                    "serial_or_top_c",
                    "vector",
                    tuple(v for _ in range(c) for v in spec.rule_or_top),
                    "at j * R + r: V_r of a probor rule (its MAC uses w = V_r - P_n), 0 for the others",
                ),
            )
            if spec.rule_connectives and spec.or_method == "probor"
            else ()
        )
        + (
            (  # first order: the MAC's B operand is f_r (formed in the lane), wider than a ROM word
                ConstantSpec(
                    "serial_b_width_c",
                    "positive",
                    max(rom_width, spec.f_fmt.width),
                    "multiplier B operand: the ROM word, or f_r at a MAC (first order)",
                ),
            )
            if spec.f_fmt is not None
            else ()
        ),
    )


ARCH = Architecture(
    name="serial",
    config_id=2,
    summary="area-minimal: one multiply-accumulate unit per core (or shared), a lane program, one divider",
    params=PARAMS,
    latency=latency,
    initiation_interval=lambda latency_cycles: latency_cycles,
    schedule=schedule,
    templates=TemplateSet(
        package="package",
        entities=(
            "serial/serial_seq",
            "serial/serial_lane",
            "serial/serial_divider",
            "serial/accelerator",
            "anfis_axi",
        ),
        testbenches=("tb_accelerator", "tb_anfis_axi"),
        top="anfis_axi",
    ),
    reference=paper.reference_stages,
    constants=constants,
    param_ranges=PARAM_RANGES,
    cores_latency=cores_latency,
)
