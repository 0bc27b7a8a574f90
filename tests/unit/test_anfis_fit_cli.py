"""``dsgen anfis fit``: clear refusals of bad data and options (exit 2, one line, nothing
written), the CSV reader, a fitted zero-order model through model.json, the .fis, spec,
emit-vhdl and verify --vhdl (GHDL), and a first-order fit with mixed MF types and counts."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.anfis.fit_data import read_columns
from dsgen.cli import cli
from dsgen.errors import DataError, ToolError
from dsgen.fis.evaluate import evalfis
from dsgen.fis.reader import read_fis
from dsgen.model_file import load_model


def _write(path: Path, header: str, rows: np.ndarray) -> Path:
    path.write_text(header + "\n" + "".join(",".join(f"{v:.9g}" for v in r) + "\n" for r in rows))
    return path


def _table(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = rng.uniform([0.0, -5.0, 10.0], [1.0, 5.0, 20.0], (n, 3))
    y = np.sin(3 * x[:, 0]) + 0.1 * x[:, 1] ** 2 + 0.05 * x[:, 2]
    return np.column_stack([x, y])


@pytest.fixture
def data(tmp_path: Path) -> Path:
    return _write(tmp_path / "d.csv", "a,b,c,y", _table(120))


def _run(*args: str):
    return CliRunner().invoke(cli, ["anfis", "fit", *args])


def _lines(text: str, prefix: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith(prefix)]


# --------------------------------------------------------------------------------- refusals
def _edit(path: Path, line: int, column: int, value: str) -> Path:
    rows = path.read_text().splitlines()
    cells = rows[line - 1].split(",")
    cells[column] = value
    rows[line - 1] = ",".join(cells)
    path.write_text("\n".join(rows) + "\n")
    return path


BAD_DATA = {
    "missing target": (None, ["--target", "z"], "d.csv: no column 'z' (the header has: a, b, c, y)"),
    "not a number": ((5, 1, "abc"), [], "d.csv, line 5, column 'b': 'abc' is not a number"),
    "empty cell": ((9, 3, ""), [], "d.csv, line 9, column 'y': empty cell: expected a number"),
    "nan": ((7, 0, "nan"), [], "d.csv, line 7, column 'a': 'nan' is not a finite number"),
    "infinite": ((8, 2, "-inf"), [], "d.csv, line 8, column 'c': '-inf' is not a finite number"),
}


@pytest.mark.parametrize("case", list(BAD_DATA))
def test_bad_data_is_refused_naming_file_line_and_column(data, tmp_path, case):
    edit, extra, want = BAD_DATA[case]
    if edit is not None:
        _edit(data, *edit)
    args = [str(data), "--inputs", "a,b,c", "--target", "y", "--out", str(tmp_path / "m.json"), *extra]
    if "--target" in extra:
        args[4] = extra[1]
        args = args[:-2]
    res = _run(*args)
    assert res.exit_code == 2, res.output
    assert res.stderr.strip().endswith(want), res.stderr
    assert res.stderr.startswith("error: ") and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "m.json").exists()


def test_a_ragged_row_is_refused(data, tmp_path):
    text = data.read_text().splitlines()
    text[3] += ",1.0"
    data.write_text("\n".join(text) + "\n")
    res = _run(str(data), "--inputs", "a,b", "--target", "y", "--fis", str(tmp_path / "m.fis"))
    assert res.exit_code == 2 and "d.csv, line 4: 5 field(s), the header has 4" in res.stderr


def test_constant_input_constant_target_and_too_few_samples(tmp_path):
    table = _table(40)
    flat = table.copy()
    flat[:, 1] = 2.5
    res = _run(str(_write(tmp_path / "f.csv", "a,b,c,y", flat)), "--inputs", "a,b,c", "--target", "y", "--fis", "o.fis")
    assert res.exit_code == 2
    assert "f.csv, column 'b': input column 'b' is constant (2.5) in the training data" in res.stderr
    flat = table.copy()
    flat[:, 3] = 1.0
    res = _run(str(_write(tmp_path / "g.csv", "a,b,c,y", flat)), "--inputs", "a,b", "--target", "y", "--fis", "o.fis")
    assert res.exit_code == 2 and "target column 'y' is constant (1)" in res.stderr
    # 3 inputs x 3 gbell MFs, constant: 27 premise + 27 consequent parameters > 40 samples
    res = _run(
        str(_write(tmp_path / "h.csv", "a,b,c,y", table)), "--inputs", "a,b,c", "--target", "y", "--fis", "o.fis"
    )
    assert res.exit_code == 2
    assert "40 training samples for 54 modifiable parameters (27 premise, 27 consequent" in res.stderr
    assert not Path("o.fis").exists()


OPTION_ERRORS = {
    "nothing to write": ([], "nothing to write: give --out model.json, --fis FILE.fis, or both"),
    "both checks": (["--fis", "x.fis", "--check", "d.csv", "--check-fraction", "0.2"], "not both"),
    "bad fraction": (["--fis", "x.fis", "--check-fraction", "1.5"], "--check-fraction must be in (0, 1)"),
    "open MF type": (["--fis", "x.fis", "--mf-type", "sigmf"], "--mf-type 'sigmf': MATLAB's grid partition"),
    "unknown MF type": (["--fis", "x.fis", "--mf-type", "gaussmf,foo,trimf"], "--mf-type 'foo'"),
    "counts": (["--fis", "x.fis", "--mfs", "3,2"], "--mfs '3,2' gives 2 values for 3 inputs"),
    "count range": (["--fis", "x.fis", "--mfs", "1"], "every MF count must be an integer from 2 to 16"),
    "too many MFs for model.json": (["--out", "m.json", "--mfs", "2,16,2"], "16 MFs on an input: the model file holds"),
    "target among inputs": (["--fis", "x.fis", "--target", "a"], "--target 'a' is also one of --inputs"),
}


@pytest.mark.parametrize("case", list(OPTION_ERRORS))
def test_option_errors(data, case, monkeypatch):
    monkeypatch.chdir(data.parent)
    extra, want = OPTION_ERRORS[case]
    args = ["d.csv", "--inputs", "a,b,c", "--target", "y", *extra]
    if "--target" in extra[:-1]:
        del args[3:5]
    res = _run(*args)
    assert res.exit_code == 2, res.output
    assert want in res.stderr, res.stderr
    assert sorted(p.name for p in data.parent.iterdir()) == ["d.csv"]


def test_reader_fast_path_and_line_by_line_path_agree(tmp_path):
    table = _table(30)
    plain = _write(tmp_path / "plain.csv", "a,b,c,y", table)
    odd = tmp_path / "odd.csv"  # a BOM, spaces around numbers, blank lines, CRLF: pyarrow refuses, Python reads
    body = "".join(
        " , ".join(f"{v:.9g}" for v in r) + "\r\n" + ("\r\n" if i % 7 == 0 else "") for i, r in enumerate(table)
    )
    odd.write_bytes(("\ufeffa , b,c,y\r\n" + body).encode())
    want = read_columns(plain, ["c", "y", "a"])
    np.testing.assert_array_equal(read_columns(odd, ["c", "y", "a"]), want)
    np.testing.assert_allclose(want, table[:, [2, 3, 0]], rtol=1e-8)
    with pytest.raises(DataError, match="appears twice"):
        read_columns(_write(tmp_path / "dup.csv", "a,b,a,y", table), ["y"])
    with pytest.raises(DataError, match="no data rows"):
        read_columns(_write(tmp_path / "empty.csv", "a,b,c,y", table[:0]), ["y"])
    with pytest.raises(DataError, match="no such CSV file"):
        read_columns(tmp_path / "missing.csv", ["y"])


# --------------------------------------------------------------------------------- fitted models
@pytest.fixture(scope="module")
def zero_order(tmp_path_factory) -> dict:
    """One zero-order gauss2mf fit (2 inputs x 2 MFs, a quarter held out), model.json and .fis."""
    root = tmp_path_factory.mktemp("anfis_fit")
    csv = _write(root / "d.csv", "a,b,c,y", _table(120))
    model, fis = root / "m.json", root / "m.fis"
    res = _run(str(csv), "--inputs", "a,b", "--target", "y", "--out", str(model), "--fis", str(fis),
               "--mf-type", "gauss2mf", "--mfs", "2", "--epochs", "4", "--check-fraction", "0.25", "--seed", "3")  # fmt: skip
    assert res.exit_code == 0, res.output
    return {"root": root, "csv": csv, "model": model, "fis": fis, "result": res}


def test_zero_order_fit_writes_a_regressor_model_and_its_fis(zero_order):
    res = zero_order["result"]
    epochs = _lines(res.stderr, "epoch ")
    assert [line.split()[1] for line in epochs] == ["1/4", "2/4", "3/4", "4/4"]
    assert all(" check rmse " in line for line in epochs)
    assert "anfis: 2 inputs, 2x2 MFs (gauss2mf), 4 rules, constant outputs: training RMSE" in res.stdout
    model = load_model(zero_order["model"])
    assert model.n_clusters == 1 and not model.is_classifier and model.kind == "generic"
    assert model.feature_names == ("a", "b") and model.output_names == ("y",)
    doc = json.loads(zero_order["model"].read_text())
    table = read_columns(zero_order["csv"], ["a", "b", "y"])
    assert model.output_ranges == ((float(table[:, 2].min()), float(table[:, 2].max())),)
    np.testing.assert_array_equal(model.norm_lo, table[:, :2].min(axis=0))
    assert doc["provenance"]["n_train"] == 90 and doc["provenance"]["n_check"] == 30
    assert doc["training"]["epochs_run"] == 4 and len(doc["training"]["check_rmse"]) == 4
    assert {mf["type"] for row in doc["anfis"]["clusters"][0]["mfs"] for mf in row} == {"gauss2mf"}
    # the .fis (physical units) under MATLAB evalfis semantics = the model (unit axes) = what was reported
    fis = read_fis(zero_order["fis"])
    x = table[:, :2]
    y_model = model.anfis[0].evaluate((x - model.norm_lo) / (model.norm_hi - model.norm_lo))
    np.testing.assert_allclose(evalfis(fis, x)[:, 0], y_model, rtol=1e-12, atol=1e-12)
    assert doc["metrics"]["train_rmse"] == pytest.approx(min(doc["training"]["train_rmse"]), rel=0.2)


def _ghdl_or_skip():
    from dsgen.verify.ghdl import find_ghdl

    try:
        return find_ghdl()
    except ToolError as exc:
        if os.environ.get("CI"):
            pytest.fail(f"GHDL is required in CI: {exc}")
        pytest.skip(f"*** GHDL NOT INSTALLED: the fitted model's simulation NOT RUN *** ({exc})")


def test_zero_order_fit_goes_through_spec_emit_vhdl_and_verify(zero_order):
    _ghdl_or_skip()
    root, model = zero_order["root"], str(zero_order["model"])
    runner = CliRunner()
    for args in (
        ["spec", model, "--out", str(root / "spec.json")],
        ["emit-vhdl", model, "--spec", str(root / "spec.json"), "--out", str(root / "vhdl")],
        ["verify", model, "--vhdl", str(root / "vhdl"), "--vectors", "200", "--no-fidelity",
         "--json", str(root / "report.json")],
    ):  # fmt: skip
        res = runner.invoke(cli, args)
        assert res.exit_code == 0, res.output
    report = json.loads((root / "report.json").read_text())
    vhdl = report["vhdl"]
    assert vhdl["passed"] and vhdl["vectors"] == 200 and vhdl["mismatches"] == 0


def test_first_order_fit_with_mixed_types_and_counts_writes_the_fis(tmp_path):
    csv = _write(tmp_path / "d.csv", "a,b,c,y", _table(150, seed=1))
    check = _write(tmp_path / "chk.csv", "a,b,c,y", _table(40, seed=2))
    fis_path = tmp_path / "lin.fis"
    res = _run(str(csv), "--inputs", "a,b,c", "--target", "y", "--fis", str(fis_path), "--output", "linear",
               "--mfs", "2,3,2", "--mf-type", "trimf,gaussmf,gbellmf", "--epochs", "3", "--check", str(check))  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "3 inputs, 2x3x2 MFs (gaussmf, gbellmf, trimf), 12 rules, linear outputs" in res.stdout
    fis = read_fis(fis_path)
    assert [len(v.mfs) for v in fis.inputs] == [2, 3, 2] and len(fis.rules) == 12
    assert [v.mfs[0].type for v in fis.inputs] == ["trimf", "gaussmf", "gbellmf"]
    assert all(mf.type == "linear" and len(mf.params) == 4 for mf in fis.outputs[0].mfs)
    chk = read_columns(check, ["a", "b", "c", "y"])
    rms = float(np.sqrt(np.mean((evalfis(fis, chk[:, :3])[:, 0] - chk[:, 3]) ** 2)))
    reported = float(res.stdout.split("checking RMSE ")[1].split(" ")[0])
    assert rms == pytest.approx(reported, rel=1e-5)
