"""The CLI: --help everywhere, --version, user errors as one line with a non-zero exit."""

from __future__ import annotations

import subprocess
import sys

import pytest
from click.testing import CliRunner

from dsgen import __version__
from dsgen.cli import COMMANDS, cli


def run(*args: str):
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_version():
    res = run("--version")
    assert res.exit_code == 0 and __version__ in res.output


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_command_has_help(name):
    res = run(name, "--help")
    assert res.exit_code == 0, res.output
    assert "Usage:" in res.output and len(res.output.splitlines()) > 3


def test_data_subcommands_have_help():
    for sub in ("synth", "validate"):
        res = run("data", sub, "--help")
        assert res.exit_code == 0 and "Usage:" in res.output


def test_user_error_is_one_line_without_traceback(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("trip_id,driver_id,time_s,speed_mps,range_m,range_rate_mps,target_valid\nA,d,0,x,1,0,1\n")
    proc = subprocess.run(
        [sys.executable, "-m", "dsgen.cli", "data", "validate", str(bad)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines() == [f"error: {bad}, line 2, column 'speed_mps': 'x' is not a number"]


def test_missing_model_file_is_a_clean_error(tmp_path):
    res = CliRunner().invoke(cli, ["classify", str(tmp_path / "nope.json"), str(tmp_path / "f.csv")])
    assert res.exit_code == 2
    assert "no such model file" in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit)
