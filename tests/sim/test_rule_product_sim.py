"""`rule_product` unit testbench (two-by-two products with shared prefixes) against Python
integer products, and `argmax` (signed, ties to the lowest index) on the resulting words."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dsgen.anfis.params import rule_mf_indices
from dsgen.emit.vhdl import int_vector_literal, prefix_representatives, render_generic_entity
from dsgen.verify.ghdl import simulate

from .conftest import render_tb

pytestmark = pytest.mark.ghdl

CASES = [
    # n, m, mu_width, stage widths (p_2..p_n), shifts
    (1, 3, 9, (), ()),
    (2, 4, 12, (20,), (4,)),
    (3, 3, 17, (24, 24), (10, 17)),
    (4, 2, 8, (12, 14, 11), (4, 6, 11)),
]


@pytest.mark.parametrize("n,m,mu_width,widths,shifts", CASES)
def test_rule_products_match_integer_products(ghdl, tmp_path: Path, n, m, mu_width, widths, shifts):
    R = m**n
    stage_width = (mu_width, *widths) if n > 1 else (mu_width, mu_width)
    stage_shift = (0, *shifts) if n > 1 else (0, 0)
    w_width = stage_width[-1]
    idx = rule_mf_indices(n, m)
    rng = np.random.default_rng(n * 10 + m)
    top = (1 << mu_width) - 1
    mus = [np.full((n, m), top), np.zeros((n, m), dtype=np.int64)]
    mus += [rng.integers(0, top + 1, (n, m)) for _ in range(30)]
    k = min(3, R)
    (tmp_path / "vec.txt").write_text(
        "".join(" ".join(format(int(v), f"0{mu_width}b") for v in mu.reshape(-1)) + "\n" for mu in mus)
    )
    # argmax input: rule weights 0..k-1 as non-negative signed words (a '0' above each)
    argmax_in = " & ".join(f"'0' & w({(r + 1) * w_width - 1} downto {r * w_width})" for r in reversed(range(k)))
    (tmp_path / "rp.vhd").write_text(render_generic_entity("rule_product"))
    (tmp_path / "am.vhd").write_text(render_generic_entity("argmax"))
    (tmp_path / "tb.vhd").write_text(
        render_tb(
            "tb_rule_product",
            n=n,
            m=m,
            rules=R,
            stages=max(n - 1, 1),
            mu_width=mu_width,
            w_width=w_width,
            max_width=max(stage_width),
            stage_width=int_vector_literal(stage_width),
            stage_shift=int_vector_literal(stage_shift),
            rule_mf=int_vector_literal(idx.reshape(-1)),
            prefix=int_vector_literal(prefix_representatives(n, m)),
            n_cores=k,
            class_width=2,
            argmax_input=argmax_in,
        )
    )
    res = simulate(
        ghdl,
        [tmp_path / "rp.vhd", tmp_path / "am.vhd", tmp_path / "tb.vhd"],
        "tb_rule_product",
        tmp_path / "work",
        generics={"vectors_g": tmp_path / "vec.txt", "results_g": tmp_path / "res.txt"},
    )
    assert res.returncode == 0, res.stderr
    lines = (tmp_path / "res.txt").read_text().split("\n")[:-1]
    assert len(lines) == len(mus)
    for mu, line in zip(mus, lines):
        hexw, cls = line.split()
        val = int(hexw, 16)
        got = [(val >> (r * w_width)) & ((1 << w_width) - 1) for r in range(R)]
        p = [int(mu[0, idx[r, 0]]) for r in range(R)]
        for s in range(1, n):
            p = [((p[r] * int(mu[s, idx[r, s]])) >> stage_shift[s]) & ((1 << stage_width[s]) - 1) for r in range(R)]
        assert got == p
        first = p[:k]
        assert int(cls) == 1 + first.index(max(first))  # ties: the lowest index
