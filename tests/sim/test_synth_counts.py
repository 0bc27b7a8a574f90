"""Yosys resource counts of small known blocks (marker ``yosys``; GHDL + Yosys, real runs).

Each block is VHDL written here, synthesized exactly as ``dsgen synth`` does it
(:func:`dsgen.hwsynth.synthesize_unit`: ``ghdl --synth --out=verilog``, the Verilog fixes,
``synth_xilinx -family xc7``), and its count is the one a designer expects: a 16 x 16 or
25 x 18 signed multiply is one DSP48E1 (three without the signed-multiply fix: the GHDL trap
is shown too), a 256 x 16 ROM is one RAMB18E1 when asked (LUTs otherwise), a register counts
its flip-flops, an N-bit adder its ceil(N/4) CARRY4. The fix itself is proven equivalent by
a Yosys SAT miter. When GHDL or Yosys is missing the tests skip with a loud reason; in CI
(``CI`` set) that is an error.
"""

from __future__ import annotations

import math
import os
import random
import subprocess
from pathlib import Path

import pytest

from dsgen.errors import ToolError
from dsgen.hwsynth import find_yosys, synthesize_unit
from dsgen.hwsynth.verilog_fix import fold_signed_multiplies
from dsgen.hwsynth.yosys import ghdl_verilog
from dsgen.verify.ghdl import analyse, find_ghdl

pytestmark = pytest.mark.yosys


@pytest.fixture(scope="module")
def tools():
    """GHDL and Yosys (skip loudly without them, fail in CI)."""
    try:
        return find_ghdl(), find_yosys()
    except ToolError as exc:
        if os.environ.get("CI"):
            pytest.fail(f"GHDL and Yosys are required in CI: {exc}")
        pytest.skip(f"*** GHDL/YOSYS NOT INSTALLED: synthesis count tests NOT RUN *** ({exc})")


HEADER = """library ieee;
use ieee.std_logic_1164.all;
use ieee.numeric_std.all;
"""

SMUL = HEADER + """
entity smul is
  generic (a_width_g : positive; b_width_g : positive; registered_g : boolean := true);
  port (clk : in  std_logic;
        a   : in  std_logic_vector(a_width_g - 1 downto 0);
        b   : in  std_logic_vector(b_width_g - 1 downto 0);
        p   : out std_logic_vector(a_width_g + b_width_g - 1 downto 0));
end entity smul;
architecture rtl of smul is
  signal prod : signed(a_width_g + b_width_g - 1 downto 0);
begin
  prod <= signed(a) * signed(b);
  g_reg : if registered_g generate
    p_reg : process (clk)
    begin
      if rising_edge(clk) then
        p <= std_logic_vector(prod);
      end if;
    end process p_reg;
  end generate g_reg;
  g_comb : if not registered_g generate
    p <= std_logic_vector(prod);
  end generate g_comb;
end architecture rtl;
"""

REG = HEADER + """
entity plain_reg is
  generic (width_g : positive);
  port (clk : in std_logic; rst : in std_logic; en : in std_logic;
        d : in std_logic_vector(width_g - 1 downto 0); q : out std_logic_vector(width_g - 1 downto 0));
end entity plain_reg;
architecture rtl of plain_reg is
begin
  p_reg : process (clk)
  begin
    if rising_edge(clk) then
      if rst = '1' then
        q <= (others => '0');
      elsif en = '1' then
        q <= d;
      end if;
    end if;
  end process p_reg;
end architecture rtl;
"""

ADDER = HEADER + """
entity adder is
  generic (width_g : positive);
  port (clk : in std_logic;
        a, b : in std_logic_vector(width_g - 1 downto 0); s : out std_logic_vector(width_g - 1 downto 0));
end entity adder;
architecture rtl of adder is
  signal a_r, b_r : unsigned(width_g - 1 downto 0);
begin
  p_reg : process (clk)
  begin
    if rising_edge(clk) then
      a_r <= unsigned(a);
      b_r <= unsigned(b);
      s   <= std_logic_vector(a_r + b_r);
    end if;
  end process p_reg;
end architecture rtl;
"""

