"""Emitters write into folders given relative to the working directory (as `--out build/x`)."""

from __future__ import annotations

from dsgen.emit.manifest import MANIFEST_NAME
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec


def _spec():
    return build_spec(trained_like_cores(), [0.0] * 3, [1.0] * 3)


def test_emit_vhdl_into_a_relative_folder(tmp_path, monkeypatch):
    from dsgen.emit.vhdl import emit_vhdl

    monkeypatch.chdir(tmp_path)
    paths = emit_vhdl(_spec(), "build/vhdl")
    assert paths[-1] == tmp_path / "build" / "vhdl" / MANIFEST_NAME
    assert all(p.is_file() for p in paths)


def test_emit_c_into_a_relative_folder(tmp_path, monkeypatch):
    from dsgen.emit.c import emit_c

    monkeypatch.chdir(tmp_path)
    paths = emit_c(_spec(), None, "build/c")
    assert paths[-1] == tmp_path / "build" / "c" / MANIFEST_NAME
    assert all(p.is_file() for p in paths)
