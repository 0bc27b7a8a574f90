"""`sum_of_products` unit testbench: GHDL results against exact Python sums."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from dsgen.emit.vhdl import halving_steps, int_vector_literal, render_generic_entity
from dsgen.verify.ghdl import simulate

from .conftest import render_tb

pytestmark = pytest.mark.ghdl


def _bits(v: int, width: int) -> str:
    return format(v & ((1 << width) - 1), f"0{width}b")


def _value(text: str, signed: bool) -> int:
    v = int(text, 2)
    return v - (1 << len(text)) if signed and text[0] == "1" else v


CASES = [
    # k, u_width, v_width, use_mult
    (27, 17, 18, True),  # the paper's N module
    (27, 17, 1, False),  # the paper's D module
    (2, 5, 4, True),
    (5, 8, 6, True),
    (16, 12, 1, False),
    (125, 9, 7, True),  # n = 3, m = 5
]


@pytest.mark.parametrize("k,u_width,v_width,use_mult", CASES)
def test_sum_of_products_is_exact(ghdl, tmp_path: Path, k, u_width, v_width, use_mult):
    half = halving_steps(k)
    umax = (1 << u_width) - 1
    vmin, vmax = -(1 << (v_width - 1)), (1 << (v_width - 1)) - 1
    # full precision: k products of u_width + v_width bits (signed), or k unsigned u
    acc_width = (u_width + v_width if use_mult else u_width) + (k - 1).bit_length()
    rng = random.Random(k * 31 + u_width)
    vectors = [([umax] * k, [vmin] * k), ([umax] * k, [vmax] * k), ([0] * k, [vmin] * k)]
    for _ in range(40):
        vectors.append(([rng.randint(0, umax) for _ in range(k)], [rng.randint(vmin, vmax) for _ in range(k)]))
    vec = tmp_path / "vectors.txt"
    vec.write_text(
        "".join(
            " ".join([_bits(x, u_width) for x in uu] + [_bits(x, v_width) for x in vv]) + "\n" for uu, vv in vectors
        )
    )
    (tmp_path / "sop.vhd").write_text(render_generic_entity("sum_of_products"))
    (tmp_path / "tb.vhd").write_text(
        render_tb(
            "tb_sum_of_products",
            k=k,
            u_width=u_width,
            v_width=v_width,
            acc_width=acc_width,
            use_mult="true" if use_mult else "false",
            n_steps=len(half),
            half=int_vector_literal(half),
        )
    )
    res = simulate(
        ghdl,
        [tmp_path / "sop.vhd", tmp_path / "tb.vhd"],
        "tb_sum_of_products",
        tmp_path / "work",
        generics={"vectors_g": vec, "results_g": tmp_path / "results.txt"},
    )
    assert res.returncode == 0, res.stderr + res.stdout
    got = (tmp_path / "results.txt").read_text().split()
    assert len(got) == len(vectors)
    for (uu, vv), text in zip(vectors, got):
        exact = sum(a * b for a, b in zip(uu, vv)) if use_mult else sum(uu)
        assert _value(text, use_mult) == exact
