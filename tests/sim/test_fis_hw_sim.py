"""Every MATLAB MF type through the hardware and the C, and a one-network model end to end.

Two imported grid systems hold all eleven MATLAB input MF types between them, mixed across
the MFs of each input (the hardware never sees a type, only ROM words, so a model that mixes
them covers them in one simulation):

* ``mixed_a`` (2 inputs x 3 MFs, 2 constant outputs, imported with ``--classifier``: a CLASS
  register): ``gbellmf``, ``gaussmf``,
  ``gauss2mf`` on one input; ``trapmf`` with a left shoulder (a == b), ``trimf``, ``sigmf`` on
  the other;
* ``mixed_b`` (2 inputs x 3 MFs, 1 constant output, a regressor: no CLASS register):
  ``dsigmf``, ``psigmf``, ``pimf``; ``smf``, ``zmf``, ``trapmf`` with a right shoulder (c == d).

Each goes through ``dsgen fis import``, ``spec``, ``fidelity``, ``emit-vhdl`` (``paper`` and
``stream``) and ``verify --vhdl`` (GHDL, every stage, the AXI4-Lite bus), and through the
accelerator's C (driver over the mock AXI, all 2**16 codes through the C model, the driver's
checks: the accelerator-only C that ``dsgen emit-c`` writes for a generic model, emitted and
checked here through the Python API; ``tests/sim/test_fis_toolkit_hw.py`` runs the CLI's). ``examples/matlab_fis/headway_risk.fis``
(one network over the driving-style features, ``trimf`` and ``gaussmf``) goes through every
command of the CLI, ``emit-c`` and ``verify --c`` (the application, trip replay) included.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.cli import cli
from dsgen.emit.c import emit_c
from dsgen.fis.model import FisModel, MembershipFunction, Rule, Variable
from dsgen.fis.writer import fis_text
from dsgen.model_file import load_model
from dsgen.quantized.design import load_spec
from dsgen.quantized.range_analysis import mu_tables
from dsgen.verify import c_run, gcc
from dsgen.verify.vectors import make_vectors

from .test_c_build import require_gcc

pytestmark = [pytest.mark.ghdl, pytest.mark.gcc]

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "matlab_fis"
MF = MembershipFunction


def _grid(name: str, inputs: tuple[Variable, ...], outputs: list[tuple[str, tuple[float, float], list[float]]]):
    m = len(inputs[0].mfs)
    rules = tuple(
        Rule((1 + r // m, 1 + r % m), tuple(r + 1 for _ in outputs)) for r in range(m * m)
    )  # the last input fastest, one constant per rule and output
    outs = tuple(
        Variable(o, rng, tuple(MF(f"{o}_{r + 1}", "constant", (v,)) for r, v in enumerate(c))) for o, rng, c in outputs
    )
    return FisModel(name=name, inputs=inputs, outputs=outs, rules=rules)


MODELS: dict[str, FisModel] = {
    "mixed_a": _grid(
        "mixed_a",
        (
            Variable(
                "x1",
                (0, 10),
                (
                    MF("bell", "gbellmf", (2, 2.5, 0)),
                    MF("gauss", "gaussmf", (1.8, 5)),
                    MF("g2", "gauss2mf", (1.2, 8, 1.5, 9.5)),
                ),
            ),
            Variable(
                "x2",
                (-1, 1),
                (
                    MF("shoulder", "trapmf", (-1, -1, -0.6, -0.1)),
                    MF("tri", "trimf", (-0.5, 0, 0.5)),
                    MF("sig", "sigmf", (8, 0.4)),
                ),
            ),
        ),
        [
            ("heat", (0, 10), [9.0, 7.5, 6.0, 6.5, 5.0, 3.0, 2.0, 1.0, 0.5]),
            ("cool", (-5, 5), [-4.0, -2.5, -1.0, 0.0, 1.5, 2.0, 3.0, 4.0, 4.5]),
        ],
    ),
    "mixed_b": _grid(
        "mixed_b",
        (
            Variable(
                "u",
                (0, 100),
                (
                    MF("dsig", "dsigmf", (0.3, 20, 0.3, 60)),
                    MF("psig", "psigmf", (0.2, 50, -0.2, 90)),
                    MF("pi", "pimf", (55, 75, 85, 100)),
                ),
            ),
            Variable(
                "v",
                (0, 1),
                (MF("s", "smf", (0.2, 0.6)), MF("z", "zmf", (0.2, 0.6)), MF("top", "trapmf", (0.5, 0.8, 1, 1))),
            ),
        ),
        [("score", (-2, 3), [2.5, -1.0, 0.5, 1.5, 0.0, -1.5, 3.0, 2.0, -2.0])],
    ),
}
ARCHS = ("paper", "stream", "serial")
VECTORS = 300


def check_accelerator_c(spec, c_dir: Path, n_vectors: int = VECTORS, seed: int = 3) -> None:
    """The accelerator's C of *spec* (driver, bit-exact model, mock AXI; no application) in
    *c_dir*: gcc-built, bit-exact on *n_vectors* vectors and all 2**16 codes, the driver's checks."""
    emit_c(spec, None, c_dir)
    gcc.build_host(c_dir)
    vs = make_vectors(spec, n_vectors, seed=seed)
    res = c_run.check_vectors(spec, vs.codes, c_run.run_vectors(c_dir, spec, vs.codes), vs.expected)
    assert res["vectors"] == n_vectors and res["mismatches"] == 0, res["first_mismatch"]
    ex = c_run.exhaustive(c_dir, spec)
    assert ex["codes"] == 2**16 and ex["mismatches"] == 0 and ex["digest"] == ex["c_digest"]
    faults = c_run.fault_checks(c_dir, spec, vs.codes)
    assert faults and all(faults.values()), faults


