"""dsgen.hwsynth without the tools: Verilog fixes, stat parsing, logic depth, design reading, report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dsgen.errors import DataError, DsgenError, ToolError
from dsgen.hwsynth.depth import logic_depth
from dsgen.hwsynth.design import read_design
from dsgen.hwsynth.report import LABEL, PAPER_TABLE3, ResourceReport, UnitResources
from dsgen.hwsynth.verilog_fix import (
    _vhdl_value_to_verilog,
    find_pragma_comments,
    fix_ghdl_verilog,
    fold_signed_multiplies,
    mark_block_roms,
    restore_case_defaults,
    vhdl_case_defaults,
)
from dsgen.hwsynth.yosys import count_resources, parse_stat

# GHDL 2.0's rendering of p <= signed(a) * signed(b) (16 x 16) and of an unsigned 17 x 17 product
GHDL_SMUL = """module smul
  (input  clk,
   input  [15:0] a,
   input  [15:0] b,
   output [31:0] p);
  wire [31:0] n4_o;
  wire [31:0] n5_o;
  wire [31:0] n6_o;
  reg [31:0] n9_q;
  assign p = n9_q;
  /* smul.vhd:15:39  */
  assign n4_o = {{16{a[15]}}, a}; // sext
  /* smul.vhd:15:39  */
  assign n5_o = {{16{b[15]}}, b}; // sext
  /* smul.vhd:15:39  */
  assign n6_o = n4_o * n5_o; // smul
  always @(posedge clk)
    n9_q <= n6_o;
endmodule

