"""The emitted accelerator in GHDL, bit for bit against the reference: the default-like model
on a few thousand vectors, random configurations on fewer, the AXI4-Lite testbench each time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dsgen.emit.vhdl import emit_vhdl
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions
from dsgen.verify.run import verify_vhdl

from .conftest import random_cores

pytestmark = pytest.mark.ghdl


def test_default_like_model_is_bit_exact(ghdl, tmp_path: Path):
    cores = trained_like_cores()
    spec = build_spec(cores, np.zeros(3), np.ones(3))
    emit_vhdl(spec, tmp_path / "vhdl")
    rep = verify_vhdl(spec, tmp_path / "vhdl", n_vectors=2000, seed=1)
    assert rep.passed, rep.to_text()
    assert rep.vectors == 2000 and rep.mismatches == 0
    assert rep.latency_cycles == spec.latency_cycles <= 53
    assert rep.axi_operations > 50 and rep.axi_failures == 0
    assert rep.vector_kinds["corner"] == 8 and rep.vector_kinds["min_d"] > 0


CONFIGS = [
    # n, m, K, cscale, options
    (1, 2, 2, 3.0, {}),
    (2, 5, 3, 20.0, {"input_bits": 6}),
    (3, 3, 1, 1.0, {"mu_bits": 12, "prod_bits": 20, "c_bits": 14, "y_bits": 24}),
    (4, 2, 4, 8.0, {"input_bits": 5}),
    (2, 3, 5, 2.0, {"mu_bits": 9, "mu_frac": 8, "y_bits": 20, "input_bits": 10}),
]


@pytest.mark.parametrize("n,m,k,cscale,options", CONFIGS)
def test_random_configurations_are_bit_exact(ghdl, tmp_path: Path, n, m, k, cscale, options):
    rng = np.random.default_rng(100 * n + 10 * m + k)
    spec = build_spec(random_cores(rng, n, m, k, cscale), np.zeros(n), np.ones(n), SpecOptions(**options))
    emit_vhdl(spec, tmp_path / "vhdl")
    rep = verify_vhdl(spec, tmp_path / "vhdl", n_vectors=120, seed=n, axi_vectors=2)
    assert rep.passed, rep.to_text()
    assert rep.latency_cycles == spec.latency_cycles