ROM = HEADER + """use std.textio.all;
entity rom is
  generic (addr_width_g : positive; data_width_g : positive; init_file_g : string);
  port (clk : in std_logic; en : in std_logic;
        addr : in std_logic_vector(addr_width_g - 1 downto 0);
        data : out std_logic_vector(data_width_g - 1 downto 0));
end entity rom;
architecture rtl of rom is
  type rom_t is array (0 to 2**addr_width_g - 1) of std_logic_vector(data_width_g - 1 downto 0);
  impure function read_rom_f(file_name : string) return rom_t is
    file f_v       : text open read_mode is file_name;
    variable l_v   : line;
    variable w_v   : bit_vector(data_width_g - 1 downto 0);
    variable rom_v : rom_t;
  begin
    for i in rom_t'range loop
      readline(f_v, l_v);
      read(l_v, w_v);
      rom_v(i) := to_stdlogicvector(w_v);
    end loop;
    return rom_v;
  end function read_rom_f;
  constant rom_c : rom_t := read_rom_f(init_file_g);
begin
  p_read : process (clk)
  begin
    if rising_edge(clk) then
      if en = '1' then
        data <= rom_c(to_integer(unsigned(addr)));
      end if;
    end if;
  end process p_read;
end architecture rtl;
"""


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / f"{name}.vhd"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize("aw,bw", [(16, 16), (25, 18)])
def test_signed_multiply_is_one_dsp(tools, tmp_path: Path, aw: int, bw: int):
    src = _write(tmp_path, "smul", SMUL)
    u = synthesize_unit([src], "smul", generics={"a_width_g": aw, "b_width_g": bw}, work_dir=tmp_path / "w")
    assert u.fixes["signed_multiplies_folded"] == 1
    assert u.fixes["multiply_shapes"] == {f"{aw}x{bw}": 1}
    assert u.counts["dsp48e1"] == 1
    assert u.counts["lut"] == 0
    # the output register went into the DSP48E1 (PREG), as in Vivado
    assert u.counts["ff"] == 0
    assert u.depth is not None and u.depth.levels == 1


def test_ghdl_signed_multiply_trap_without_the_fix(tools, tmp_path: Path):
    """Without the fold, GHDL's sign-extended unsigned 32 x 32 product costs 3 DSP48E1."""
    src = _write(tmp_path, "smul", SMUL)
    u = synthesize_unit([src], "smul", generics={"a_width_g": 16, "b_width_g": 16}, signed_multiplies=False,
                        depth=False)
    assert u.fixes["signed_multiplies_folded"] == 0
    assert u.counts["dsp48e1"] == 3


