"""Emitted folders describe themselves in dsgen.json (issue 10), and verify and synth read it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dsgen.emit import manifest as manifest_mod
from dsgen.emit.c import emit_c
from dsgen.emit.folder_info import FOLDER_INFO, read_folder_info
from dsgen.emit.vhdl import emit_vhdl
from dsgen.errors import DsgenError
from dsgen.fidelity import trained_like_cores
from dsgen.hwsynth.design import read_design
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions
from dsgen.verify.run import emitted_arch, emitted_spec_hash


@pytest.fixture(scope="module")
def spec():
    return build_spec(
        trained_like_cores(n_inputs=2, n_mfs=2, n_cores=2, seed=1), np.zeros(2), np.ones(2), SpecOptions(arch="stream")
    )


def test_vhdl_folder_describes_itself(spec, tmp_path: Path) -> None:
    out = tmp_path / "v"
    emit_vhdl(spec, out, design="acc")
    info = read_folder_info(out, "vhdl")
    assert (info["kind"], info["arch"], info["design"], info["top"]) == ("vhdl", "stream", "acc", "anfis_axi")
    assert info["spec_hash"] == spec.spec_hash and info["latency_cycles"] == spec.latency_cycles
    assert info["initiation_interval"] == 1 and info["n_cores"] == 2
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert set(info["files"]) == on_disk - {FOLDER_INFO, manifest_mod.MANIFEST_NAME}
    assert FOLDER_INFO in manifest_mod.read_manifest(out / manifest_mod.MANIFEST_NAME)
    assert emitted_spec_hash(out) == spec.spec_hash and emitted_arch(out) == "stream"
    d = read_design(out)
    assert (d.arch, d.top, d.n_cores, d.initiation_interval) == ("stream", "anfis_axi", 2, 1)


def test_c_folder_describes_itself(spec, tmp_path: Path) -> None:
    out = tmp_path / "c"
    emit_c(spec, None, out)
    info = read_folder_info(out, "c")
    assert info["kind"] == "c" and info["with_app"] is False and info["spec_hash"] == spec.spec_hash
    assert "src/dsgen.c" in info["files"] and "options" in info
    with pytest.raises(DsgenError, match="a 'c' folder, expected a 'vhdl' folder written by `dsgen emit-vhdl`"):
        read_folder_info(out, "vhdl")


@pytest.mark.parametrize(
    "damage, match",
    [
        ("missing", "no dsgen.json"),
        ("garbage", "unreadable folder description"),
        ("schema", "not a dsgen folder description"),
        ("version", "emit the folder again"),
    ],
)
def test_a_damaged_description_is_a_clear_error(spec, tmp_path: Path, damage: str, match: str) -> None:
    out = tmp_path / "v"
    emit_vhdl(spec, out)
    path = out / FOLDER_INFO
    doc = json.loads(path.read_text())
    if damage == "missing":
        path.unlink()
    elif damage == "garbage":
        path.write_text("{not json")
    elif damage == "schema":
        path.write_text(json.dumps({**doc, "schema": "other"}))
    else:
        path.write_text(json.dumps({**doc, "schema_version": 99}))
    with pytest.raises(DsgenError, match=match):
        emitted_spec_hash(out)
