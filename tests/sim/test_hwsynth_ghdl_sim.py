"""``ghdl --synth --std=08`` accepts every entity of an emitted design, without latches."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dsgen.emit.vhdl import emit_vhdl, halving_steps, int_vector_literal, prefix_representatives, sources_in
from dsgen.errors import ToolError
from dsgen.fidelity import trained_like_cores
from dsgen.hwsynth.ghdl_synth import synth_unit, synthesize
from dsgen.quantized.build import build_spec
from dsgen.verify.ghdl import analyse

pytestmark = pytest.mark.ghdl

# wrappers for the generic entities with integer_vector generics (not settable with -g)
WRAPPERS = """
library ieee; use ieee.std_logic_1164.all;
entity wrap_rule_product is
  port (clk, rst : in std_logic; ce_mult : in std_logic_vector(1 downto 0);
        mu : in std_logic_vector(3 * 3 * 17 - 1 downto 0); w : out std_logic_vector(27 * 24 - 1 downto 0));
end entity;
architecture rtl of wrap_rule_product is
begin
  i_dut : entity work.rule_product
    generic map (n_inputs_g => 3, n_mfs_g => 3, n_rules_g => 27, n_stages_g => 2, mu_width_g => 17,
                 w_width_g => 24, max_width_g => 24, stage_width_g => (17, 24, 24), stage_shift_g => (0, 10, 17),
                 rule_mf_g => RULE_MF, prefix_g => PREFIX)
    port map (clk => clk, rst => rst, ce_mult => ce_mult, mu => mu, w => w);
end architecture;
library ieee; use ieee.std_logic_1164.all;
entity wrap_sop is
  port (clk, rst, ce, is_prod : in std_logic; u : in std_logic_vector(27 * 24 - 1 downto 0);
        v : in std_logic_vector(27 * 18 - 1 downto 0); p : out std_logic_vector(47 downto 0));
end entity;
architecture rtl of wrap_sop is
begin
  i_dut : entity work.sum_of_products
    generic map (k_g => 27, u_width_g => 24, v_width_g => 18, acc_width_g => 48, use_mult_g => true,
                 n_steps_g => 5, half_g => HALF)
    port map (clk => clk, rst => rst, ce => ce, is_prod => is_prod, u => u, v => v, p => p);
end architecture;
"""

LATCHY = """
library ieee; use ieee.std_logic_1164.all;
entity latchy is port (en, d : in std_logic; q : out std_logic); end entity;
architecture rtl of latchy is begin
  process (en, d) begin if en = '1' then q <= d; end if; end process;
end architecture;
"""


def _rule_mf() -> str:
    return int_vector_literal([(r // 3 ** (2 - i)) % 3 for r in range(27) for i in range(3)])


def test_every_entity_synthesizes_without_latches(ghdl, tmp_path: Path):
    spec = build_spec(trained_like_cores(), np.zeros(3), np.ones(3))
    out = tmp_path / "vhdl"
    emit_vhdl(spec, out)
    rom = str((out / "rom").resolve()) + "/"
    (tmp_path / "wrappers.vhd").write_text(
        WRAPPERS.replace("RULE_MF", _rule_mf())
        .replace("PREFIX", int_vector_literal(prefix_representatives(3, 3)))
        .replace("HALF", int_vector_literal(halving_steps(27)))
    )
    sources = sources_in(out) + [tmp_path / "wrappers.vhd"]
    tops = {
        "mf_rom": {"addr_width_g": 8, "data_width_g": 17, "init_file_g": rom + "mf_c0_i0_m0.mem"},
        "divider": {
            "n_width_g": 47,
            "d_width_g": 29,
            "a_width_g": 61,
            "y_width_g": 32,
            "shift_g": 14,
            "quot_bits_g": 31,
        },
        "anfis_ctrl": {
            "n_stages_g": 2,
            "t_rst_g": 0,
            "t_mult_g": 1,
            "t_prod_g": 3,
            "n_ce_g": 7,
            "t_div_g": 10,
            "latency_g": 43,
        },
        "argmax": {"n_cores_g": 3, "y_width_g": 32, "class_width_g": 2},
        "wrap_rule_product": {},
        "wrap_sop": {},
        "anfis_core": {"core_g": 1, "rom_dir_g": rom},
        "accelerator": {"rom_dir_g": rom},
        "anfis_axi": {"rom_dir_g": rom},
    }
    work = tmp_path / "work"
    analyse(ghdl, sources, work)
    for top, generics in tops.items():
        res = synth_unit(ghdl, top, work, generics=generics)
        assert "architecture" in res.netlist.lower(), top
        assert res.latches == [], (top, res.latches)


def test_the_latch_check_can_fail(ghdl, tmp_path: Path):
    (tmp_path / "latchy.vhd").write_text(LATCHY)
    with pytest.raises(ToolError, match="latch infered"):
        synthesize(ghdl, [tmp_path / "latchy.vhd"], "latchy", tmp_path / "work")
