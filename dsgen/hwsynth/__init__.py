"""Hardware resource estimates without vendor tools: GHDL (VHDL -> Verilog) + Yosys.

``synthesize_resources(vhdl_dir)`` synthesizes each core and the whole top of a folder
written by ``dsgen emit-vhdl`` with ``ghdl --synth --out=verilog`` and Yosys
``synth_xilinx -family xc7`` and returns a :class:`ResourceReport` (LUT, FF, DSP48E1,
RAMB18E1/RAMB36E1, CARRY4, logic levels), side by side with the paper's Table 3. The
figures are Yosys estimates, not Vivado post-implementation numbers.

Modules: :mod:`~dsgen.hwsynth.design` (what to synthesize in a folder),
:mod:`~dsgen.hwsynth.verilog_fix` (GHDL netlist fixes: signed products, block ROMs,
lost case defaults, pragma comments), :mod:`~dsgen.hwsynth.yosys` (running the tools, reading ``stat -json``),
:mod:`~dsgen.hwsynth.depth` (logic levels), :mod:`~dsgen.hwsynth.timing` (logic delay with Yosys ``sta``),
:mod:`~dsgen.hwsynth.report` (the report),
:mod:`~dsgen.hwsynth.flow` (the two entry points).
"""

from dsgen.hwsynth.depth import DepthReport, logic_depth
from dsgen.hwsynth.flow import synthesize_resources, synthesize_unit
from dsgen.hwsynth.report import LABEL, PAPER_TABLE3, PaperResources, ResourceReport, UnitResources
from dsgen.hwsynth.timing import TimingReport, logic_delay
from dsgen.hwsynth.yosys import count_resources, find_yosys

__all__ = [
    "DepthReport",
    "LABEL",
    "PAPER_TABLE3",
    "PaperResources",
    "ResourceReport",
    "UnitResources",
    "TimingReport",
    "count_resources",
    "find_yosys",
    "logic_delay",
    "logic_depth",
    "synthesize_resources",
    "synthesize_unit",
]
