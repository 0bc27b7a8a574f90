"""examples/matlab_fis: the files read, evaluate as their README says, and the gbell grid imports."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.cli import cli
from dsgen.fis.convert import fis_from_model, model_from_fis
from dsgen.fis.evaluate import evalfis
from dsgen.fis.reader import read_fis
from dsgen.fis.table import read_inputs_csv
from dsgen.model_file import load_model
from dsgen.quantized.build import spec_from_model
from dsgen.quantized.options import SpecOptions

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "matlab_fis"
FILES = {
    "gbell_grid": "grid_inputs.csv",
    "headway_risk": "risk_inputs.csv",
    "gauss_linear": "linear_inputs.csv",
    "trap_scattered": "scattered_inputs.csv",
}


@pytest.mark.parametrize("name", FILES)
def test_example_evaluates_through_the_cli(name, tmp_path):
    fis = read_fis(EXAMPLES / f"{name}.fis")
    x = read_inputs_csv(EXAMPLES / FILES[name], [v.name for v in fis.inputs])
    out = tmp_path / "y.csv"
    res = CliRunner().invoke(cli, ["fis", "eval", str(EXAMPLES / f"{name}.fis"), str(EXAMPLES / FILES[name]),
                                   "--out", str(out)])  # fmt: skip
    assert res.exit_code == 0, res.output
    y = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
    np.testing.assert_array_equal(y, evalfis(fis, x))
    lo = [v.lo for v in fis.outputs]
    hi = [v.hi for v in fis.outputs]
    assert np.all((y >= lo) & (y <= hi))


def test_scattered_example_uses_what_it_says():
    fis = read_fis(EXAMPLES / "trap_scattered.fis")
    ante = [k for r in fis.rules for k in r.antecedent]
    assert 0 in ante and min(ante) < 0
    assert {r.connective for r in fis.rules} == {1, 2} and {r.weight for r in fis.rules} > {1.0}
    mfs = [mf.params for v in fis.inputs for mf in v.mfs if mf.type == "trapmf"]
    assert any(p[0] == p[1] for p in mfs) and any(p[2] == p[3] for p in mfs)


def test_gbell_grid_imports_and_builds_both_architectures():
    fis = read_fis(EXAMPLES / "gbell_grid.fis")
    model = model_from_fis(fis, input_bits=8)
    assert model.n_clusters == 2 and model.kind == "generic"
    x = np.random.default_rng(5).uniform([-10, 0], [40, 100], (500, 2))
    for k, net in enumerate(model.anfis):
        y = net.evaluate((x - model.norm_lo) / (model.norm_hi - model.norm_lo))
        np.testing.assert_allclose(y, evalfis(fis, x)[:, k], rtol=1e-13, atol=1e-15)
    for arch in ("paper", "stream"):
        assert spec_from_model(model, SpecOptions(arch=arch)).n_cores == 2
    # export again and import: the same quantized design, whatever the recorded model SHA-256
    again = model_from_fis(fis_from_model(model))
    a = spec_from_model(model).hashed_dict()
    b = spec_from_model(again).hashed_dict()
    assert {k: v for k, v in a.items() if k != "model_sha256"} == {k: v for k, v in b.items() if k != "model_sha256"}


def test_scattered_example_imports_min_and_with_weights_and_a_max_or_rule(tmp_path):
    """trap_scattered.fis: min-AND rules with weights, a max OR rule, unused inputs and NOT (its
    hardware: tests/sim/test_or_rules_sim.py)."""
    out = tmp_path / "scattered.json"
    res = CliRunner().invoke(cli, ["fis", "import", str(EXAMPLES / "trap_scattered.fis"), "--out", str(out)])
    assert res.exit_code == 0, res.output
    rel = float(re.search(r"max \|y_fixed - y_float\| = \S+, (\S+) of the output range", res.output).group(1))
    assert rel <= 1e-3
    spec = spec_from_model(load_model(out))
    assert (spec.and_method, spec.or_method) == ("min", "max") and 2 in spec.rule_connectives
    assert spec.table_weights and spec.mu_normalize == "none"


def test_readme_names_only_files_that_exist():
    readme = (EXAMPLES / "README.md").read_text()
    names = set(re.findall(r"(?<![\w*/])(\w+\.(?:fis|csv))", readme)) - {"y.csv"}
    for name in names:
        if not name.split(".")[0].isupper():  # FILE.fis: a placeholder of the commands
            assert (EXAMPLES / name).is_file(), name
    assert "FILE.fis" in names and "trap_rules.fis" in names
