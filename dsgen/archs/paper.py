"""``paper``: the paper's core (Mata-Carballeira et al. 2019, Section 6).

A product pipeline, the paper's sum-of-products module (halving accumulations) and a
pipelined restoring divider, one feature vector at a time. ``docs/datapath.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping

from dsgen.archs.base import Architecture, Schedule, TemplateSet, pipeline_schedule
from dsgen.errors import SpecError

if TYPE_CHECKING:  # pragma: no cover
    from dsgen.quantized.design import DesignSpec, StageLatency
    from dsgen.reference import ArchStages


def halving_steps(k: int) -> tuple[int, ...]:
    """Partner offsets of the halving accumulations of ``sum_of_products`` for *k* products.

    ``half[s] = ceil(len_s / 2)``, ``len_0 = k``, ``len_{s+1} = half[s]``, until one register
    is left: ``len(half) = ceil(log2 k)``.
    """
    out: list[int] = []
    n = k
    while n > 1:
        n = (n + 1) // 2
        out.append(n)
    return tuple(out)


def latency(n_inputs: int, n_rules: int, div_quotient_bits: int, params: Mapping[str, int]) -> "StageLatency":
    """Cycles per stage (``docs/datapath.md``, Latency)."""
    from dsgen.quantized.design import StageLatency

    return StageLatency(
        mf_rom=1,
        rule_product=max(n_inputs - 1, 1),
        sum_of_products=len(halving_steps(n_rules)) + 2,
        divider=div_quotient_bits + 2,
        argmax=1,
    )


def schedule(spec: "DesignSpec") -> Schedule:
    """The controller schedule of the core from the spec's stage latencies."""
    lat = spec.latency
    steps = halving_steps(spec.n_rules)
    if lat.sum_of_products != len(steps) + 2:
        raise SpecError(f"sum_of_products latency {lat.sum_of_products} != ceil(log2 R) + 2 = {len(steps) + 2}")
    if lat.divider != spec.div_quotient_bits + 2:
        raise SpecError(f"divider latency {lat.divider} != div_quotient_bits + 2")
    return pipeline_schedule(spec)


def reference_stages() -> "ArchStages":
    """The reference's stage functions: the integers of ``docs/datapath.md`` stage by stage."""
    from dsgen import reference as ref

    return ref.ArchStages(ref.mf_rom, ref.rule_product_stages, ref.sum_of_products, ref.divider, ref.argmax)


ARCH = Architecture(
    name="paper",
    config_id=0,
    summary="the paper's core: product pipeline, sum-of-products module, pipelined divider; one vector at a time",
    params={},
    latency=latency,
    initiation_interval=lambda latency_cycles: latency_cycles,
    schedule=schedule,
    templates=TemplateSet(
        package="package",
        entities=(
            "mf_rom",
            "rule_product",
            "sum_of_products",
            "divider",
            "anfis_ctrl",
            "argmax",
            "anfis_core",
            "accelerator",
            "anfis_axi",
        ),
        testbenches=("tb_accelerator", "tb_anfis_axi"),
        top="anfis_axi",
    ),
    reference=reference_stages,
)
