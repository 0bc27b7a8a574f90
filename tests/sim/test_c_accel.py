"""The C accelerator model and driver path against dsgen.reference, bit for bit: the GHDL
vectors through the driver over the mock AXI layer, all 2**24 codes of the default model, other
shapes and widths, real D = 0, and a mutation that the checks must catch."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from dsgen import reference
from dsgen.anfis.params import AnfisParams
from dsgen.emit.c import emit_c
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions
from dsgen.verify import c_run, gcc
from dsgen.verify.vectors import make_vectors

from .test_c_build import Setup, default_setup, require_gcc

pytestmark = pytest.mark.gcc


@pytest.fixture(scope="module")
def setup() -> Setup:
    return default_setup()


def test_vectors_through_the_driver_path_are_bit_exact(setup: Setup) -> None:
    vs = make_vectors(setup.spec, 3000)
    run = c_run.run_vectors(setup.c_dir, setup.spec, vs.codes)
    res = c_run.check_vectors(setup.spec, vs.codes, run, vs.expected)
    assert res["vectors"] == 3000 and res["mismatches"] == 0, res["first_mismatch"]
    assert np.all(run.status == 0)
    assert res["max_polls"] > 1  # the driver really polled a busy accelerator
    assert set(vs.counts()) >= {"corner", "min_d", "mf_centre", "random"}


def test_exhaustive_sweep_of_the_default_model(setup: Setup) -> None:
    res = c_run.exhaustive(setup.c_dir, setup.spec)
    assert res["codes"] == 2**24 and res["blocks"] == 256
    assert res["mismatches"] == 0 and res["mismatched_blocks"] == 0 and res["mismatches_exact"]
    assert res["digest"] == res["c_digest"]


def _emit_accel(tmp: Path, spec) -> Path:
    emit_c(spec, None, tmp)
    gcc.build_host(tmp)
    return tmp


CONFIGS = [
    ("n1_m4", dict(n_inputs=1, n_mfs=4, n_cores=2, seed=1), SpecOptions()),
    ("n2_m5_k4", dict(n_inputs=2, n_mfs=5, n_cores=4, seed=2), SpecOptions(c_bits=14)),
    ("n4_m2_w5", dict(n_inputs=4, n_mfs=2, n_cores=3, seed=3), SpecOptions(input_bits=5)),
    ("n3_m3_narrow", dict(n_inputs=3, n_mfs=3, n_cores=3, seed=4), SpecOptions(input_bits=6, mu_bits=12, c_bits=12)),
]


@pytest.mark.parametrize("name, shape, opts", CONFIGS, ids=[c[0] for c in CONFIGS])
def test_other_shapes_and_widths_are_bit_exact(tmp_path: Path, name: str, shape: dict, opts: SpecOptions) -> None:
    require_gcc()
    cores = trained_like_cores(**shape)
    n = shape["n_inputs"]
    spec = build_spec(cores, [0.0] * n, [1.0] * n, opts)
    d = _emit_accel(tmp_path / name, spec)
    vs = make_vectors(spec, 400, seed=7)
    res = c_run.check_vectors(spec, vs.codes, c_run.run_vectors(d, spec, vs.codes), vs.expected)
    assert res["mismatches"] == 0, res["first_mismatch"]
    if n * spec.input_bits <= 20:
        ex = c_run.exhaustive(d, spec)
        assert ex["mismatches"] == 0 and ex["codes"] == 2 ** (n * spec.input_bits)


@pytest.fixture(scope="module")
def dz_spec():
    """Narrow MFs with unscaled ROM words: the weights of many codes all underflow (D = 0)."""
    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=3, seed=3)
    narrow = tuple(AnfisParams(a=c.a * 0.01, b=c.b * 4, e=c.e, c=c.c) for c in cores)
    return build_spec(narrow, [0.0, 0.0], [1.0, 1.0], SpecOptions(mu_normalize="none", mu_bits=8))


def test_d_zero_is_reported_and_bit_exact(tmp_path: Path, dz_spec) -> None:
    require_gcc()
    d = _emit_accel(tmp_path / "dz", dz_spec)
    codes = np.array([(q1, q2) for q1 in range(0, 256, 5) for q2 in range(0, 256, 5)], dtype=np.int64)
    exp = reference.accelerator(dz_spec, codes)
    assert exp.dz.any() and not exp.dz.all()  # the case really happens
    run = c_run.run_vectors(d, dz_spec, codes)
    res = c_run.check_vectors(dz_spec, codes, run, exp)
    assert res["mismatches"] == 0, res["first_mismatch"]
    hit = exp.dz[:, 0]
    assert np.all(run.y[hit, 0] == 0) and np.all(run.d[hit, 0] == 0) and np.all(run.dz[hit] & 1)
    ex = c_run.exhaustive(d, dz_spec)
    assert ex["mismatches"] == 0


def test_a_corrupted_rom_word_is_caught(tmp_path: Path) -> None:
    """Mutation self-test: one changed MF ROM word in the C model fails both checks."""
    require_gcc()
    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=2, seed=9)
    spec = build_spec(cores, [0.0, 0.0], [1.0, 1.0])
    d = tmp_path / "mut"
    emit_c(spec, None, d)
    src = d / "host" / "accel_model.c"
    text = src.read_text()
    # core 0, input 1, code 100: the row "{ a, b, c }," of that code; bump its first word
    word = int(spec.mf_rom_array()[0, 1, 0, 100])
    rows = [m for m in re.finditer(r"\{ (\d+)U, (\d+)U, (\d+)U \},", text)]
    target = rows[1 * 256 + 100]
    assert int(target.group(1)) == word
    src.write_text(text[: target.start(1)] + str(word + 1) + text[target.end(1) :])
    gcc.build_host(d)
    codes = np.array([[q0, 100] for q0 in range(0, 256, 3)], dtype=np.int64)
    res = c_run.check_vectors(spec, codes, c_run.run_vectors(d, spec, codes))
    assert res["mismatches"] > 0 and res["first_mismatch"]["stage"] in ("N", "D")
    ex = c_run.exhaustive(d, spec)
    assert ex["mismatched_blocks"] == 1 and 0 < ex["mismatches"] <= 256 and ex["mismatches_exact"]
    assert ex["first_mismatch"]["index"] % 256 == 100
    shutil.rmtree(d)
