"""Issue 16, class 1: ``dsgen verify`` cannot be fooled (GHDL and gcc, real runs).

Each test corrupts what a downstream tool reads, recomputes the manifest as an editor could,
and proves that verify fails, names the file (and word and stage), and says which checks ran.
Before the hardening every one of these passed with exit 0.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import flip_coe_word, flip_mem_word, reseal_manifest, write_small_model

from dsgen.cli import cli
from dsgen.emit.c import emit_c
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.verify import gcc
from dsgen.verify.c_run import fault_checks

from .test_c_build import default_setup, require_gcc

pytestmark = pytest.mark.ghdl


@pytest.fixture
def emitted(ghdl, tmp_path: Path) -> tuple[Path, Path]:
    model = write_small_model(tmp_path / "model.json")
    r = CliRunner().invoke(cli, ["emit-vhdl", str(model), "--out", str(tmp_path / "vhdl")])
    assert r.exit_code == 0, r.output
    return model, tmp_path / "vhdl"


def _verify(model: Path, *args: str):
    return CliRunner().invoke(cli, ["verify", str(model), *args])


def test_flipped_mem_word_fails_verify_even_when_the_vectors_miss_it(emitted) -> None:
    model, vhdl = emitted
    line = flip_mem_word(vhdl / "rom" / "mf_c0_i0_m0.mem", 137)
    reseal_manifest(vhdl)
    r = _verify(model, "--vhdl", str(vhdl), "--vectors", "4", "--no-fidelity")
    assert r.exit_code == 1, r.output
    assert "Traceback" not in r.output
    assert f"rom/mf_c0_i0_m0.mem: word 137 (line {line}" in r.output and "stage mu" in r.output
    assert "rom_words FAIL" in r.output and "fidelity not run (--no-fidelity)" in r.output


def test_flipped_coe_word_fails_verify(emitted, tmp_path: Path) -> None:
    model, vhdl = emitted
    flip_coe_word(vhdl / "rom" / "cons_c2.coe", 3)
    reseal_manifest(vhdl)
    report = tmp_path / "r.json"
    r = _verify(model, "--vhdl", str(vhdl), "--vectors", "4", "--no-fidelity", "--json", str(report))
    assert r.exit_code == 1, r.output
    assert "rom/cons_c2.coe: word 3" in r.output and "consequent ROM of core 2" in r.output
    doc = json.loads(report.read_text())["vhdl"]
    assert not doc["passed"] and doc["checks"]["rom_words"] == "FAIL" and doc["checks"]["simulation"] == "pass"
    assert doc["integrity"][0]["path"] == "rom/cons_c2.coe"


def test_a_spec_of_another_model_is_refused_by_emit_and_verify(emitted, tmp_path: Path) -> None:
    model, vhdl = emitted
    other = tmp_path / "other.json"
    doc = json.loads(model.read_text())
    doc["planes"][0]["min_thw_s"] = 1.25  # another model file (and another SHA-256)
    other.write_text(json.dumps(doc))
    runner = CliRunner()
    r = runner.invoke(cli, ["spec", str(other), "--out", str(tmp_path / "other_spec.json")])
    assert r.exit_code == 0, r.output
    for cmd in (
        ["emit-vhdl", str(model), "--out", str(tmp_path / "x")],
        ["verify", str(model), "--vhdl", str(vhdl), "--no-fidelity"],
        ["fidelity", str(model)],
    ):
        r = runner.invoke(cli, cmd + ["--spec", str(tmp_path / "other_spec.json")])
        assert r.exit_code == 2, (cmd, r.output)
        assert "other_spec.json" in r.output and "not from" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "x").exists()


def test_a_spec_with_another_mf_count_is_refused(emitted, tmp_path: Path) -> None:
    model, _ = emitted
    cores = trained_like_cores(n_inputs=2, n_mfs=2, n_cores=3, seed=1)
    spec = build_spec(cores, np.zeros(2), np.ones(2), model_sha256="0" * 64)
    (tmp_path / "s.json").write_text(spec.to_json())
    r = CliRunner().invoke(
        cli, ["emit-vhdl", str(model), "--spec", str(tmp_path / "s.json"), "--out", str(tmp_path / "x")]
    )
    assert r.exit_code == 2 and "s.json" in r.output and not (tmp_path / "x").exists()


# ------------------------------------------------------------------------------------------ the C folder
@pytest.fixture(scope="module")
def accel_c(tmp_path_factory) -> tuple[Path, object]:
    """An accelerator-only C folder (driver, mock, model), host-built once."""
    require_gcc()
    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=2, seed=4)
    spec = build_spec(cores, np.zeros(2), np.ones(2))
    d = tmp_path_factory.mktemp("accel") / "c"
    emit_c(spec, None, d)
    gcc.build_host(d)
    return d, spec


def _mutated(accel_c, tmp_path: Path, old: str, new: str) -> tuple[Path, object]:
    src, spec = accel_c
    d = tmp_path / "c"
    shutil.copytree(src, d, ignore=shutil.ignore_patterns("build"))
    drv = d / "src" / "dsgen.c"
    text = drv.read_text()
    assert old in text
    drv.write_text(text.replace(old, new, 1))
    gcc.build_host(d)
    return d, spec


def test_every_driver_check_fires_on_the_healthy_mock(accel_c) -> None:
    d, spec = accel_c
    codes = np.array([[0, 0], [5, 200], [255, 255]])
    assert fault_checks(d, spec, codes) == {
        "id": True,
        "config": True,
        "spec_hash": True,
        "code_range": True,
        "stuck_busy": True,
        "d_zero": True,
        "selftest": True,
    }


@pytest.mark.parametrize(
    "check, old, new",
    [
        ("id", "if (Value != DSGEN_ID_VALUE)", "if (0 && Value != DSGEN_ID_VALUE)"),
        ("config", "if (Value != DSGEN_CONFIG_VALUE)", "if (0 && Value != DSGEN_CONFIG_VALUE)"),
        ("spec_hash", "if (Value != DSGEN_SPEC_HASH_VALUE)", "if (0 && Value != DSGEN_SPEC_HASH_VALUE)"),
        ("code_range", "if (Codes[i] > DSGEN_CODE_MAX)", "if (Codes[i] > DSGEN_CODE_MAX + 1U)"),
        ("stuck_busy", "return XST_TIMEOUT;", "return XST_SUCCESS;"),
    ],
)
def test_a_disabled_driver_check_is_caught(accel_c, tmp_path: Path, check: str, old: str, new: str) -> None:
    d, spec = _mutated(accel_c, tmp_path, old, new)
    got = fault_checks(d, spec, np.array([[0, 0], [5, 200], [255, 255]]))
    assert got[check] is False, got
    assert all(v for k, v in got.items() if k != check and not (check == "stuck_busy" and k == "d_zero")), got


@pytest.mark.gcc
@pytest.mark.slow
@pytest.mark.parametrize("edit", ["id_check", "comment"])
def test_verify_c_reports_an_edited_folder(tmp_path: Path, edit: str) -> None:
    setup = default_setup()
    d = tmp_path / "c"
    shutil.copytree(setup.c_dir, d, ignore=shutil.ignore_patterns("build"))
    drv = d / "src" / "dsgen.c"
    text = drv.read_text()
    if edit == "id_check":
        text = text.replace("if (Value != DSGEN_ID_VALUE)", "if (0 && Value != DSGEN_ID_VALUE)", 1)
    else:
        text += "/* a comment */\n"
    drv.write_text(text)
    reseal_manifest(d)
    r = CliRunner().invoke(cli, ["verify", str(setup.model_path), "--c", str(d), "--vectors", "50"])
    assert r.exit_code == 1, r.output
    assert "C differs: src/dsgen.c" in r.output and "files_vs_spec FAIL" in r.output
    if edit == "id_check":
        assert "id FAILED" in r.output and "driver_checks FAIL" in r.output
    else:
        assert "driver_checks pass" in r.output


# ------------------------------------------------------------------------------------------ signals
@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [("SIGTERM", 143), ("SIGINT", 130)])
def test_a_signal_during_verify_removes_its_temporaries(emitted, tmp_path: Path, sig: str, code: int) -> None:
    import os
    import signal
    import subprocess
    import sys
    import time

    model, vhdl = emitted
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "dsgen.cli",
            "verify",
            str(model),
            "--vhdl",
            str(vhdl),
            "--vectors",
            "20000",
            "--no-fidelity",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "TMPDIR": str(tmp)},
    )
    deadline = time.monotonic() + 60
    while not any(tmp.glob("dsgen-verify-*/results_*")) and time.monotonic() < deadline:  # simulating
        time.sleep(0.1)
    time.sleep(0.5)
    assert p.poll() is None, p.communicate()
    p.send_signal(getattr(signal, sig))
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("error: ")
    assert list(tmp.iterdir()) == []
    ps = subprocess.run(["ps", "-eo", "pid,ppid,args"], capture_output=True, text=True).stdout.splitlines()
    assert [ln for ln in ps if "tb_accelerator" in ln and str(vhdl) in ln] == []
