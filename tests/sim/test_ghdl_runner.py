"""The GHDL runner without a simulation: backend detection and a missing simulator."""

from __future__ import annotations

import pytest

from dsgen.errors import ToolError
from dsgen.verify import ghdl as gh


@pytest.mark.parametrize(
    "text,backend",
    [
        ("GHDL 2.0.0 (Debian) [Dunoon edition]\n llvm code generator\n", "llvm"),
        ("GHDL 3.0.0\n mcode code generator\n", "mcode"),
        ("GHDL 1.0.0\n GCC back-end code generator\n", "gcc"),
        ("something else\n", None),
    ],
)
def test_backend_is_read_from_the_version_text(text, backend):
    assert gh._backend_of(text) == backend


def test_missing_ghdl_is_a_tool_error(monkeypatch, tmp_path):
    monkeypatch.setenv("DSGEN_GHDL", str(tmp_path / "no-such-ghdl"))
    with pytest.raises(ToolError, match="GHDL not usable"):
        gh.find_ghdl()


def test_first_error_prefers_located_messages():
    text = (
        'x.vhd:1:1:warning: unused\n/abs/y.vhd:12:3: latch infered for net "q"\n/usr/bin/ghdl-llvm: compilation error\n'
    )
    assert gh._first_error(text) == '/abs/y.vhd:12:3: latch infered for net "q"'


def test_run_command_per_backend(tmp_path):
    llvm = gh.Ghdl("/usr/bin/ghdl-llvm", "llvm", "v")
    mcode = gh.Ghdl("/usr/bin/ghdl-mcode", "mcode", "v")
    cmd = gh.run_command(llvm, "tb", tmp_path, generics={"a_g": 1}, wave=tmp_path / "w.vcd")
    assert cmd == [str(tmp_path.resolve() / "tb"), "-ga_g=1", f"--vcd={(tmp_path / 'w.vcd').resolve()}"]
    cmd = gh.run_command(mcode, "tb", tmp_path, wave=tmp_path / "w.ghw")
    assert cmd[:4] == ["/usr/bin/ghdl-mcode", "-r", "--std=08", f"--workdir={tmp_path.resolve()}"]
    assert cmd[-1] == f"--wave={(tmp_path / 'w.ghw').resolve()}"
