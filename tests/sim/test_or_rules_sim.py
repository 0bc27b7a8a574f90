"""OR rules (docs/rules.md) in GHDL and gcc, through the CLI as a user runs it: ``fis import`` of
a ``.fis`` with OR rules (max or probor, mixed with prod or min AND rules, NOT and unused inputs
in OR rules), ``emit-vhdl`` for ``paper``, ``serial`` and ``stream`` (standard and deep) and ``verify`` (every stage bit-exact);
the accelerator C model of the two-input models by gcc against the reference on vectors, on
every code and with forced D = 0. The three-input model has rules that share their first tables
but not their op (the prefix sharing of both architectures); rule weights on OR and AND rules (folded into
every table of a min or max rule, into input 0's of a prod or probor rule); examples/matlab_fis/trap_scattered.fis on every
architecture."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dsgen.fis.writer import fis_text
from dsgen.model_file import load_model
from dsgen.quantized.build import spec_from_model
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.options import SpecOptions
from dsgen.verify.integrity import check_c_tables
from tests.unit.test_or_rules import or_model, weighted_model

from .test_c_build import require_gcc
from .test_fis_hw_sim import _run, check_accelerator_c

pytestmark = [pytest.mark.ghdl, pytest.mark.gcc]

VECTORS = 200
CASES = {"or2_probor_prod": ("or2", "probor", "prod"), "or2_max_min": ("or2", "max", "min"),
         "or3_max_prod": ("or3", "max", "prod"), "or3_probor_min": ("or3", "probor", "min"),
         "or2_max_min_weighted": ("or2", "max", "min"), "or2_probor_min_weighted": ("or2", "probor", "min")}  # fmt: skip


EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "matlab_fis" / "trap_scattered.fis"


@pytest.fixture(scope="module")
def imported(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("or_rules")
    out = {}
    for key, args in CASES.items():
        fis = weighted_model(*args) if key.endswith("_weighted") else or_model(*args)
        (root / f"{key}.fis").write_text(fis_text(fis))
        out[key] = root / f"{key}.json"
        text = _run("fis", "import", str(root / f"{key}.fis"), "--out", str(out[key]))
        assert "of the output range" in text
    out["trap_scattered"] = root / "trap_scattered.json"  # the example: min AND with weights, a max OR rule
    assert "5 rules" in _run("fis", "import", str(EXAMPLE), "--out", str(out["trap_scattered"]))
    return out


#: (model, arch, pipeline): every model on paper and serial, the stream pipelines on some
RUNS = [(key, arch, "") for key in CASES for arch in ("paper", "serial")] + [
    ("or2_max_min_weighted", "stream", ""), ("or2_probor_min_weighted", "stream", "deep"),
    ("or2_probor_prod", "stream", ""), ("or3_max_prod", "stream", ""),
    ("or3_probor_min", "stream", "deep"), ("or2_max_min", "stream", "deep"),
    ("trap_scattered", "paper", ""), ("trap_scattered", "serial", ""), ("trap_scattered", "stream", ""),
]  # fmt: skip


@pytest.mark.parametrize("key, arch, pipeline", RUNS)
def test_or_rules_through_ghdl(ghdl, imported, tmp_path, key, arch, pipeline):
    model_json = imported[key]
    deep = ("--pipeline", pipeline) if pipeline else ()
    vhdl = tmp_path / "vhdl"
    _run("spec", str(model_json), "--arch", arch, "--out", str(tmp_path / "spec.json"), *deep)
    spec = DesignSpec.from_dict(json.loads((tmp_path / "spec.json").read_text()))
    _run("emit-vhdl", str(model_json), "--arch", arch, "--out", str(vhdl), *deep)
    assert spec.arch == arch and spec.spec_hash in (vhdl / "dsgen.json").read_text()
    methods = ("max", "min") if key == "trap_scattered" else CASES[key][1:]
    assert spec.rule_connectives and (spec.or_method, spec.and_method) == methods
    assert bool(spec.table_weights) == (key.endswith("_weighted") or key == "trap_scattered")
    report = tmp_path / "report.json"
    text = _run(
        "verify", str(model_json), "--vhdl", str(vhdl), "--vectors", str(VECTORS), "--no-fidelity",
        "--json", str(report),
    )  # fmt: skip
    assert "verification passed: VHDL (GHDL) bit-exact" in text
    v = json.loads(report.read_text())["vhdl"]
    assert v["passed"] and v["vectors"] == VECTORS and v["mismatches"] == 0
    assert v["latency_cycles"] == v["latency_expected"] == spec.latency_cycles
    if not pipeline:  # the CLI's spec is the model's spec for the architecture
        assert spec.spec_hash == spec_from_model(load_model(model_json), SpecOptions(arch=arch)).spec_hash


@pytest.mark.parametrize("key", ["or2_probor_prod", "or2_max_min", "or2_max_min_weighted", "or2_probor_min_weighted"])
def test_or_rules_through_gcc(imported, tmp_path, key):
    require_gcc()
    spec = spec_from_model(load_model(imported[key]))
    check_accelerator_c(spec, tmp_path / "c", VECTORS, seed=4)
    model_c = tmp_path / "c" / "host" / "accel_model.c"
    text = model_c.read_text()
    assert "RuleOr[6]" in text
    findings, _ = check_c_tables(spec, tmp_path / "c")
    assert not findings
    # the integrity check names a changed OR word of the C model (1 for max, V_r for probor)
    r, v = next((r, v) for r, v in enumerate(spec.rule_or_words) if v)
    start = text.index("RuleOr[6] = {")
    body = text[start:].split("};", 1)[0]
    words = body.split("{", 1)[1].replace("\n", " ").split(",")
    assert int(words[r].strip().rstrip("U")) == v
    words[r] = f" {v - 1}U"
    model_c.write_text(text[:start] + body.split("{", 1)[0] + "{" + ",".join(words) + text[start + len(body) :])
    findings, _ = check_c_tables(spec, tmp_path / "c")
    assert len(findings) == 1
    assert f"table RuleOr[{r}] ([rule]): expected {v}, the file holds {v - 1}" in findings[0].message
