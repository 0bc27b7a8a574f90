"""``dsgen emit-vhdl`` and ``dsgen verify`` from the command line: exit codes, JSON section."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from conftest import flip_mem_word

from dsgen.cli import cli

pytestmark = pytest.mark.ghdl


def test_emit_and_verify_commands(small_model, ghdl, tmp_path: Path):
    model = small_model(tmp_path / "model.json")
    runner = CliRunner()  # its output includes stderr
    r = runner.invoke(cli, ["emit-vhdl", str(model), "--out", str(tmp_path / "vhdl")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "vhdl" / "anfis_axi.vhd").is_file()
    report = tmp_path / "report.json"
    report.write_text(json.dumps({"c": {"kept": True}}))
    r = runner.invoke(
        cli,
        [
            "verify",
            str(model),
            "--vhdl",
            str(tmp_path / "vhdl"),
            "--vectors",
            "60",
            "--json",
            str(report),
            "--wave",
            str(tmp_path / "tb.vcd"),
        ],
    )
    assert r.exit_code == 0, r.output
    assert "$scope module tb_accelerator" in (tmp_path / "tb.vcd").read_text()
    assert "VHDL verification: PASS" in r.output
    doc = json.loads(report.read_text())
    assert doc["c"] == {"kept": True}
    v = doc["vhdl"]
    assert v["passed"] and v["vectors"] == 60 and v["mismatches"] == 0 and v["first_mismatch"] is None
    assert v["latency_cycles"] == v["latency_expected"]
    assert v["max_abs_error_vs_float"] is not None and 0.0 <= v["class_agreement_vs_float"] <= 1.0
    # a corrupted ROM word: exit code 1, one error line naming the stage
    rom = tmp_path / "vhdl" / "rom" / "mf_c0_i0_m0.mem"
    flip_mem_word(rom, 0)
    r = runner.invoke(cli, ["verify", str(model), "--vhdl", str(tmp_path / "vhdl"), "--vectors", "20", "--no-fidelity"])
    assert r.exit_code == 1
    assert "error: VHDL verification failed" in r.output and "stage mu" in r.output


def test_verify_refuses_a_folder_of_another_model(small_model, ghdl, tmp_path: Path):
    model = small_model(tmp_path / "model.json")
    runner = CliRunner()
    (tmp_path / "vhdl").mkdir()
    r = runner.invoke(cli, ["verify", str(model), "--vhdl", str(tmp_path / "vhdl")])
    assert r.exit_code == 2 and "emit-vhdl" in r.output
