"""``--arch-param KEY=VALUE`` (issue 14): the architecture parameters on the command line,
checked against each architecture's declared parameters; ``--pipeline`` is its shorthand."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsgen import archs
from dsgen.cli import cli
from dsgen.errors import SpecError
from dsgen.quantized.design import load_spec


def _spec(runner: CliRunner, model: Path, out: Path, *args: str) -> dict:
    r = runner.invoke(cli, ["spec", str(model), "--out", str(out), *args])
    assert r.exit_code == 0, r.output
    return json.loads(out.read_text(encoding="utf-8"))


def test_pipeline_is_the_shorthand_of_its_arch_param(small_model, tmp_path: Path):
    model = small_model(tmp_path / "model.json")
    runner = CliRunner()
    deep = _spec(runner, model, tmp_path / "a.json", "--arch", "stream", "--pipeline", "deep")
    by_name = _spec(runner, model, tmp_path / "b.json", "--arch", "stream", "--arch-param", "pipeline=deep")
    by_value = _spec(runner, model, tmp_path / "c.json", "--arch", "stream", "--arch-param", "pipeline=1")
    assert deep == by_name == by_value
    assert load_spec(tmp_path / "a.json").spec_hash == load_spec(tmp_path / "b.json").spec_hash
    standard = _spec(runner, model, tmp_path / "d.json", "--arch", "stream")
    named_standard = _spec(runner, model, tmp_path / "e.json", "--arch", "stream", "--arch-param", "pipeline=standard")
    assert standard == named_standard and standard != deep
    # a preset's default yields to a value given, in any order
    mixed = _spec(
        runner, model, tmp_path / "f.json", "--arch", "stream", "--arch-param", "sop_fan_in=4", "--pipeline", "deep"
    )
    assert load_spec(tmp_path / "f.json").arch_params == {"pipeline": 1, "sop_fan_in": 4, "div_bits_per_stage": 1}
    assert mixed != deep
    serial = _spec(runner, model, tmp_path / "g.json", "--arch", "serial", "--arch-param", "cores_per_mac=3")
    assert load_spec(tmp_path / "g.json").arch_params == {"cores_per_mac": 3} and serial["arch"] == "serial"


@pytest.mark.parametrize(
    ("arch", "items", "message"),
    [
        (
            "stream",
            ["fan_out=2"],
            "architecture stream has no parameter 'fan_out' (its parameters: sop_fan_in=2..16 (default 4), "
            "div_bits_per_stage=1..8 (default 4), pipeline=standard|deep (default standard))",
        ),
        ("stream", ["sop_fan_in=1"], "stream parameter sop_fan_in=1: expected 2..16"),
        ("stream", ["sop_fan_in=four"], "sop_fan_in takes 2..16, not 'four'"),
        ("stream", ["pipeline=fast"], "pipeline takes 0 (standard) or 1 (deep), not 'fast'"),
        ("stream", ["pipeline=2"], "stream parameter pipeline=2: expected 0 (standard) or 1 (deep)"),
        ("stream", ["sop_fan_in"], "--arch-param 'sop_fan_in': expected KEY=VALUE (arch stream: sop_fan_in=2..16"),
        ("stream", ["sop_fan_in=2", "sop_fan_in=3"], "sop_fan_in given twice (2 and 3)"),
        ("serial", ["cores_per_mac=0"], "serial parameter cores_per_mac=0: expected 1..30"),
        ("paper", ["sop_fan_in=2"], "architecture paper has no parameter 'sop_fan_in' (its parameters: none)"),
    ],
)
def test_arch_param_errors_name_the_valid_keys_and_values(small_model, tmp_path: Path, arch, items, message):
    with pytest.raises(SpecError) as exc:
        archs.get(arch).parse_params(items)
    assert message in str(exc.value)
    model = small_model(tmp_path / "model.json")
    args = [a for item in items for a in ("--arch-param", item)]
    r = CliRunner().invoke(cli, ["spec", str(model), "--arch", arch, *args, "--out", str(tmp_path / "s.json")])
    assert r.exit_code != 0 and message in r.output and "Traceback" not in r.output, r.output
    assert not (tmp_path / "s.json").exists()


def test_arch_param_on_emit_verify_and_synth(small_model, tmp_path: Path):
    model = small_model(tmp_path / "model.json")
    runner = CliRunner()
    spec_path = tmp_path / "deep.json"
    _spec(runner, model, spec_path, "--arch", "stream", "--pipeline", "deep")
    # with --spec, the parameters given must be the spec's
    r = runner.invoke(
        cli,
        [
            "emit-vhdl",
            str(model),
            "--spec",
            str(spec_path),
            "--arch-param",
            "sop_fan_in=4",
            "--out",
            str(tmp_path / "x"),
        ],
    )
    assert r.exit_code != 0 and "--arch-param sop_fan_in=4 given, but the spec has sop_fan_in=2" in r.output
    r = runner.invoke(
        cli, ["verify", str(model), "--spec", str(spec_path), "--pipeline", "standard", "--vhdl", str(tmp_path)]
    )
    assert r.exit_code != 0 and "--arch-param pipeline=standard given, but the spec has pipeline=deep" in r.output
    # without --spec: the design of the parameters (the folder records the pipeline)
    out = tmp_path / "v"
    r = runner.invoke(
        cli, ["emit-vhdl", str(model), "--arch", "stream", "--arch-param", "pipeline=deep", "--out", str(out)]
    )
    assert r.exit_code == 0, r.output
    assert load_spec(spec_path).spec_hash[:12] in r.output
    r = runner.invoke(cli, ["emit-vhdl", str(model), "--arch", "serial", "--pipeline", "deep", "--out", str(out)])
    assert (
        r.exit_code != 0 and "--pipeline deep is an option of --arch" in r.output and "not of --arch serial" in r.output
    )
    r = runner.invoke(cli, ["synth", str(out), "--arch-param", "sop_fan_in=2"])
    assert r.exit_code != 0 and "--arch-param needs --model" in r.output
    r = runner.invoke(cli, ["synth", "--model", str(model), "--arch", "paper", "--arch-param", "cores_per_mac=3"])
    assert r.exit_code != 0 and "no --arch has parameter 'cores_per_mac' (paper: none)" in r.output


def test_synth_applies_each_arch_param_to_the_architectures_that_have_it(small_model, tmp_path: Path):
    from dsgen.commands.synth import _emit_for_model
    from dsgen.emit.folder_info import read_folder_info

    model = small_model(tmp_path / "model.json")
    dirs = _emit_for_model(model, ("paper", "stream"), tmp_path / "w", ("deep",), (), ("sop_fan_in=4",))
    assert [d.parent.name for d in dirs] == ["paper", "stream-deep-sop_fan_in4"]
    info = read_folder_info(dirs[1], "vhdl")
    assert info["pipeline"] == "deep"
    pkg = (dirs[1] / "dsgen_pkg.vhd").read_text(encoding="utf-8")
    assert "stream_sop_fan_in_c : positive := 4" in pkg and "stream_div_bits_c : positive := 1" in pkg