def test_signed_multiply_fold_is_equivalent(tools, tmp_path: Path):
    """A Yosys SAT miter proves GHDL's netlist and the folded one equal for every input."""
    ghdl, yosys = tools
    src = _write(tmp_path, "smul", SMUL)
    lib = tmp_path / "lib"
    analyse(ghdl, [src], lib)
    raw = tmp_path / "raw.v"
    ghdl_verilog(ghdl.exe, "smul", lib, tmp_path, raw,
                 generics={"a_width_g": 7, "b_width_g": 5, "registered_g": "false"})
    text = raw.read_text(encoding="utf-8")
    fixed, fixes = fold_signed_multiplies(text)
    assert len(fixes) == 1 and "$signed(a) * $signed(b)" in fixed
    (tmp_path / "gold.v").write_text(text.replace("module smul", "module gold"), encoding="utf-8")
    (tmp_path / "gate.v").write_text(fixed.replace("module smul", "module gate"), encoding="utf-8")
    script = ("read_verilog gold.v gate.v; proc; opt_clean; miter -equiv -flatten -make_assert gold gate miter; "
              "sat -verify -prove-asserts -show-ports miter")
    proc = subprocess.run([yosys.exe, "-q", "-p", script], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    # and the miter does catch a wrong rewrite (an unsigned product of the narrow operands)
    wrong = fixed.replace("$signed(a) * $signed(b)", "a * b")
    (tmp_path / "gate.v").write_text(wrong.replace("module smul", "module gate"), encoding="utf-8")
    proc = subprocess.run([yosys.exe, "-q", "-p", script], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0


def _rom_file(tmp_path: Path, depth: int, width: int) -> Path:
    rng = random.Random(depth * 100 + width)
    p = tmp_path / "rom.mem"
    p.write_text("".join(format(rng.randrange(1 << width), f"0{width}b") + "\n" for _ in range(depth)),
                 encoding="utf-8")
    return p


def test_rom_256x16_is_one_ramb18_when_asked(tools, tmp_path: Path):
    src = _write(tmp_path, "rom", ROM)
    mem = _rom_file(tmp_path, 256, 16)
    gen = {"addr_width_g": 8, "data_width_g": 16, "init_file_g": mem.name}
    u = synthesize_unit([src], "rom", generics=gen, run_dir=tmp_path, depth=False)
    assert u.fixes["block_roms"] == 1 and u.fixes["block_rom_shapes"] == {"256x16": 1}
    assert u.counts["ramb18e1"] == 1 and u.counts["ramb36e1"] == 0
    assert u.counts["bram36"] == 0.5
    # the registered read is the block RAM's output register: no flip-flop left
    assert u.counts["ff"] == 0
    # GHDL trap: without the attribute (GHDL drops rom_style) the ROM lands in LUTs
    lut = synthesize_unit([src], "rom", generics=gen, run_dir=tmp_path, block_roms=False, depth=False)
    assert lut.fixes["block_roms"] == 0
    assert lut.counts["ramb18e1"] == 0 and lut.counts["ramb36e1"] == 0
    assert lut.counts["lut"] >= 16 * 4   # at least one LUT6 per 64 words per output bit
    assert lut.counts["ff"] == 16


def test_small_rom_stays_in_luts(tools, tmp_path: Path):
    src = _write(tmp_path, "rom", ROM)
    mem = _rom_file(tmp_path, 16, 8)
    u = synthesize_unit([src], "rom", generics={"addr_width_g": 4, "data_width_g": 8, "init_file_g": mem.name},
                        run_dir=tmp_path, depth=False)
    assert u.fixes["block_roms"] == 0 and u.fixes["lut_rom_shapes"] == {"16x8": 1}
    assert u.counts["ramb18e1"] == 0 and u.counts["ff"] == 8


@pytest.mark.parametrize("width", [1, 37])
def test_register_counts_its_flip_flops(tools, tmp_path: Path, width: int):
    src = _write(tmp_path, "plain_reg", REG)
    u = synthesize_unit([src], "plain_reg", generics={"width_g": width})
    assert u.counts["ff"] == width
    assert u.cells.get("FDRE", 0) == width    # synchronous reset + enable: FDRE
    assert u.counts["lut"] == 0 and u.counts["dsp48e1"] == 0 and u.counts["carry4"] == 0
    assert u.depth is not None and u.depth.levels == 0


@pytest.mark.parametrize("width", [13, 24])
def test_adder_counts_its_carry4(tools, tmp_path: Path, width: int):
    src = _write(tmp_path, "adder", ADDER)
    u = synthesize_unit([src], "adder", generics={"width_g": width})
    assert u.counts["carry4"] == math.ceil(width / 4)
    assert u.counts["ff"] == 3 * width
    assert u.counts["dsp48e1"] == 0
    # register -> one LUT2 (propagate) -> the carry chain -> register
    assert u.depth is not None
    assert u.depth.composition.get("CARRY4") == math.ceil(width / 4)
    assert u.depth.levels == u.depth.composition.get("CARRY4") + 1
