"""examples/matlab_fis/fis_to_hardware.sh, the README's path from a ``.fis`` file to verified
VHDL and C, run as a user runs it on four different files:

* ``gbell_grid.fis``: a gbellmf grid, constant outputs, two outputs (two networks of a regressor:
  no CLASS register; exported back as one ``.fis`` of two outputs);
* ``gauss_linear.fis``: gaussmf, first-order (linear) outputs;
* ``trap_rules.fis``: trapmf with shoulders, a scattered rule list with unused inputs (0), a NOT
  and rule weights, and input regions where no rule fires (the range's midpoint, as MATLAB);
* ``trap_scattered.fis``: trapmf, trimf, zmf and smf, min AND, a max OR rule, NOT, unused
  inputs and weights on min rules.

Each goes through ``fis import``, ``spec``, ``fidelity``, ``emit-vhdl`` and ``verify --vhdl`` on
every architecture (GHDL), ``emit-c`` and ``verify --c`` (gcc), then ``fis export`` back to MATLAB.
Skipped loudly without GHDL or gcc; a failure in CI.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from .test_c_build import require_gcc

pytestmark = [pytest.mark.ghdl, pytest.mark.gcc]

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "matlab_fis"
SCRIPT = EXAMPLES / "fis_to_hardware.sh"
VECTORS = 300
#: file -> (networks, what its import must print); every file exports back to one .fis
FILES = {
    "gbell_grid": (2, "(2 networks, kind generic); several outputs: a regressor, no class register"),
    "gauss_linear": (1, "one network: a regressor, no class register"),
    "trap_rules": (1, "one network: a regressor, no class register"),
    "trap_scattered": (1, "one network: a regressor, no class register"),
}


def _dsgen() -> str:
    """The ``dsgen`` console script of this interpreter's environment."""
    exe = Path(sys.executable).with_name("dsgen")
    assert exe.is_file(), f"no dsgen console script beside {sys.executable} (pip install -e .)"
    return str(exe)


@pytest.mark.parametrize("name", list(FILES))
def test_the_readme_path_from_a_fis_file_to_verified_vhdl_and_c(ghdl, tmp_path, name):
    require_gcc()
    networks, imported = FILES[name]
    out = tmp_path / name
    env = dict(os.environ, PYTHONPATH=str(EXAMPLES.parents[1]))  # this checkout's dsgen
    run = subprocess.run(
        ["bash", str(SCRIPT), str(EXAMPLES / f"{name}.fis"), str(out), _dsgen(), str(VECTORS)],
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
    )
    log = run.stdout + run.stderr
    assert run.returncode == 0, log[-3000:]
    assert imported in log and "error:" not in log and "Traceback" not in log
    assert "targets (max error <= 0.001 of the output range" in log and "): met" in log
    assert log.count("verification passed: VHDL (GHDL) bit-exact") == 3  # paper, stream, serial
    assert len(re.findall(r"^\s*mismatches\s+0\b", log, flags=re.M)) >= 3
    assert "verification passed: C (gcc) bit-exact" in log and "board driver library built" in log
    assert f"verified VHDL (paper, stream, serial) and C in {out}" in log
    assert [p.name for p in (out / "fis").glob("*.fis")] == ["model.fis" if networks > 1 else "model_cluster1.fis"]
    assert f"{networks} output(s); evalfis vs dsgen float" in log
    assert len(re.findall(r"evalfis vs dsgen float on \d+ inputs: max \|diff\| = [0-9.e+-]+", log)) == 1
    regmap = json.loads((out / "vhdl_paper" / "regmap.json").read_text())
    assert "CLASS" not in [r["name"] for r in regmap["registers"]]  # regressors all: 0x1C answers SLVERR
