"""`divider` unit testbench: GHDL results against Python integer division, bit for bit."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from dsgen.emit.vhdl import render_generic_entity
from dsgen.verify.ghdl import simulate

from .conftest import render_tb

pytestmark = pytest.mark.ghdl


def divide_model(n: int, d: int, shift: int, y_width: int, quot_bits: int) -> tuple[int, int]:
    """Independent model of the divider: (y, dz).

    A quotient of ``quot_bits`` or more bits saturates like one beyond ``y_width`` (the spec
    sizes ``quot_bits`` so that this changes nothing in a design: either it covers y's range
    or range analysis bounds the quotient).
    """
    if d == 0:
        return 0, 1
    mag = abs(n) << shift if shift >= 0 else abs(n) >> -shift
    q = mag // d
    lo, hi = -(1 << (y_width - 1)), (1 << (y_width - 1)) - 1
    if q >> quot_bits:
        return (lo if n < 0 else hi), 0
    y = -q if n < 0 else q
    return min(max(y, lo), hi), 0


def _bits(v: int, width: int) -> str:
    return format(v & ((1 << width) - 1), f"0{width}b")


def _signed(text: str) -> int:
    v = int(text, 2)
    return v - (1 << len(text)) if text[0] == "1" else v


CASES = [
    # n_width, d_width, y_width, shift, quot_bits
    (20, 12, 16, 6, 18),    # quotient can overflow 2**quot_bits and y: both saturations
    (24, 10, 32, 0, 20),    # y wider than the quotient
    (16, 16, 12, -3, 14),   # negative shift
    (9, 4, 6, 2, 1),        # one quotient bit
]


@pytest.mark.parametrize("n_width,d_width,y_width,shift,quot_bits", CASES)
def test_divider_matches_integer_division(ghdl, tmp_path: Path, n_width, d_width, y_width, shift, quot_bits):
    a_width = n_width + max(shift, 0)
    rng = random.Random(n_width * 1000 + quot_bits)
    nmin, nmax = -(1 << (n_width - 1)), (1 << (n_width - 1)) - 1
    dmax = (1 << d_width) - 1
    pairs = [(n, d) for n in (nmin, nmin + 1, -1, 0, 1, nmax) for d in (0, 1, 2, dmax)]
    for _ in range(300):
        n = rng.randint(nmin, nmax)
        d = rng.choice([0, rng.randint(1, dmax), rng.randint(1, 7), dmax])
        # also quotients near the saturation limits
        if rng.random() < 0.3 and d:
            target = rng.choice([(1 << (y_width - 1)) - 1, 1 << (y_width - 1), (1 << quot_bits) - 1, 1 << quot_bits])
            mag = target * d
            mag = mag >> shift if shift >= 0 else mag << -shift
            if mag <= nmax:
                n = rng.choice([mag, -mag, mag + 1, -mag - 1]) if mag + 1 <= nmax else mag
        pairs.append((n, d))
    vec = tmp_path / "vectors.txt"
    vec.write_text("".join(f"{_bits(n, n_width)} {_bits(d, d_width)}\n" for n, d in pairs))
    (tmp_path / "divider.vhd").write_text(render_generic_entity("divider"))
    (tmp_path / "tb_divider.vhd").write_text(render_tb(
        "tb_divider", n_width=n_width, d_width=d_width, y_width=y_width, a_width=a_width,
        shift=shift, quot_bits=quot_bits))
    res = simulate(ghdl, [tmp_path / "divider.vhd", tmp_path / "tb_divider.vhd"], "tb_divider",
                   tmp_path / "work", generics={"vectors_g": vec, "results_g": tmp_path / "results.txt"})
    assert res.returncode == 0, res.stderr + res.stdout
    lines = (tmp_path / "results.txt").read_text().split("\n")
    assert lines[-2] == f"latency {quot_bits + 2}"
    got = [ln.split() for ln in lines[:-2]]
    assert len(got) == len(pairs)
    for (n, d), (y_bits, dz) in zip(pairs, got):
        exp_y, exp_dz = divide_model(n, d, shift, y_width, quot_bits)
        assert (_signed(y_bits), int(dz)) == (exp_y, exp_dz), f"N={n} D={d}"
