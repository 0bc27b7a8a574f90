"""The general Sugeno model on the ``stream`` architecture (issue 11), standard and deep pipelines,
through the CLI (``fis import`` -> ``emit-vhdl --arch stream [--pipeline deep]`` -> ``verify``):
``AndMethod = min`` (a comparator per product stage), ``DefuzzMethod = wtsum`` (the divider's
divisor muxed to 1.0 or 0 before it) and first-order consequents (``f`` pipelined beside the MF
ROM reads, valid with ``w``; compared as its own stage) on small models of 1, 2 and 3 inputs with
NOT, don't-cares, rule weights and codes where no rule fires. Every run is GHDL bit-exact on
every stage, at the spec's latency, one vector per cycle (tb_stream) and through the AXI4-Lite top.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsgen.archs.stream import pipeline_params
from dsgen.cli import cli
from dsgen.fis.model import FisModel
from dsgen.fis.writer import fis_text
from dsgen.model_file import load_model
from dsgen.quantized.build import spec_from_model
from dsgen.quantized.options import SpecOptions
from tests.conftest import flip_mem_word
from tests.unit.test_linear_consequents import linear
from tests.unit.test_rule_lists import MODELS, and_min, wtsum
from tests.unit.test_stream_general import THREE

from .test_fis_hw_sim import _run

pytestmark = pytest.mark.ghdl

VECTORS = 150

#: name -> (FIS, the spec fields it must set)
SYSTEMS: dict[str, tuple[FisModel, dict[str, object]]] = {
    "min": (and_min("gaps"), {"and_method": "min", "defuzz": "wtaver", "is_linear": False}),
    "wtsum": (dataclasses.replace(wtsum("gaps"), name="gaps_wtsum"), {"defuzz": "wtsum", "is_linear": False}),
    "linear": (dataclasses.replace(linear(MODELS["weighted"], 2), name="weighted_lin"), {"is_linear": True}),
    "linear_one_input": (dataclasses.replace(linear(MODELS["one_input"], 4), name="one_lin"), {"is_linear": True}),
    "linear_three": (THREE, {"is_linear": True, "and_method": "min", "defuzz": "wtsum"}),
}


@pytest.fixture(scope="module")
def imported(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("stream_general")
    out = {}
    for name, (fis, _) in SYSTEMS.items():
        (root / f"{name}.fis").write_text(fis_text(fis))
        out[name] = root / f"{name}.json"
        _run("fis", "import", str(root / f"{name}.fis"), "--out", str(out[name]))
    return out


def _emit(model_json: Path, out: Path, pipeline: str) -> None:
    _run("emit-vhdl", str(model_json), "--arch", "stream", "--pipeline", pipeline, "--out", str(out))


@pytest.mark.parametrize("pipeline", ["standard", "deep"])
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_the_general_model_on_stream_through_ghdl(ghdl, imported, tmp_path, name, pipeline):
    model_json = imported[name]
    spec = spec_from_model(load_model(model_json), SpecOptions(arch="stream", arch_params=pipeline_params(pipeline)))
    for field, value in SYSTEMS[name][1].items():
        assert getattr(spec, field) == value, field
    vhdl = tmp_path / "vhdl"
    _emit(model_json, vhdl, pipeline)
    assert json.loads((vhdl / "dsgen.json").read_text())["spec_hash"] == spec.spec_hash
    assert (vhdl / "rom" / "lin_c0.mem").is_file() == spec.is_linear
    report = tmp_path / "report.json"
    text = _run(
        "verify", str(model_json), "--vhdl", str(vhdl), "--vectors", str(VECTORS), "--no-fidelity",
        "--json", str(report),
    )  # fmt: skip
    assert "verification passed: VHDL (GHDL) bit-exact" in text and "mismatches   0" in text
    assert (
        f"streaming    {VECTORS} vectors one per cycle: latency {spec.latency_cycles} cycles, II 1, 0 mismatches"
        in text
    )
    v = json.loads(report.read_text())["vhdl"]
    assert v["passed"] and v["mismatches"] == 0 and v["latency_cycles"] == spec.latency_cycles
    assert ("f" in v["stage_mismatches"]) == spec.is_linear  # f is compared as a stage where it exists


@pytest.mark.parametrize("pipeline", ["standard", "deep"])
def test_a_wrong_coefficient_is_reported_at_stage_f_on_stream(ghdl, imported, tmp_path, pipeline):
    """A flipped bit of a coefficient ROM word: the simulation's first mismatch is stage f, so the
    stream cores expose the f their N products use."""
    vhdl = tmp_path / "vhdl"
    _emit(imported["linear_three"], vhdl, pipeline)
    flip_mem_word(vhdl / "rom" / "lin_c0.mem", 4)
    res = CliRunner().invoke(
        cli, ["verify", str(imported["linear_three"]), "--vhdl", str(vhdl), "--vectors", "60", "--no-fidelity"]
    )
    assert res.exit_code == 1, res.output
    assert "first rom/lin_c0.mem: differs" in res.output
    assert re.search(
        r"first mismatch: vector \d+ codes \[\d+, \d+, \d+\] core 0 \(cluster 1\): stage f rule 1 ", res.output
    )
