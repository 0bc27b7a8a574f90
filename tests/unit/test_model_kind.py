"""One rule for what a model must be: the loader accepts any consistent FIS; the commands that
compute the driving-style features (classify, personalize) require a driving-style model,
checked in one place before any work, and say so in one line.

Every command runs on a 2-input model and on a model with its feature names reordered:
spec, fidelity, emit-vhdl and emit-c accept both (emit-c writes the accelerator's C alone);
classify and personalize refuse both with the same message; none shows a traceback.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsgen.cli import cli
from dsgen.errors import ModelFileError
from dsgen.features import FEATURE_NAMES, Premises
from dsgen.fidelity import trained_like_cores
from dsgen.model_file import SCHEMA, SCHEMA_VERSION, model_from_dict


def _doc(names: list[str]) -> dict:
    n = len(names)
    cores = trained_like_cores(n_inputs=n)
    lo_hi = {"thw_rms": (0.6, 3.0), "teth": (0.0, 40.0), "tith": (0.0, 12.0)}
    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "dsgen_version": "0.1.0",
        "features": {
            "names": names,
            "norm_lo": [lo_hi[f][0] for f in names],
            "norm_hi": [lo_hi[f][1] for f in names],
            "thw_star_s": 1.5,
            "premises": Premises().to_dict(),
        },
        "anfis": {"n_inputs": n, "n_mfs": 3, "clusters": [c.to_dict() for c in cores]},
        "planes": [{"coefficients": [0.5, 0.8, -0.3], "min_thw_s": 1.0, "points": []} for _ in cores],
    }


GENERIC = {
    "two_inputs": ["thw_rms", "tith"],
    "reordered": ["tith", "thw_rms", "teth"],
}
#: Commands that only need the FIS (any inputs), and those that compute the driving-style features.
ANY_MODEL = ("spec", "fidelity", "emit-vhdl", "emit-c")
DRIVING_STYLE_ONLY = ("classify", "personalize")


def _args(command: str, model: Path, tmp: Path) -> list[str]:
    feats = tmp / "features.csv"
    if not feats.exists():
        from dsgen.features import extract_features, write_features_csv
        from dsgen.pipeline import default_trips

        write_features_csv(extract_features(default_trips().trips), feats)
    return {
        "spec": ["spec", str(model), "--out", str(tmp / "spec.json")],
        "fidelity": ["fidelity", str(model)],
        "emit-vhdl": ["emit-vhdl", str(model), "--out", str(tmp / "vhdl")],
        "classify": ["classify", str(model), str(feats)],
        "personalize": ["personalize", "--model", str(model)],
        "emit-c": ["emit-c", str(model), "--out", str(tmp / "c")],
    }[command]


def test_kinds():
    assert model_from_dict(_doc(list(FEATURE_NAMES))).kind == "driving-style"
    for names in GENERIC.values():
        assert model_from_dict(_doc(names)).kind == "generic"


@pytest.mark.parametrize("which", list(GENERIC))
@pytest.mark.parametrize("command", ANY_MODEL)
def test_fis_commands_accept_any_model(tmp_path, which, command):
    model = tmp_path / "model.json"
    model.write_text(json.dumps(_doc(GENERIC[which])))
    res = CliRunner().invoke(cli, _args(command, model, tmp_path))
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output


@pytest.mark.parametrize("which", list(GENERIC))
@pytest.mark.parametrize("command", DRIVING_STYLE_ONLY)
def test_feature_commands_refuse_a_generic_model_in_one_line(tmp_path, which, command):
    names = GENERIC[which]
    model = tmp_path / "model.json"
    model.write_text(json.dumps(_doc(names)))
    res = CliRunner().invoke(cli, _args(command, model, tmp_path))
    assert res.exit_code == 2, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    expected = (
        f"error: {model}: field 'features.names': {command} needs a driving-style model, whose inputs are "
        f"the features {list(FEATURE_NAMES)} in this order; got {names} (spec, fidelity, emit-vhdl, emit-c "
        f"(the accelerator's C alone) and verify --vhdl/--c accept any model)"
    )
    assert res.output.strip().splitlines() == [expected]
    assert not (tmp_path / "c").exists()  # refused before any work


def test_the_rule_is_one_function_for_the_python_api():
    from dsgen.emit.c import render_c
    from dsgen.model_file import require_driving_style
    from dsgen.personalize import personalize
    from dsgen.pipeline import default_trips
    from dsgen.quantized.build import spec_from_model

    model = model_from_dict(_doc(GENERIC["reordered"]), source="m.json")
    spec = spec_from_model(model)
    with pytest.raises(ModelFileError) as want:
        require_driving_style(model, "personalize")
    with pytest.raises(ModelFileError) as got:
        personalize(default_trips().trips, model, spec)
    assert str(got.value) == str(want.value)
    with pytest.raises(ModelFileError, match="emit-c needs a driving-style model"):
        render_c(spec, model)  # the application's API; the CLI passes no model for a generic one


def test_emit_c_of_a_generic_model_writes_the_accelerator_c_alone(tmp_path):
    model = tmp_path / "model.json"
    model.write_text(json.dumps(_doc(GENERIC["two_inputs"])))
    res = CliRunner().invoke(cli, ["emit-c", str(model), "--out", str(tmp_path / "c")])
    assert res.exit_code == 0, res.output
    assert "a generic model: the accelerator's C only" in res.output
    files = {p.relative_to(tmp_path / "c").as_posix() for p in (tmp_path / "c").rglob("*") if p.is_file()}
    assert "src/dsgen.c" in files and "host/accel_model.c" in files
    assert not any(f.startswith("target/") or f.endswith(("_app.c", "_features.c", "_planes.c")) for f in files)
    res = CliRunner().invoke(cli, ["emit-c", str(model), "--out", str(tmp_path / "c2"), "--learning-segments", "3"])
    assert res.exit_code == 2 and "driving-style application" in res.output and not (tmp_path / "c2").exists()


@pytest.mark.parametrize(
    "field, value, words, got",
    [
        (
            "norm_lo",
            [-1.0, 0.0, 0.0],
            "features.norm_lo[0]': classify needs a driving-style model, whose normalization "
            "starts within the feature's range: expected 0 <= value <= 4.5 (thw_rms in s",
            "got -1",
        ),
        (
            "norm_lo",
            [0.6, 60.0, 0.0],
            "features.norm_lo[1]': classify needs a driving-style model, whose normalization "
            "starts within the feature's range: expected 0 <= value <= 59.9 (teth in s",
            "got 60",
        ),
    ],
)
def test_driving_style_normalization_within_the_physical_range(tmp_path, field, value, words, got):
    doc = _doc(list(FEATURE_NAMES))
    doc["features"][field] = value
    doc["features"]["norm_hi"] = [max(v + 1.0, h) for v, h in zip(value, doc["features"]["norm_hi"])]
    model = model_from_dict(doc, source="m.json")
    assert model.kind == "generic"
    from dsgen.model_file import require_driving_style

    with pytest.raises(ModelFileError) as exc:
        require_driving_style(model, "classify")
    assert words in str(exc.value) and got in str(exc.value)
