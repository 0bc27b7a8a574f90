"""`anfis_ctrl` unit testbench: the chronogram cycle by cycle against the schedule."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dsgen.archs.paper import schedule as paper_schedule
from dsgen.emit.vhdl import int_vector_literal, render_generic_entity
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.verify.ghdl import simulate

from .conftest import render_tb

pytestmark = pytest.mark.ghdl


@pytest.mark.parametrize("n", [1, 3, 4])
def test_control_signals_follow_the_schedule(ghdl, tmp_path: Path, n):
    spec = build_spec(trained_like_cores(n_inputs=n, n_mfs=2, n_cores=2), np.zeros(n), np.ones(n))
    s = paper_schedule(spec)
    stages = max(n - 1, 1)
    L = s.latency_core
    starts = [0, 5, L, L + 3]  # 5 while busy: ignored; L: accepted in the done cycle; L + 3: ignored
    cycles = 2 * L + 4
    (tmp_path / "ctrl.vhd").write_text(render_generic_entity("anfis_ctrl"))
    (tmp_path / "tb.vhd").write_text(
        render_tb(
            "tb_anfis_ctrl",
            n_stages=stages,
            cycles=cycles,
            starts=int_vector_literal(starts),
            t_rst=s.t_rst,
            t_mult=s.t_mult,
            t_prod=s.t_prod,
            n_ce=s.n_ce,
            t_div=s.t_div,
            latency=L,
        )
    )
    res = simulate(
        ghdl,
        [tmp_path / "ctrl.vhd", tmp_path / "tb.vhd"],
        "tb_anfis_ctrl",
        tmp_path / "work",
        generics={"results_g": tmp_path / "log.txt"},
    )
    assert res.returncode == 0, res.stderr
    rows = [ln.split() for ln in (tmp_path / "log.txt").read_text().splitlines()]
    assert len(rows) == cycles
    accepted = [0, L]
    for t, mf_en, rst, ce_mult, ce, is_prod, ce_div, busy, done in rows:
        t = int(t)
        rel = [t - a for a in accepted if 0 <= t - a <= L]  # cycle numbers within each run
        exp = {
            "mf_en": any(r == 0 for r in rel),
            "rst": any(r == s.t_rst for r in rel),
            "ce": any(s.t_prod <= r < s.t_prod + s.n_ce for r in rel),
            "is_prod": any(r == s.t_prod for r in rel),
            "ce_div": any(r == s.t_div for r in rel),
            "busy": any(1 <= r <= L - 1 for r in rel),
            "done": any(r == L for r in rel),
        }
        got = {
            "mf_en": mf_en == "1",
            "rst": rst == "1",
            "ce": ce == "1",
            "is_prod": is_prod == "1",
            "ce_div": ce_div == "1",
            "busy": busy == "1",
            "done": done == "1",
        }
        assert got == exp, (t, got, exp)
        bits = [b == "1" for b in reversed(ce_mult)]  # ce_mult(0) is the last character
        assert bits == [any(r == s.t_mult + k for r in rel) for k in range(stages)], t
