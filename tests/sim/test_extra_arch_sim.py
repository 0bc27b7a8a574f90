"""Adding an architecture is one registry entry plus templates (issue 10): a tiny architecture
registered from this test, reusing the ``stream`` templates with other parameters, goes through
the spec builder, the emitter and a short GHDL verification without a change to dsgen."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from dsgen import archs
from dsgen.emit.vhdl import emit_vhdl
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions
from dsgen.verify.run import verify_vhdl

pytestmark = pytest.mark.ghdl


@pytest.fixture
def narrow():
    """``stream_narrow``: the stream templates with a fan-in of 2 and one quotient bit per register."""
    arch = dataclasses.replace(
        archs.get("stream"),
        name="stream_narrow",
        config_id=9,
        summary="test: stream with binary adder trees and a radix-2 divider",
        params={"sop_fan_in": 2, "div_bits_per_stage": 1},
    )
    archs.register(arch)
    yield arch
    archs.unregister(arch.name)


def test_a_registered_architecture_emits_and_verifies(ghdl, narrow, tmp_path: Path) -> None:
    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=2, seed=6)
    spec = build_spec(cores, np.zeros(2), np.ones(2), SpecOptions(arch="stream_narrow"))
    stream = build_spec(cores, np.zeros(2), np.ones(2), SpecOptions(arch="stream"))
    assert spec.arch_params == {"div_bits_per_stage": 1, "sop_fan_in": 2}
    assert spec.regmap["CONFIG"].reset >> 24 == 9
    assert spec.latency.divider == spec.div_quotient_bits + 2 > stream.latency.divider
    assert spec.latency.sum_of_products == 5 > stream.latency.sum_of_products  # 9, 5, 3, 2, 1 registers
    emit_vhdl(spec, tmp_path / "vhdl")
    rep = verify_vhdl(spec, tmp_path / "vhdl", n_vectors=150, axi_vectors=1)
    assert rep.passed, rep.to_text()
    assert rep.stream is not None and rep.stream["initiation_interval"] == 1
    assert rep.latency_cycles == spec.latency_cycles


def test_registry_refuses_clashes(narrow) -> None:
    from dsgen.errors import SpecError

    with pytest.raises(SpecError, match="registered already"):
        archs.register(narrow)
    with pytest.raises(SpecError, match="CONFIG id 0 is 'paper'"):
        archs.register(dataclasses.replace(narrow, name="other", config_id=0))
    with pytest.raises(SpecError, match="built in"):
        archs.unregister("paper")
