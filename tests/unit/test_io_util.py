"""Atomic writes: complete or absent, normal permissions, canonical JSON."""

from __future__ import annotations

import os
import stat

import pytest

from dsgen.io_util import atomic_open, atomic_write_json, atomic_write_text, dumps_json


def test_atomic_write_replaces_and_uses_umask_permissions(tmp_path):
    p = tmp_path / "sub" / "f.txt"
    atomic_write_text(p, "one\n")
    atomic_write_text(p, "two\n")
    assert p.read_text() == "two\n"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask


def test_failed_write_leaves_old_content_and_no_temp(tmp_path):
    p = tmp_path / "f.txt"
    atomic_write_text(p, "old\n")
    with pytest.raises(RuntimeError):
        with atomic_open(p) as fh:
            fh.write("half")
            raise RuntimeError("boom")
    assert p.read_text() == "old\n"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["f.txt"]


def test_canonical_json_is_sorted_and_rejects_nan(tmp_path):
    assert dumps_json({"b": 1, "a": [1, 2]}) == '{\n  "a": [\n    1,\n    2\n  ],\n  "b": 1\n}\n'
    with pytest.raises(ValueError):
        atomic_write_json(tmp_path / "x.json", {"a": float("nan")})
    assert not (tmp_path / "x.json").exists()
