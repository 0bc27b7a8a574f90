"""dsgen models to .fis and back: evalfis equals dsgen's float model, the round trip keeps the design."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import write_small_model

from dsgen.cli import cli
from dsgen.fis.convert import fis_from_model, model_document, model_from_fis, network_from_fis
from dsgen.fis.errors import FisError
from dsgen.fis.evaluate import evalfis
from dsgen.fis.model import MembershipFunction, Rule, Variable
from dsgen.fis.reader import parse_fis, read_fis
from dsgen.fis.writer import fis_text
from dsgen.model_file import DRIVING_STYLE, GENERIC, load_model
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions


@pytest.fixture(scope="module")
def style_model(tmp_path_factory):
    """A driving-style model of three trained-like networks (3 inputs x 3 MFs)."""
    return load_model(write_small_model(tmp_path_factory.mktemp("fis") / "style.json", n_inputs=3))


@pytest.fixture(scope="module")
def generic_model(tmp_path_factory):
    return load_model(write_small_model(tmp_path_factory.mktemp("fis") / "generic.json", n_inputs=2))


def _physical(model, n=4000, seed=1):
    rng = np.random.default_rng(seed)
    return model.norm_lo + rng.uniform(-0.25, 1.25, (n, model.n_inputs)) * (model.norm_hi - model.norm_lo)


@pytest.mark.parametrize("which", ["style_model", "generic_model"])
def test_export_evaluates_as_dsgens_float_model(which, request):
    model = request.getfixturevalue(which)
    fises = fis_from_model(model)
    assert len(fises) == model.n_clusters
    x = _physical(model)
    for k, (fis, net) in enumerate(zip(fises, model.anfis), 1):
        assert fis.name == f"{Path(model.source).stem}_cluster{k}"
        assert [v.range for v in fis.inputs] == list(zip(model.norm_lo, model.norm_hi))
        assert [v.name for v in fis.inputs] == list(model.feature_names)
        assert len(fis.rules) == net.n_rules and fis.outputs[0].range == (-max(abs(net.c)), max(abs(net.c)))
        y_fis = evalfis(fis, x)[:, 0]
        y_net = net.evaluate((x - model.norm_lo) / (model.norm_hi - model.norm_lo))
        scale = max(1.0, float(np.max(np.abs(net.c))))
        assert np.max(np.abs(y_fis - y_net)) <= 1e-12 * scale
        assert parse_fis(fis_text(fis)) == fis


def test_export_gbell_parameters_are_the_physical_ones(style_model):
    fis = fis_from_model(style_model)[1]
    net = style_model.anfis[1]
    span = style_model.norm_hi - style_model.norm_lo
    for i, var in enumerate(fis.inputs):
        for j, mf in enumerate(var.mfs):
            assert mf.type == "gbellmf" and mf.name == f"in{i + 1}mf{j + 1}"
            a, b, c = mf.params
            assert (a, b, c) == (net.a[i, j] * span[i], net.b[i, j], net.e[i, j] * span[i] + style_model.norm_lo[i])
    # the grid in dsgen's order: the last input fastest; one constant output MF per rule
    assert [r.antecedent for r in fis.rules[:4]] == [(1, 1, 1), (1, 1, 2), (1, 1, 3), (1, 2, 1)]
    assert [fis.outputs[0].mfs[r.consequent[0] - 1].params[0] for r in fis.rules] == list(net.c)


def _ulps(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.spacing(np.maximum(np.abs(a), np.abs(b)))))


def test_round_trip_of_the_three_networks_keeps_the_design(style_model):
    texts = [fis_text(f) for f in fis_from_model(style_model)]
    back = model_from_fis([parse_fis(t) for t in texts], input_bits=8)
    assert back.kind == DRIVING_STYLE  # the inputs are the application's features again
    assert back.n_clusters == 3 and list(back.feature_names) == list(style_model.feature_names)
    assert np.array_equal(back.norm_lo, style_model.norm_lo) and np.array_equal(back.norm_hi, style_model.norm_hi)
    exact = 0
    for p, q in zip(style_model.anfis, back.anfis):
        assert np.array_equal(p.b, q.b) and np.array_equal(p.c, q.c)
        assert _ulps(p.a, q.a) <= 2 and _ulps(p.e, q.e) <= 4096  # e near 0: a few ulps of the physical centre
        assert np.max(np.abs(p.e - q.e)) <= 4e-16
        exact += int(np.sum(p.a == q.a) + np.sum(p.e == q.e))
    assert exact >= 0.8 * 2 * 27  # most parameters come back bit for bit
    for arch in ("paper", "stream"):
        opts = SpecOptions(arch=arch)
        assert (
            build_spec(back.anfis, back.norm_lo, back.norm_hi, opts).spec_hash
            == build_spec(style_model.anfis, style_model.norm_lo, style_model.norm_hi, opts).spec_hash
        )
    # and import(export(import(export))) is a fixed point, bit for bit
    again = model_document([parse_fis(fis_text(f)) for f in fis_from_model(back)])
    first = model_document([parse_fis(t) for t in texts])
    assert (again["anfis"], again["features"]) == (first["anfis"], first["features"])


def _grid_fis(n: int = 2, m: int = 2, k_out: int = 2):
    mf = MembershipFunction
    inputs = tuple(
        Variable(f"x{i}", (0.0, 2.0), tuple(mf(f"m{j}", "gbellmf", (0.5, 2.0, 2.0 * j / (m - 1))) for j in range(m)))
        for i in range(n)
    )
    rules = tuple(Rule(tuple(int(d) + 1 for d in np.unravel_index(r, (m,) * n)), (r + 1,) * k_out) for r in range(m**n))
    outputs = tuple(
        Variable(f"y{o}", (-5.0, 5.0), tuple(mf(f"c{r}", "constant", (float(r - o),)) for r in range(m**n)))
        for o in range(k_out)
    )
    from dsgen.fis.model import FisModel

    return FisModel(name="grid", inputs=inputs, outputs=outputs, rules=rules)


def test_import_of_a_two_output_grid(tmp_path):
    fis = _grid_fis()
    model = model_from_fis(fis)
    assert model.kind == GENERIC and model.n_clusters == 2
    x = np.random.default_rng(2).uniform(0, 2, (200, 2))
    for o, net in enumerate(model.anfis):
        np.testing.assert_allclose(net.evaluate(x / 2.0), evalfis(fis, x)[:, o], rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(model.anfis[1].c, np.arange(4) - 1.0)


def _variant(fis, **changes):
    return replace(fis, **changes)


REFUSALS = [
    (
        "probor OR rule of weight 0",
        lambda f: _variant(f, rules=(replace(f.rules[0], connective=2, weight=0.0),) + f.rules[1:]),
        "rule 1: a probor OR rule of weight 0 (it never fires: leave it out)",
    ),
    (
        "duplicate",
        lambda f: _variant(f, rules=f.rules[:3] + (replace(f.rules[3], antecedent=(1, 1)),)),
        "rule 4: the antecedent of rule 1 again",
    ),
    (
        "no consequent",
        lambda f: _variant(f, rules=(replace(f.rules[0], consequent=(0, 1)),) + f.rules[1:]),
        "no consequent for an output",
    ),
]


@pytest.mark.parametrize("name, change, message", REFUSALS, ids=[r[0] for r in REFUSALS])
def test_import_refuses_what_the_hardware_does_not_build_yet(name, change, message):
    with pytest.raises(FisError) as info:
        model_document(change(_grid_fis()))
    assert message in str(info.value)
    assert "is not yet supported by the hardware generator (it builds: inputs with MFs of any MATLAB type" in str(
        info.value
    )


def test_import_refuses_models_it_cannot_hold():
    with pytest.raises(FisError, match=r"17 networks \(one per FIS output\): a dsgen model holds 1 to 16; import"):
        model_document([_grid_fis(k_out=9), _grid_fis(k_out=8)])
    other = replace(_grid_fis(), inputs=(replace(_grid_fis().inputs[0], range=(0.0, 3.0)),) + _grid_fis().inputs[1:])
    with pytest.raises(FisError, match="its inputs \\(names and ranges\\) differ from those of FIS 'grid'"):
        model_document([_grid_fis(), other])
    steep = _grid_fis()
    steep = replace(steep, inputs=(replace(steep.inputs[0], mfs=(MembershipFunction("s", "gbellmf", (0.5, 5000, 0)),)
                                           + steep.inputs[0].mfs[1:]),) + steep.inputs[1:])  # fmt: skip
    with pytest.raises(FisError, match="gbellmf b 5000.0 at input 1 MF 1 is outside what a dsgen model holds"):
        network_from_fis(steep)


# ------------------------------------------------------------------------------ the CLI
def test_cli_export_import_eval(style_model, tmp_path):
    runner = CliRunner()
    out = tmp_path / "fis"
    res = runner.invoke(cli, ["fis", "export", style_model.source, "--out", str(out)])
    assert res.exit_code == 0, res.output
    files = sorted(out.glob("*.fis"))
    assert [f.name for f in files] == [f"style_cluster{k}.fis" for k in (1, 2, 3)]
    assert "evalfis vs dsgen float on 1000 inputs: max |diff| = " in res.output
    assert read_fis(files[0]) == fis_from_model(style_model)[0]

    back = tmp_path / "back.json"
    res = runner.invoke(cli, ["fis", "import", *map(str, files), "--out", str(back), "--input-bits", "6"])
    assert res.exit_code == 0, res.output
    assert "fixed point at input_bits=6, random 65536 codes" in res.output
    assert f"wrote {back} (3 networks, kind driving-style)" in res.output

    x = _physical(style_model, 40, seed=4)
    inputs = tmp_path / "in.csv"
    inputs.write_text("thw_rms,teth,tith\n" + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in x))
    y_paths = []
    for source in (style_model.source, str(back), str(files[2])):
        y_path = tmp_path / f"y{len(y_paths)}.csv"
        res = runner.invoke(cli, ["fis", "eval", source, str(inputs), "--out", str(y_path)])
        assert res.exit_code == 0, res.output
        assert "outside its range" in res.output  # the probe reaches 25 % beyond the ranges
        y_paths.append(y_path)
    rows = [list(csv.reader(p.open())) for p in y_paths]
    assert rows[0][0] == ["cluster1", "cluster2", "cluster3"] and rows[2][0] == ["cluster3"]
    y0 = np.array(rows[0][1:], dtype=float)
    for k, net in enumerate(style_model.anfis):
        ref = net.evaluate((x - style_model.norm_lo) / (style_model.norm_hi - style_model.norm_lo))
        assert np.max(np.abs(y0[:, k] - ref)) <= 1e-12 * max(1.0, float(np.max(np.abs(net.c))))
    np.testing.assert_allclose(np.array(rows[1][1:], dtype=float), y0, rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(np.array(rows[2][1:], dtype=float)[:, 0], y0[:, 2])
    assert all(float(cell) == float(repr(float(cell))) for cell in rows[0][1])  # %.17g: exact

    res = runner.invoke(cli, ["fis", "eval", str(files[0]), str(inputs), "--clip"])
    clipped = np.clip(x, style_model.norm_lo, style_model.norm_hi)
    got = np.array([float(v) for v in res.output.splitlines()[-40:]])
    np.testing.assert_allclose(got, evalfis(fis_from_model(style_model)[0], clipped)[:, 0], rtol=0, atol=0)


@pytest.mark.parametrize(
    "content, message",
    [
        ("thw_rms,teth\n1,2\n", "line 1: the header ['thw_rms', 'teth'] is not the input names"),
        ("1,2,3\n4,5\n", "line 2: 2 value(s), expected 3 (one per input: thw_rms, teth, tith)"),
        ("1,2,3\n\n4,x5,6\n", "line 3, column 'teth': 'x5' is not a number"),
        ("1,2,nan\n", "line 1, column 'tith': 'nan' is not a finite number"),
        ("thw_rms,teth,tith\n", "no input vectors"),
        ('1,"2\n', "malformed CSV"),
    ],
)
def test_cli_eval_refuses_bad_csv(style_model, tmp_path, content, message):
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    res = CliRunner().invoke(cli, ["fis", "eval", style_model.source, str(bad)])
    assert res.exit_code == 2
    assert res.output.startswith(f"error: {bad}") and message in res.output, res.output


def test_cli_import_refusal_exit_code(tmp_path):
    path = tmp_path / "or.fis"
    fis = _grid_fis(k_out=1)
    path.write_text(fis_text(replace(fis, rules=(replace(fis.rules[0], connective=2, weight=0.0),) + fis.rules[1:])))
    res = CliRunner().invoke(cli, ["fis", "import", str(path), "--out", str(tmp_path / "m.json")])
    assert res.exit_code == 2
    assert "rule 1: a probor OR rule of weight 0 (it never fires: leave it out) is not yet supported" in res.output
    assert not (tmp_path / "m.json").exists()


@pytest.mark.parametrize("sub", ["import", "export", "eval"])
def test_fis_subcommands_have_help(sub):
    res = CliRunner().invoke(cli, ["fis", sub, "--help"])
    assert res.exit_code == 0 and "Usage:" in res.output, res.output
    assert len(res.output.splitlines()) > 5


def test_fis_import_help_quotes_the_list_every_refusal_names():
    """``dsgen fis import --help`` and the refusals quote one list, made from the limits, the MF
    types and the FIS methods (no list retyped)."""
    from dsgen.fis.convert import SUPPORTED
    from dsgen.fis.mf import MF_TYPES
    from dsgen.fis.model import AndMethod, DefuzzMethod, OrMethod
    from dsgen.limits import INPUTS_RANGE, MFS_RANGE

    res = CliRunner().invoke(cli, ["fis", "import", "--help"])
    assert res.exit_code == 0, res.output
    assert " ".join(SUPPORTED.split()) in " ".join(res.output.split())
    assert f"1..{MFS_RANGE[1]} MFs on each of {INPUTS_RANGE[0]}..{INPUTS_RANGE[1]} inputs" in SUPPORTED
    for name in (*MF_TYPES, *(m.value for m in (*AndMethod, *OrMethod, *DefuzzMethod))):
        assert name in SUPPORTED, name
