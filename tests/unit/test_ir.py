"""The emission IR is language-neutral (issue 10): numbers, names and signal roles, no VHDL."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dsgen.emit.ir import KINDS, build_ir
from dsgen.emit.vhdl import build_design
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions

VHDL_SYNTAX = ("16#", 'x"', "std_logic", "downto", "resize(", "signed(", "integer_vector", ":=", "_r(", "_v")


@pytest.mark.parametrize("arch", ["paper", "stream"])
def test_the_ir_holds_no_vhdl(arch: str) -> None:
    spec = build_spec(
        trained_like_cores(n_inputs=3, n_mfs=2, n_cores=3, seed=4), np.zeros(3), np.ones(3), SpecOptions(arch=arch)
    )
    ir = build_ir(spec)
    for g in ir.groups:
        for c in g.constants:
            assert c.kind in KINDS
            values = c.value if isinstance(c.value, tuple) else (c.value,)
            assert all(isinstance(v, (int, str)) and not isinstance(v, bool) for v in values), c
            if isinstance(c.value, str):
                assert not any(tok in c.value for tok in VHDL_SYNTAX), c
    for b in ir.registers:
        for f in (*b.reads, *b.writes):
            for v in dataclasses.asdict(f).values():
                assert not (isinstance(v, str) and any(tok in v for tok in VHDL_SYNTAX)), (b.name, f)
    # the VHDL writer is only a formatter of it: same names, same values
    pkg = build_design(spec).package["groups"]
    assert [c.name for g in pkg for c in g.constants] == [c.name for g in ir.groups for c in g.constants]
    values = {c.name: c.value for g in ir.groups for c in g.constants}
    vhdl = {c.name: c.value for g in pkg for c in g.constants}
    assert vhdl["n_rules_c"] == str(values["n_rules_c"]) == "8"
    assert vhdl["reg_feature_0_offset_c"] == f"16#{values['reg_feature_0_offset_c']:02X}#"
    sources = {(b.name, f.source) for b in ir.registers for f in b.reads}
    assert ("OUTPUT_2", "output") in sources and ("STATUS", "dz") in sources