module umul
  (input  [16:0] x,
   input  [16:0] y,
   output [33:0] z);
  wire [33:0] n243_o;
  wire [33:0] n244_o;
  wire [33:0] n245_o;
  assign n243_o = {17'b0, x};  //  uext
  assign n244_o = {17'b0, y};  //  uext
  assign n245_o = n243_o * n244_o; // smul
  assign z = n245_o;
endmodule

module mixed
  (input  [23:0] u,
   input  [17:0] v,
   output [42:0] r);
  wire [23:0] n1115_o;
  wire [17:0] n1116_o;
  wire [24:0] n1118_o;
  wire [42:0] n1119_o;
  wire [42:0] n1120_o;
  wire [42:0] n1121_o;
  assign n1115_o = u[23:0];
  assign n1116_o = v[17:0];
  assign n1118_o = {1'b0, n1115_o};
  assign n1119_o = {{18{n1118_o[24]}}, n1118_o}; // sext
  assign n1120_o = {{25{n1116_o[17]}}, n1116_o}; // sext
  assign n1121_o = n1119_o * n1120_o; // smul
  assign r = n1121_o;
endmodule
"""


def test_fold_signed_multiplies_rewrites_only_sign_extended_products():
    text, fixes = fold_signed_multiplies(GHDL_SMUL)
    assert [(f.module, f.a_width, f.b_width, f.y_width) for f in fixes] == [("smul", 16, 16, 32), ("mixed", 25, 18, 43)]
    assert "assign n6_o = $signed(a) * $signed(b);" in text
    assert "assign n1121_o = $signed(n1118_o) * $signed(n1116_o);" in text
    # the unsigned product (zero extensions only) is left to Yosys, which narrows it itself
    assert "assign n245_o = n243_o * n244_o; // smul" in text
    # nothing else changed: same lines apart from the two products
    old = GHDL_SMUL.splitlines()
    new = text.splitlines()
    assert len(old) == len(new)
    assert sum(a != b for a, b in zip(old, new)) == 2


def test_fold_keeps_a_sign_extension_of_a_different_bit():
    """{{16{a[3]}}, a} with a 16-bit `a` is not a sign extension of `a`: left alone."""
    bad = GHDL_SMUL.replace("{{16{a[15]}}, a}", "{{16{a[3]}}, a}").replace("{{16{b[15]}}, b}", "{{16{b[2]}}, b}")
    text, fixes = fold_signed_multiplies(bad)
    assert [f.module for f in fixes] == ["mixed"]
    assert "assign n6_o = n4_o * n5_o; // smul" in text


def test_fold_mixed_sign_and_zero_extension():
    src = GHDL_SMUL.replace("assign n244_o = {17'b0, y};  //  uext", "assign n244_o = {{17{y[16]}}, y}; // sext")
    text, fixes = fold_signed_multiplies(src)
    umul = [f for f in fixes if f.module == "umul"]
    assert len(umul) == 1 and (umul[0].a_width, umul[0].b_width) == (18, 17)
    assert "assign n245_o = $signed({1'b0, x}) * $signed(y);" in text


GHDL_ROMS = """module roms
  (input  clk,
   input  [7:0] addr,
   input  [2:0] idx,
   output [16:0] data,
   output [31:0] small);
  wire [7:0] n6_o;
  reg [16:0] n16_data; // mem_rd
  wire [31:0] n20_data; // mem_rd
  assign n6_o = 8'b11111111 - addr;
  reg [16:0] n15[255:0] ; // memory
  initial begin
    n15[255] = 17'b00000001001011011;
    end
  always @(posedge clk)
    n16_data <= n15[n6_o];
  reg [31:0] n19[4:0] ; // memory
  initial begin
    n19[4] = 32'b0;
    end
  assign n20_data = n19[idx];
  reg [7:0] n30[255:0] ; // memory
  always @(posedge clk)
    n30[addr] <= data[7:0];
  assign data = n16_data;
  assign small = n20_data;
endmodule
"""


def test_mark_block_roms_marks_only_large_synchronous_roms():
    text, marked, left = mark_block_roms(GHDL_ROMS)
    assert [(r.name, r.depth, r.width) for r in marked] == [("n15", 256, 17)]
    assert [(r.name, r.depth, r.width) for r in left] == [("n19", 5, 32)]  # asynchronous and small
    assert '  (* rom_style = "block" *)\n  reg [16:0] n15[255:0] ; // memory' in text
    assert text.count("rom_style") == 1  # the RAM n30 (written) is not touched
    _, marked, left = mark_block_roms(GHDL_ROMS, min_depth=512)
    assert marked == [] and [r.name for r in left] == ["n15", "n19"]


def test_fix_ghdl_verilog_switches_and_log():
    text, log = fix_ghdl_verilog(GHDL_SMUL + GHDL_ROMS)
    d = log.to_dict()
    assert d["signed_multiplies_folded"] == 2 and d["multiply_shapes"] == {"16x16": 1, "25x18": 1}
    assert d["block_roms"] == 1 and d["block_rom_shapes"] == {"256x17": 1} and d["lut_rom_shapes"] == {"5x32": 1}
    off, log_off = fix_ghdl_verilog(GHDL_SMUL + GHDL_ROMS, signed_multiplies=False, block_roms=False)
    assert off == GHDL_SMUL + GHDL_ROMS
    assert log_off.to_dict()["signed_multiplies_folded"] == 0


def test_find_pragma_comments(tmp_path: Path):
    p = tmp_path / "x.vhd"
    p.write_text(
        "-- a note on synthesis tools\n  -- Synthesis results are below\n"
        "y <= a; -- pragma translate_off\n--synopsys x\n",
        encoding="utf-8",
    )
    found = find_pragma_comments([p])
    assert [(f.line, f.text) for f in found] == [
        (2, "-- Synthesis results are below"),
        (3, "y <= a; -- pragma translate_off"),
        (4, "--synopsys x"),
    ]


STAT = {
    "creator": "Yosys 0.23",
    "modules": {
        "\\top": {
            "num_cells": 12,
            "num_cells_by_type": {
                "LUT1": 1,
                "LUT2": 2,
                "LUT6": 3,
                "INV": 1,
                "FDRE": 4,
                "FDCE": 1,
                "FDSE": 2,
                "DSP48E1": 5,
                "RAMB18E1": 3,
                "RAMB36E1": 1,
                "CARRY4": 6,
                "MUXF7": 2,
                "BUFG": 1,
            },
        }
    },
}


def test_parse_stat_and_count_resources():
    cells = parse_stat(STAT, "top")
    c = count_resources(cells)
    assert c["lut"] == 1 + 2 + 3 + 1
    assert c["ff"] == 4 + 1 + 2
    assert (c["dsp48e1"], c["ramb18e1"], c["ramb36e1"], c["carry4"], c["muxf7"]) == (5, 3, 1, 6, 2)
    assert c["bram36"] == 2.5
    assert c["latch"] == 0
    with pytest.raises(ToolError, match="no module"):
        parse_stat({"modules": {}}, "top")


def _cell(ctype: str, ins: dict[str, list], outs: dict[str, list], params: dict | None = None) -> dict:
    dirs = {**{k: "input" for k in ins}, **{k: "output" for k in outs}}
    return {"type": ctype, "parameters": params or {}, "port_directions": dirs, "connections": {**ins, **outs}}


def _module(cells: dict, inputs: dict[str, list], outputs: dict[str, list]) -> dict:
    ports = {
        **{k: {"direction": "input", "bits": v} for k, v in inputs.items()},
        **{k: {"direction": "output", "bits": v} for k, v in outputs.items()},
    }
    return {"ports": ports, "cells": cells}


def test_logic_depth_lut_chain_between_registers():
    # FF(2) -> LUT2 -> LUT6 -> MUXF7 -> FF ; a parallel shorter path ; input -> LUT -> output
    cells = {
        "ff0": _cell("FDRE", {"C": [1], "D": [10], "CE": ["1"], "R": ["0"]}, {"Q": [2]}),
        "l1": _cell("LUT2", {"I0": [2], "I1": [3]}, {"O": [4]}),
        "l2": _cell("LUT6", {"I0": [4], "I1": [2], "I2": [3], "I3": [3], "I4": [3], "I5": [3]}, {"O": [5]}),
        "m7": _cell("MUXF7", {"I0": [5], "I1": [4], "S": [3]}, {"O": [6]}),
        "ff1": _cell("FDRE", {"C": [1], "D": [6], "CE": ["1"], "R": ["0"]}, {"Q": [7]}),
        "l3": _cell("LUT1", {"I0": [3]}, {"O": [8]}),
        "ff2": _cell("FDRE", {"C": [1], "D": [8], "CE": ["1"], "R": ["0"]}, {"Q": [10]}),
    }
    rep = logic_depth(_module(cells, {"clk": [1], "x": [3]}, {"y": [7]}))
    assert rep.levels == 3
    assert rep.composition == {"LUT2": 1, "LUT6": 1, "MUXF7": 1}
    assert rep.start == "FDRE ff0" and rep.end == "FDRE ff1 (D)"
    # with public net names the registers are named by the nets they drive
    mod = _module(cells, {"clk": [1], "x": [3]}, {"y": [7]})
    mod["netnames"] = {
        "acc_r": {"hide_name": 0, "bits": [2, 99]},
        "$auto$1": {"hide_name": 1, "bits": [7]},
        "y": {"hide_name": 0, "bits": [7]},
    }
    rep = logic_depth(mod)
    assert rep.start == "FDRE acc_r[0]" and rep.end == "FDRE y (D)"
    assert rep.unknown_cells == ()
    assert rep.describe() == "3 (LUT2 1, LUT6 1, MUXF7 1)"


def test_logic_depth_carry_chain_and_dsp_registers():
    cells = {
        "ffa": _cell("FDRE", {"C": [1], "D": [2]}, {"Q": [3]}),
        "lut": _cell("LUT2", {"I0": [3], "I1": [3]}, {"O": [4]}),
        "c0": _cell("CARRY4", {"S": [4, 4, 4, 4], "CI": ["0"]}, {"CO": [5, 6, 7, 8], "O": [9, 10, 11, 12]}),
        "c1": _cell("CARRY4", {"S": [4, 4, 4, 4], "CI": [8]}, {"CO": [13, 14, 15, 16], "O": [17, 18, 19, 20]}),
        # DSP with PREG = 1 fed by the carry chain on A (AREG = 0): the path ends inside it (+1)
        "dsp": _cell(
            "DSP48E1", {"A": [20], "B": [3], "CLK": [1]}, {"P": [21]}, {"AREG": 0, "BREG": 0, "MREG": 0, "PREG": "1"}
        ),
        # its registered output starts a new path: P -> LUT -> FF
        "l2": _cell("LUT1", {"I0": [21]}, {"O": [22]}),
        "ffb": _cell("FDRE", {"C": [1], "D": [22]}, {"Q": [2]}),
    }
    rep = logic_depth(_module(cells, {"clk": [1]}, {}))
    assert rep.levels == 1 + 2 + 1
    assert rep.composition == {"LUT2": 1, "CARRY4": 2, "DSP48E1": 1}
    assert rep.end == "DSP48E1 dsp (A)"
    # with AREG = 1 the A input is registered: the path ends before the DSP
    cells["dsp"]["parameters"]["AREG"] = 1
    rep = logic_depth(_module(cells, {"clk": [1]}, {}))
    assert rep.levels == 3 and rep.composition == {"LUT2": 1, "CARRY4": 2}
    # an unregistered DSP is crossed: FF -> DSP -> LUT1 -> FF
    cells["dsp"]["parameters"] = {"AREG": 0, "BREG": 0, "MREG": 0, "PREG": 0}
    cells["dsp"]["connections"]["A"] = [3]
    rep = logic_depth(_module(cells, {"clk": [1]}, {}))
    assert rep.levels == 2 and rep.composition == {"DSP48E1": 1, "LUT1": 1}


def test_logic_depth_unknown_cells_and_loops():
    cells = {"x": _cell("WEIRD", {"I": [1]}, {"O": [2]})}
    rep = logic_depth(_module(cells, {"a": [1]}, {"y": [2]}))
    assert rep.levels == 1 and rep.unknown_cells == ("WEIRD",) and rep.end == "output y"
    loop = {"a": _cell("LUT1", {"I0": [2]}, {"O": [1]}), "b": _cell("LUT1", {"I0": [1]}, {"O": [2]})}
    with pytest.raises(ValueError, match="combinational loop"):
        logic_depth(_module(loop, {}, {"y": [2]}))
    assert logic_depth(_module({}, {}, {})).levels == 0


@pytest.fixture(scope="module")
def emitted(tmp_path_factory) -> Path:
    from dsgen.emit.vhdl import emit_vhdl
    from dsgen.fidelity import trained_like_cores
    from dsgen.quantized.build import build_spec
    from dsgen.quantized.options import SpecOptions

    out = tmp_path_factory.mktemp("vhdl")
    spec = build_spec(
        trained_like_cores(n_inputs=2, n_mfs=2, n_cores=2), [0.0] * 2, [1.0] * 2, SpecOptions(input_bits=6)
    )
    emit_vhdl(spec, out)
    return out


def test_read_design_finds_top_core_and_cores(emitted: Path):
    d = read_design(emitted)
    assert d.arch == "paper" and d.top == "anfis_axi" and d.core_entity == "anfis_core" and d.n_cores == 2
    assert d.modified == ()
    assert [s.name for s in d.sources][0].endswith("_pkg.vhd")
    assert "core_g" in d.entities["anfis_core"].generics
    assert "anfis_core" in d.entities["accelerator"].instantiates
    assert read_design(emitted, top="accelerator").top == "accelerator"
    with pytest.raises(DataError, match="no entity 'nope'"):
        read_design(emitted, top="nope")


def test_read_design_reads_latency_and_initiation_interval(emitted: Path, tmp_path: Path):
    from dsgen.emit.vhdl import emit_vhdl
    from dsgen.fidelity import trained_like_cores
    from dsgen.quantized.build import build_spec
    from dsgen.quantized.options import SpecOptions

    d = read_design(emitted)
    assert d.latency_cycles is not None and d.latency_cycles > 10
    assert d.initiation_interval == d.latency_cycles  # paper: one classification at a time
    spec = build_spec(
        trained_like_cores(n_inputs=2, n_mfs=2, n_cores=2),
        [0.0] * 2,
        [1.0] * 2,
        SpecOptions(input_bits=6, arch="stream"),
    )
    emit_vhdl(spec, tmp_path / "stream")
    s = read_design(tmp_path / "stream")
    assert s.arch == "stream" and s.latency_cycles == spec.latency_cycles and s.initiation_interval == 1


def test_read_design_notices_edits_and_bad_folders(emitted: Path, tmp_path: Path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(emitted, copy)
    argmax = copy / "argmax.vhd"
    argmax.write_text(argmax.read_text(encoding="utf-8") + "\n", encoding="utf-8")
    assert read_design(copy).modified == ("argmax.vhd",)
    (copy / "MANIFEST.sha256").unlink()
    assert read_design(copy).modified == ("MANIFEST.sha256",)
    # a folder dsgen did not write (no description, no manifest): the top is the one entity
    # nobody instantiates, the counts are the package's constants
    (copy / "dsgen.json").unlink()
    d = read_design(copy)
    assert d.arch is None and d.top == "anfis_axi" and d.n_cores == 2 and d.latency_cycles is not None
    (copy / "dsgen.json").write_text("{}")
    with pytest.raises(DsgenError, match="not a dsgen folder description"):
        read_design(copy)
    with pytest.raises(DataError, match="not a folder"):
        read_design(tmp_path / "missing")
    with pytest.raises(DsgenError, match="sources.f"):
        read_design(tmp_path)


def _unit(name: str, lut: int, dsp: int) -> UnitResources:
    counts = count_resources({"LUT6": lut, "FDRE": 10, "DSP48E1": dsp, "RAMB18E1": 9, "CARRY4": 4})
    return UnitResources(
        name=name,
        entity="e",
        generics={},
        counts=counts,
        cells={"LUT6": lut},
        depth=None,
        fixes={"signed_multiplies_folded": 3},
        seconds={"yosys": 1.5},
    )


def test_report_table_and_json_are_labelled_and_stable():
    rep = ResourceReport(
        vhdl_dir="/x",
        arch="paper",
        top="anfis_axi",
        units=(_unit("core 0", 100, 81), _unit("core 1", 110, 80), _unit("top anfis_axi", 230, 161)),
        tools={"ghdl": "GHDL 2.0.0", "yosys": "Yosys 0.23"},
        notes=("n1",),
    )
    assert rep.cores_total()["lut"] == 210 and rep.cores_total()["dsp48e1"] == 161
    assert rep.top_unit is not None and rep.top_unit.name == "top anfis_axi"
    text = rep.text_table()
    assert text.startswith(LABEL)
    assert "not Vivado post-implementation" in text
    assert "sum of 2 cores" in text
    row = [ln for ln in text.splitlines() if ln.startswith("paper Table 3")][0]
    for v in (PAPER_TABLE3.lut, PAPER_TABLE3.ff, PAPER_TABLE3.dsp48e1):
        assert f"{v:,}" in row
    assert "note: n1" in text and "time" not in text
    assert "yosys 1.5 s" in rep.text_table(timings=True)
    d = rep.to_dict()
    assert "seconds" not in d["units"][0]
    assert d["paper_table3"]["dsp48e1"] == 294 and d["label"] == LABEL
    assert json.dumps(d, sort_keys=True) == json.dumps(rep.to_dict(), sort_keys=True)
    assert rep.to_dict(timings=True)["units"][0]["seconds"] == {"yosys": 1.5}


def test_fold_constant_operands():
    src = """module k
  (input  [15:0] x_r,
   output [31:0] y);
  wire [31:0] n3_o;
  wire [31:0] n6_o;
  wire [31:0] n7_o;
  assign n3_o = {{16{x_r[15]}}, x_r}; // sext
  assign n6_o = n3_o * 32'b11111111111111111111111110110011; // smul
  assign n7_o = n3_o * 32'b00000000000000000000000001011101; // smul
  assign y = n6_o ^ n7_o;
endmodule
"""
    text, fixes = fold_signed_multiplies(src)
    # -77 is 8 signed bits, 93 needs 8 (a leading 0)
    assert "assign n6_o = $signed(x_r) * $signed(8'b10110011);" in text
    assert "assign n7_o = $signed(x_r) * $signed(8'b01011101);" in text
    assert [(f.a_width, f.b_width) for f in fixes] == [(16, 8), (16, 8)]
    assert int("10110011", 2) - 256 == -77


GHDL_CASE_V = """module cs
  (input  [4:0] w,
   output [1:0] r);
  wire [1:0] n20_o;
  wire [1:0] n27_o;
  reg [1:0] n36_o;
  assign r = n36_o;
  always @*
    case (n27_o)
      2'b10: n36_o <= 2'b00;
      2'b01: n36_o <= n20_o;
    endcase
  always @*
    case (n27_o)
      2'b10: n40_o <= 2'b00;
      default: n40_o <= 2'b11;
    endcase
endmodule
"""

GHDL_CASE_VHDL = """architecture rtl of cs is
begin
  with n27_o select n36_o <=
    "00" when "10",
    n20_o when "01",
    "10" when others;
  with n27_o select n50_o <=
    n20_o when "01",
    (29 downto 0 => 'X') when others;
end rtl;
"""


def test_restore_case_defaults_from_the_vhdl_netlist():
    text, restored, missing = restore_case_defaults(GHDL_CASE_V, GHDL_CASE_VHDL)
    assert [(r.module, r.net, r.value) for r in restored] == [("cs", "n36_o", "2'b10")]
    assert missing == []
    assert "      2'b01: n36_o <= n20_o;\n      default: n36_o <= 2'b10;" in text
    assert text.count("default:") == 2  # the case that had one is untouched
    # a case whose net has no `others` value in the VHDL netlist is reported, not guessed
    _, restored, missing = restore_case_defaults(GHDL_CASE_V, "architecture rtl of cs is\nend rtl;\n")
    assert restored == [] and missing == ["cs/n36_o"]
    # another module's net of the same name does not count
    _, restored, _ = restore_case_defaults(GHDL_CASE_V, GHDL_CASE_VHDL.replace("of cs is", "of other is"))
    assert restored == []
    assert vhdl_case_defaults(GHDL_CASE_VHDL) == {("cs", "n36_o"): "2'b10", ("cs", "n50_o"): "{30{1'bx}}"}


@pytest.mark.parametrize(
    "vhdl,verilog",
    [
        ('"01X"', "3'b01x"),
        ("'1'", "1'b1"),
        ("(7 downto 0 => '0')", "{8{1'b0}}"),
        ("n5_o", "n5_o"),
        ("n5_o (3 downto 1)", "n5_o[3:1]"),
        ("n5_o (2)", "n5_o[2]"),
        ("f(x) + 1", None),
    ],
)
def test_vhdl_values_as_verilog(vhdl, verilog):
    assert _vhdl_value_to_verilog(vhdl) == verilog


def test_comparison_puts_architectures_beside_the_paper():
    from dsgen.hwsynth.report import comparison, comparison_text

    tools = {"ghdl": "GHDL 2.0.0", "yosys": "Yosys 0.23"}
    paper = ResourceReport(
        vhdl_dir="/p",
        arch="paper",
        top="anfis_axi",
        tools=tools,
        units=(_unit("core 0", 100, 63), _unit("top anfis_axi", 320, 189)),
        latency_cycles=44,
        initiation_interval=44,
    )
    stream = ResourceReport(
        vhdl_dir="/s",
        arch="stream",
        top="anfis_axi",
        tools=tools,
        units=(_unit("core 0", 90, 63), _unit("core 1", 91, 63), _unit("core 2", 92, 63)),
        latency_cycles=18,
        initiation_interval=1,
    )
    heads, rows = comparison([paper, stream], clock_mhz=100.0)
    assert heads == ["", "arch paper", "arch stream", f"paper Table 3 ({PAPER_TABLE3.device})"]
    by = {r[0]: r[1:] for r in rows}
    assert by["latency (cycles)"] == ["44", "18", "53"]
    assert by["latency at 100 MHz (ns)"] == ["440", "180", "530"]
    assert by["results per cycle"] == ["1/44", "1", "1/53"]
    assert by["results per s at 100 MHz"] == ["2.27 M", "100.00 M", "1.89 M"]
    # the whole top when it was synthesized, else the sum of the cores, and it says which
    assert by["LUT"] == ["320", "273", "13,500"]
    assert by["DSP48E1"] == ["189", "189", "294"]
    assert by["figures from"] == ["Yosys, top anfis_axi", "Yosys, sum of 3 cores", "Vivado, post-implementation"]
    assert comparison_text([paper, stream]).startswith("Architectures side by side (" + LABEL)
    # two designs of one architecture are told apart by their folder
    heads2, _ = comparison([paper, paper])
    assert heads2[1:3] == ["arch paper (/p)", "arch paper (/p)"]
    assert paper.to_dict()["latency_cycles"] == 44 and stream.to_dict()["initiation_interval"] == 1


STA_LOG = """
4. Executing STA pass (static timing analysis).
Latest arrival time in 'anfis_core' is 5531:
    5531 $flatten\\i_rules.$mul$core_0.v:6478$819 (DSP48E1.A)
           \\i_rules.n248_o [23]
    5277 $flatten\\i_rules.$mul$core_0.v:6323$792 (DSP48E1.A->P)
           \\mu_o [51]
    2454 g_input_n2_g_mf_n1_i_rom.n144.0.0 (RAMB18E1.CLKARDCLK->DOADO)
       0   \\clk (<primary input>)

Arrival histogram:
"""


def test_parse_sta_log_path_in_order():
    from dsgen.errors import ToolError
    from dsgen.hwsynth.timing import parse_sta_log

    t = parse_sta_log(STA_LOG, "anfis_core")
    assert t.arrival_ps == 5531 and t.arrival_ns == pytest.approx(5.531)
    assert [a for a, _, _ in t.path] == [0, 2454, 5277, 5531]
    assert t.cells() == ["RAMB18E1", "DSP48E1"] and t.endpoint == "DSP48E1.A"
    assert t.describe() == "5.53 ns: RAMB18E1 -> DSP48E1 -> DSP48E1.A"
    assert t.to_dict()["path"][1] == {
        "arrival_ps": 2454,
        "cell": "g_input_n2_g_mf_n1_i_rom.n144.0.0",
        "arc": "RAMB18E1.CLKARDCLK->DOADO",
    }
    assert not t.unconnected_end
    dangling = STA_LOG.replace(
        "    5531 $flatten",
        "    5531 (<unknown>)\nWarning: Critical-path does not terminate in a recognised endpoint.\n    5531 $flatten",
    )
    d = parse_sta_log(dangling, "anfis_core")
    assert d.unconnected_end and d.endpoint == "unconnected" and d.describe().endswith("-> unconnected")
    with pytest.raises(ToolError, match="no 'Latest arrival time' for module 'other'"):
        parse_sta_log(STA_LOG, "other")


def test_last_pass_reads_the_running_pass(tmp_path: Path):
    from dsgen.hwsynth.yosys import last_pass

    log = tmp_path / "u.log"
    assert last_pass(log) == ""  # no log yet
    log.write_text(
        "1. Executing Verilog-2005 frontend: x.v\n\n2.1. Executing PROC pass (convert processes).\n"
        "noise\n2.17.3. Executing TECHMAP pass (map to technology primitives).\nmore noise\n",
        encoding="utf-8",
    )
    assert last_pass(log) == "TECHMAP pass (map to technology primitives)"
