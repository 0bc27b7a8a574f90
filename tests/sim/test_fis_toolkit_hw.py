"""The Sugeno systems Octave's fuzzy-logic-toolkit ships, and a 12-MF grid, to verified VHDL and C.

``cubic_approximator`` (1 input, 11 ``trimf``, min AND, 11 linear outputs),
``heart_disease_risk`` (2 inputs, 5 + 3 ``trapmf``, min AND, 15 scattered rules, constant
outputs) and ``linear_tip_calculator`` (2 inputs, 2 + 2 ``trapmf``, min AND, linear outputs)
go through ``dsgen fis import``, ``emit-vhdl`` and ``verify --vhdl`` (GHDL, every stage
bit-exact, the AXI4-Lite bus) on every architecture, and through
the accelerator's C (``dsgen emit-c`` of a generic model, ``dsgen verify --c``: gcc, the driver
over the mock AXI, every input code through the C model, the driver's checks, the driver as a
bare-metal library). Their float outputs agree with Octave's ``evalfis``
(``tests/unit/test_fis_octave.py``). ``grid12`` (2 inputs x 12 ``gbellmf``, 144 rules) is a
grid wider than 8 MFs per input, up to the CONFIG register's 15.

Skipped loudly where the toolkit, GHDL or gcc is missing; a failure in CI (``CI`` set).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsgen.cli import cli
from dsgen.fis.model import FisModel, MembershipFunction, Rule, Variable
from dsgen.fis.writer import fis_text
from dsgen.limits import MFS_RANGE
from dsgen.model_file import load_model

from .test_c_build import require_gcc

pytestmark = [pytest.mark.ghdl, pytest.mark.gcc]

TOOLKIT_GLOB = "usr/share/octave/packages/fuzzy-logic-toolkit*"
#: the toolkit's Sugeno files dsgen builds (its sugeno_tip_calculator uses einstein_product)
SHIPPED = ("cubic_approximator", "heart_disease_risk", "linear_tip_calculator")
ARCHS = ("paper", "stream", "serial")
VECTORS = 300
MF = MembershipFunction


def _toolkit_file(name: str) -> Path:
    found = sorted(Path("/").glob(TOOLKIT_GLOB))
    if not found:
        if os.environ.get("CI"):
            pytest.fail("octave-fuzzy-logic-toolkit is required in CI (make setup installs it)")
        pytest.skip("*** OCTAVE-FUZZY-LOGIC-TOOLKIT NOT INSTALLED: its shipped .fis files NOT RUN ***")
    return found[-1] / f"{name}.fis"


def _grid12() -> FisModel:
    m = 12
    inputs = tuple(
        Variable(f"x{i}", (0, 1), tuple(MF(f"m{j}", "gbellmf", (0.5 / (m - 1), 2, j / (m - 1))) for j in range(m)))
        for i in (1, 2)
    )
    out = Variable("y", (-1, 1), tuple(MF(f"c{r}", "constant", (round(math.sin(0.37 * r), 6),)) for r in range(m * m)))
    rules = tuple(Rule((1 + r // m, 1 + r % m), (r + 1,)) for r in range(m * m))
    return FisModel(name="grid12", inputs=inputs, outputs=(out,), rules=rules)


def _run(*args: str) -> str:
    res = CliRunner().invoke(cli, list(args))
    assert res.exit_code == 0, res.output
    return res.output


def _import(fis: Path, out: Path) -> Path:
    model = out / "model.json"
    text = _run("fis", "import", str(fis), "--out", str(model))
    assert "of the output range" in text and "one network: a regressor, no class register" in text
    return model


def _verify_vhdl(model: Path, arch: str, work: Path) -> None:
    vhdl, report = work / f"vhdl_{arch}", work / f"{arch}.json"
    _run("emit-vhdl", str(model), "--arch", arch, "--out", str(vhdl))
    text = _run("verify", str(model), "--vhdl", str(vhdl), "--vectors", str(VECTORS), "--json", str(report))
    assert "verification passed: VHDL (GHDL) bit-exact" in text
    v = json.loads(report.read_text())["vhdl"]
    n = load_model(model).anfis[0].n_inputs
    assert v["passed"] and v["vectors"] == min(VECTORS, 2 ** (8 * n)) and v["mismatches"] == 0  # 1 input: all 256
    assert v["latency_cycles"] == v["latency_expected"]
    (lo, hi), *_ = load_model(model).output_ranges
    assert v["max_abs_error_vs_float"] <= 1e-3 * (hi - lo)


def _check_c(model: Path, work: Path) -> None:
    """``dsgen emit-c`` (a generic model: the accelerator's C alone) and ``dsgen verify --c``:
    host build, driver path, every input code through the C model, the driver checks and the
    bare-metal driver library."""
    require_gcc()
    c_dir, report = work / "c", work / "c.json"
    text = _run("emit-c", str(model), "--out", str(c_dir))
    assert "the accelerator's C only" in text
    text = _run("verify", str(model), "--c", str(c_dir), "--vectors", str(VECTORS), "--json", str(report))
    assert "verification passed: C (gcc) bit-exact" in text and "board driver library built, bare metal" in text
    c = json.loads(report.read_text())["c"]
    n_codes = 2 ** (load_model(model).anfis[0].n_inputs * 8)
    assert c["ok"] and c["mismatches"] == 0 and c["vectors"] == min(VECTORS, n_codes)
    assert c["exhaustive"]["codes"] == n_codes and c["exhaustive"]["mismatches"] == 0
    assert (
        c["checks"]["trip_replay"].startswith("not run") and c["checks"]["board_build"] == "pass (the driver library)"
    )
    assert c["target_build"]["library"].endswith("libdsgen.a")


@pytest.fixture(scope="module")
def shipped(tmp_path_factory) -> dict[str, Path]:
    """``dsgen fis import`` of each shipped file: the model.json paths."""
    out = {}
    for name in SHIPPED:
        work = tmp_path_factory.mktemp(name)
        out[name] = _import(_toolkit_file(name), work)
    return out


@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_sugeno_files_through_ghdl(ghdl, shipped, tmp_path, name, arch):
    _verify_vhdl(shipped[name], arch, tmp_path)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_sugeno_files_through_gcc(shipped, tmp_path, name):
    _check_c(shipped[name], tmp_path)


def test_cubic_approximator_has_more_mfs_than_eight(shipped):
    model = load_model(shipped["cubic_approximator"])
    assert model.anfis[0].n_mfs == 11 and model.anfis[0].rules is not None


@pytest.mark.parametrize("arch", ARCHS)
def test_a_twelve_mf_grid_through_ghdl(ghdl, tmp_path, arch):
    fis = tmp_path / "grid12.fis"
    fis.write_text(fis_text(_grid12()))
    _verify_vhdl(_import(fis, tmp_path), arch, tmp_path)


def test_a_twelve_mf_grid_through_gcc(tmp_path):
    fis = tmp_path / "grid12.fis"
    fis.write_text(fis_text(_grid12()))
    _check_c(_import(fis, tmp_path), tmp_path)


def test_more_mfs_than_the_config_register_holds_is_refused(tmp_path):
    m = MFS_RANGE[1] + 1
    var = Variable("x", (0, 1), tuple(MF(f"m{j}", "trimf", (j / m - 0.1, j / m, j / m + 0.1)) for j in range(m)))
    out = Variable("y", (0, 1), tuple(MF(f"c{j}", "constant", (j / m,)) for j in range(m)))
    fis = tmp_path / "wide.fis"
    fis.write_text(
        fis_text(
            FisModel(
                name="wide", inputs=(var,), outputs=(out,), rules=tuple(Rule((j + 1,), (j + 1,)) for j in range(m))
            )
        )
    )
    res = CliRunner().invoke(cli, ["fis", "import", str(fis), "--out", str(tmp_path / "m.json")])
    assert res.exit_code != 0 and "Traceback" not in res.output
    assert f"input 1 with {m} MFs" in res.output and f"1..{MFS_RANGE[1]} MFs" in res.output
    assert not (tmp_path / "m.json").exists()