def _run(*args: str) -> str:
    res = CliRunner().invoke(cli, list(args))
    assert res.exit_code == 0, res.output
    return res.output


@pytest.fixture(scope="module")
def imported(tmp_path_factory) -> dict[str, Path]:
    """``dsgen fis import`` of each model: the model.json paths."""
    root = tmp_path_factory.mktemp("fis_hw")
    out = {}
    for name, fis in MODELS.items():
        (root / f"{name}.fis").write_text(fis_text(fis))
        out[name] = root / f"{name}.json"
        declared = ["--classifier"] if name == "mixed_a" else []  # a FIS of 2 outputs is a regressor unless told
        text = _run("fis", "import", str(root / f"{name}.fis"), "--out", str(out[name]), *declared)
        assert "of the output range" in text
        assert ("a classifier: CLASS register" in text) == (name == "mixed_a")
    return out


def test_the_models_hold_every_mf_type_mixed_within_inputs():
    types = [{mf.type for mf in v.mfs} for fis in MODELS.values() for v in fis.inputs]
    assert set().union(*types) == {
        "gbellmf", "gaussmf", "gauss2mf", "trimf", "trapmf", "sigmf", "dsigmf", "psigmf", "pimf", "smf", "zmf"
    }  # fmt: skip
    assert all(len(t) == 3 for t in types)  # three types on every input
    traps = [mf.params for fis in MODELS.values() for v in fis.inputs for mf in v.mfs if mf.type == "trapmf"]
    assert any(p[0] == p[1] for p in traps) and any(p[2] == p[3] for p in traps)  # both shoulders


@pytest.mark.parametrize("arch", ARCHS)
@pytest.mark.parametrize("name", list(MODELS))
def test_every_mf_type_through_ghdl(ghdl, imported, tmp_path, name, arch):
    model_json = imported[name]
    model = load_model(model_json)
    spec_json = tmp_path / "spec.json"
    _run("spec", str(model_json), "--arch", arch, "--out", str(spec_json))
    spec = load_spec(spec_json)
    for k, net in enumerate(model.anfis):  # the ROMs are the MFs of the types the model names
        assert np.array_equal(spec.mf_rom_array()[k], mu_tables(net, 8, spec.mu_fmt, spec.mu_normalize))
    _run("emit-vhdl", str(model_json), "--spec", str(spec_json), "--out", str(tmp_path / "vhdl"))
    report = tmp_path / "report.json"
    text = _run(
        "verify", str(model_json), "--vhdl", str(tmp_path / "vhdl"), "--spec", str(spec_json),
        "--vectors", str(VECTORS), "--json", str(report),
    )  # fmt: skip
    assert "verification passed: VHDL (GHDL) bit-exact" in text
    v = json.loads(report.read_text())["vhdl"]
    assert v["passed"] and v["vectors"] == VECTORS and v["mismatches"] == 0
    assert v["latency_cycles"] == v["latency_expected"] == spec.latency_cycles
    spans = [hi - lo for lo, hi in model.output_ranges]
    assert v["max_abs_error_vs_float"] <= 1e-3 * min(spans)
    regmap = json.loads((tmp_path / "vhdl" / "regmap.json").read_text())
    names = [r["name"] for r in regmap["registers"]]
    assert ("CLASS" in names) == model.is_classifier == spec.is_classifier == (name == "mixed_a")


@pytest.mark.parametrize("name", list(MODELS))
def test_every_mf_type_through_gcc(imported, tmp_path, name):
    require_gcc()
    model_json = imported[name]
    spec_json = tmp_path / "spec.json"
    _run("spec", str(model_json), "--out", str(spec_json))
    spec = load_spec(spec_json)
    c_dir = tmp_path / "c"
    check_accelerator_c(spec, c_dir)
    hw_h = (c_dir / "src" / "dsgen_hw.h").read_text()
    assert ("DSGEN_CLASS_OFFSET" in hw_h) == spec.is_classifier == (name == "mixed_a")


def test_one_network_model_end_to_end(ghdl, tmp_path):
    """examples/matlab_fis/headway_risk.fis: every command of the README, every architecture,
    the C application included (one network: no CLASS register, the driver reports class 1)."""
    require_gcc()
    model = tmp_path / "model.json"
    text = _run("fis", "import", str(EXAMPLES / "headway_risk.fis"), "--out", str(model))
    assert "(1 network, kind driving-style); one network: a regressor, no class register" in text
    text = _run("fidelity", str(model))
    assert "one network: no class" in text and "of the output range" in text and ": met" in text
    for arch in ARCHS:
        vhdl = tmp_path / f"vhdl_{arch}"
        _run("emit-vhdl", str(model), "--arch", arch, "--out", str(vhdl))
        text = _run("verify", str(model), "--vhdl", str(vhdl), "--vectors", "200", "--no-fidelity")
        assert "verification passed: VHDL (GHDL) bit-exact" in text and "mismatches   0" in text
    c_dir = tmp_path / "c"
    _run("emit-c", str(model), "--out", str(c_dir))
    report = tmp_path / "c.json"
    text = _run("verify", str(model), "--c", str(c_dir), "--vectors", "200", "--json", str(report))
    assert "verification passed: C (gcc) bit-exact" in text
    c = json.loads(report.read_text())["c"]
    assert c["ok"] and c["mismatches"] == 0 and c["trip_mismatches"] == 0 and c["trip_identical"]
    assert c["exhaustive"]["mismatches"] == 0 and c["trip_segments"] > 0
    assert "CLASS" not in (c_dir / "src" / "dsgen_hw.h").read_text()
