"""Issue 16, class 1: an emitted folder is checked against its spec before any simulation.

Every test here corrupts what a downstream tool would read and recomputes the manifest, as a
careless (or malicious) edit would, and proves the integrity checks name the file, the word
and the stage. They need neither GHDL nor gcc; the simulation-level twins are in
``tests/sim/test_hardening_sim.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import flip_coe_word, flip_mem_word, reseal_manifest

from dsgen.emit import manifest as manifest_mod
from dsgen.emit.c import emit_c
from dsgen.emit.rom import c_rom_filename, mu_rom_filename
from dsgen.emit.vhdl import emit_vhdl, emitted_design
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.verify.integrity import check_c_tables, check_rom_files, compare_with_render
from dsgen.verify.run import integrity_findings


@pytest.fixture(scope="module")
def spec():
    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=2, seed=3)
    return build_spec(cores, np.zeros(2), np.ones(2))


def test_clean_folder_has_no_findings(tmp_path: Path, spec) -> None:
    out = tmp_path / "vhdl"
    emit_vhdl(spec, out)
    assert integrity_findings(spec, out) == []
    findings, words = check_rom_files(spec, out / "rom")
    assert findings == []
    # every word of every .mem and .coe image: 2 cores x 2 inputs x 3 MFs x 256 codes + 2 x 9 rules, twice
    assert words == 2 * (2 * 2 * 3 * 256 + 2 * 9)


def test_flipped_mem_word_with_resealed_manifest_is_named(tmp_path: Path, spec) -> None:
    out = tmp_path / "vhdl"
    emit_vhdl(spec, out)
    line = flip_mem_word(out / "rom" / mu_rom_filename(0, 0, 0), 137)
    reseal_manifest(out)
    findings, _ = check_rom_files(spec, out / "rom")
    assert len(findings) == 1
    msg = findings[0].describe()
    assert findings[0].path == "rom/mf_c0_i0_m0.mem"
    assert f"word 137 (line {line}" in msg and "stage mu" in msg and "core 0, input 0, MF 0" in msg
    files = [f.path for f in integrity_findings(spec, out)]
    assert "rom/mf_c0_i0_m0.mem" in files


def test_flipped_coe_word_is_named(tmp_path: Path, spec) -> None:
    out = tmp_path / "vhdl"
    emit_vhdl(spec, out)
    line = flip_coe_word(out / "rom" / mu_rom_filename(1, 1, 2, "coe"), 200)
    reseal_manifest(out)
    findings, _ = check_rom_files(spec, out / "rom")
    assert [f.path for f in findings] == ["rom/mf_c1_i1_m2.coe"]
    assert f"word 200 (line {line}" in findings[0].message and "core 1, input 1, MF 2" in findings[0].message


def test_consequent_rom_word_names_the_rule(tmp_path: Path, spec) -> None:
    out = tmp_path / "vhdl"
    emit_vhdl(spec, out)
    flip_coe_word(out / "rom" / c_rom_filename(1, "coe"), 4)
    flip_mem_word(out / "rom" / c_rom_filename(0), 7)
    findings, _ = check_rom_files(spec, out / "rom")
    got = {f.path: f.message for f in findings}
    assert set(got) == {"rom/cons_c0.mem", "rom/cons_c1.coe"}
    assert "word 7" in got["rom/cons_c0.mem"] and "consequent ROM of core 0), rule 7" in got["rom/cons_c0.mem"]


@pytest.mark.parametrize("edit", ["truncate", "extra", "garbage", "missing"])
def test_malformed_rom_files_are_findings(tmp_path: Path, spec, edit: str) -> None:
    out = tmp_path / "vhdl"
    emit_vhdl(spec, out)
    p = out / "rom" / mu_rom_filename(0, 1, 1)
    lines = p.read_text().splitlines()
    if edit == "truncate":
        p.write_text("\n".join(lines[:-3]) + "\n")
    elif edit == "extra":
        p.write_text("\n".join(lines + [lines[-1]]) + "\n")
    elif edit == "garbage":
        lines[-1] = "0x12"
        p.write_text("\n".join(lines) + "\n")
    else:
        p.unlink()
    findings, _ = check_rom_files(spec, out / "rom")
    assert [f.path for f in findings] == ["rom/mf_c0_i1_m1.mem"]


def test_comment_only_vhdl_edit_is_reported(tmp_path: Path, spec) -> None:
    out = tmp_path / "vhdl"
    emit_vhdl(spec, out)
    p = out / "divider.vhd"
    p.write_text(p.read_text() + "-- harmless comment\n")
    reseal_manifest(out)
    findings = integrity_findings(spec, out)
    assert [f.path for f in findings] == ["divider.vhd", manifest_mod.MANIFEST_NAME]
    assert "lines, expected" in findings[0].message


def test_design_name_is_recorded_and_rendered_again(tmp_path: Path, spec) -> None:
    out = tmp_path / "vhdl"
    emit_vhdl(spec, out, design="Drive Style")
    assert emitted_design(out) == "drive_style"
    assert integrity_findings(spec, out) == []


def test_c_tables_are_compared_with_the_spec(tmp_path: Path, spec) -> None:
    out = tmp_path / "c"
    emit_c(spec, None, out)
    findings, entries = check_c_tables(spec, out)
    assert findings == [] and entries == 2 * 2 * 256 * 3 + 2 * 9
    p = out / "host" / "accel_model.c"
    text = p.read_text()
    c0 = spec.c_rom[0][0]
    p.write_text(text.replace(f"        {c0}LL,", f"        {c0 + 1}LL,", 1))
    findings, _ = check_c_tables(spec, out)
    assert len(findings) == 1 and "CRom[0][0]" in findings[0].message
    assert f"expected {c0}" in findings[0].message


def test_compare_with_render_names_the_first_line(tmp_path: Path) -> None:
    (tmp_path / "a.txt").write_text("one\ntwo\nthree\n")
    found = compare_with_render(tmp_path, {"a.txt": "one\nTWO\nthree\n", "b.txt": "x\n"})
    assert [(f.path, f.message.split(",")[0]) for f in found] == [
        ("a.txt", "differs from what the spec generates"),
        ("b.txt", "missing"),
    ]
    assert "line 2: expected 'TWO', found 'two'" in found[0].message
