"""Mutation self-tests: a corrupted ROM word or a corrupted expected value must fail
verification and name the right first stage."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from conftest import flip_mem_word

from dsgen.emit.rom import c_rom_filename, mu_rom_filename
from dsgen.emit.vhdl import emit_vhdl
from dsgen.errors import VerificationError
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.verify import compare as cmp
from dsgen.verify.run import compile_testbenches, run_accelerator_tb, verify_vhdl
from dsgen.verify.vectors import VectorSet, make_vectors

pytestmark = pytest.mark.ghdl


@pytest.fixture(scope="module")
def small_spec():
    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=2, seed=3)
    return build_spec(cores, np.zeros(2), np.ones(2))


def test_corrupted_mf_rom_word_fails_at_stage_mu(ghdl, tmp_path: Path, small_spec):
    out = tmp_path / "vhdl"
    emit_vhdl(small_spec, out)
    # code 0 of input 1, MF 2 of core 1: read by the first corner vector (0, 0)
    flip_mem_word(out / "rom" / mu_rom_filename(1, 1, 2), 0)
    rep = verify_vhdl(small_spec, out, n_vectors=40, axi_vectors=1)
    assert not rep.passed
    first = rep.first_mismatch
    assert (first["stage"], first["core"], first["where"], first["vector"]) == ("mu", 1, "input 1 MF 2", 0)
    assert abs(first["expected"] - first["actual"]) == 1
    assert rep.modified_files == (f"rom/{mu_rom_filename(1, 1, 2)}",)
    with pytest.raises(VerificationError, match="stage mu"):
        rep.raise_for_failure()


def test_corrupted_consequent_fails_at_stage_n(ghdl, tmp_path: Path, small_spec):
    out = tmp_path / "vhdl"
    emit_vhdl(small_spec, out)
    flip_mem_word(out / "rom" / c_rom_filename(0), 4)  # rule 4 of core 0
    rep = verify_vhdl(small_spec, out, n_vectors=40, axi_vectors=1)
    assert not rep.passed
    assert rep.first_mismatch["stage"] == "N" and rep.first_mismatch["core"] == 0
    assert rep.stage_mismatches["mu"] == 0 and rep.stage_mismatches["w"] == 0


def test_corrupted_expected_value_fails_the_testbench(ghdl, tmp_path: Path, small_spec):
    out = tmp_path / "vhdl"
    emit_vhdl(small_spec, out)
    vs = make_vectors(small_spec, 30)
    y = vs.expected.y.copy()
    y[5, 1] += 1
    tampered = VectorSet(vs.codes, vs.kinds, dataclasses.replace(vs.expected, y=y))
    work = tmp_path / "work"
    compile_testbenches(ghdl, small_spec, out, work)
    sim, fy, fc, _ = run_accelerator_tb(ghdl, small_spec, out, work, tampered)
    assert sim.tb_mismatches == 1  # the testbench's own assertion fired
    comp = cmp.compare(small_spec, vs.codes, vs.expected, sim, file_y=fy, file_cls=fc)
    assert comp.mismatches == 1
    assert (comp.first.stage, comp.first.vector, comp.first.core, comp.first.against) == ("y", 5, 1, "vectors file")
    assert comp.first.expected == comp.first.actual + 1
