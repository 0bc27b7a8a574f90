"""Any MATLAB MF type in a dsgen model: the unit-axis map, the model file's ``mfs`` (and the old
layout unchanged), the import of grids of every type, one-network models, fidelity relative
to the output range and the width to raise, the register map without CLASS, the MF plots."""

from __future__ import annotations

import copy
import dataclasses
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.anfis.params import AnfisParams, UnitMf
from dsgen.cli import cli
from dsgen.errors import ModelFileError, SpecError
from dsgen.fidelity import TARGET_REL_ERROR, fidelity, sweep, trained_like_cores, width_advice
from dsgen.fis.convert import fis_from_model, model_document, model_from_fis, unfired_codes
from dsgen.fis.errors import FisError, MfParamError
from dsgen.fis.evaluate import evalfis
from dsgen.fis.mf import MF_TYPES, ROLES, evaluate_mf, from_unit, to_unit
from dsgen.fis.model import FisModel, MembershipFunction, Rule, Variable
from dsgen.fis.reader import parse_fis
from dsgen.fis.writer import fis_text
from dsgen.model_file import MF_ROLE_BOUNDS, NETWORKS_RANGE, load_model, model_from_dict, save_model
from dsgen.quantized.build import build_spec, spec_from_model
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.options import SpecOptions
from dsgen.quantized.regmap import default_regmap
from dsgen.reference import accelerator, y_to_float
from dsgen.verify.vectors import axi_script, make_vectors

MF = MembershipFunction

#: Three MFs of every type on [0, 10] that together cover the range (no code fires no rule);
#: the parameters include MATLAB's edge cases (shoulders, steps, a fractional bell exponent).
TYPE_MFS: dict[str, tuple[tuple[float, ...], ...]] = {
    "gbellmf": ((2, 1.5, 0), (2.5, 2, 5), (2, 3, 10)),
    "gaussmf": ((2, 0), (1.5, 5), (2.5, 10)),
    "gauss2mf": ((1, 0, 2, 2), (1.5, 4, 1, 6), (2, 9, 1, 10)),
    "trimf": ((0, 0, 5), (0, 5, 10), (5, 10, 10)),
    "trapmf": ((0, 0, 2, 5), (2, 4, 6, 8), (5, 8, 10, 10)),
    "sigmf": ((-2, 3), (0.5, 5), (3, 7)),
    "dsigmf": ((2, 1, 2, 4), (3, 3, 3, 7), (1, 6, 2, 11)),
    "psigmf": ((2, -1, -2, 4), (3, 3, -3, 7), (1, 6, -2, 12)),
    "smf": ((-2, 5), (4, 4), (6, 9)),
    "zmf": ((1, 4), (6, 6), (5, 12)),
    "pimf": ((-1, 0, 2, 5), (1, 4, 6, 9), (5, 8, 10, 11)),
}


def _grid(types: tuple[str, str], n_out: int = 1, ranges=((0.0, 10.0), (-3.0, 7.0)), out_range=(-4.0, 6.0)):
    """A 2-input x 3-MF grid whose input i holds the MFs of ``types[i]`` (moved onto its range)."""
    inputs = []
    for i, (t, (lo, hi)) in enumerate(zip(types, ranges)):
        span = (hi - lo) / 10.0
        mfs = tuple(
            MF(f"m{j}", t, from_unit(t, to_unit(t, p, 0.0, 10.0), lo, 10.0 * span)) for j, p in enumerate(TYPE_MFS[t])
        )
        inputs.append(Variable(f"x{i}", (lo, hi), mfs))
    rules = tuple(Rule((1 + r // 3, 1 + r % 3), (r + 1,) * n_out) for r in range(9))
    outs = tuple(
        Variable(f"y{o}", out_range, tuple(MF(f"c{r}", "constant", (float(r - 4 + o),)) for r in range(9)))
        for o in range(n_out)
    )
    return FisModel(name=f"{types[0]}_{types[1]}", inputs=tuple(inputs), outputs=outs, rules=rules)


# ------------------------------------------------------------------------------ the unit-axis map
@pytest.mark.parametrize("name", list(MF_TYPES))
def test_to_unit_moves_every_type_exactly(name):
    t = MF_TYPES[name]
    assert len(t.roles) == t.n_params and set(t.roles) <= set(ROLES)
    lo, span = -3.25, 17.5
    x = np.linspace(lo - 2.0, lo + span + 2.0, 2001)
    for params in TYPE_MFS[name]:
        phys = from_unit(name, to_unit(name, params, 0.0, 10.0), lo, span)  # the MF stretched onto [lo, lo + span]
        unit = to_unit(name, phys, lo, span)
        np.testing.assert_allclose(evaluate_mf(name, (x - lo) / span, unit), evaluate_mf(name, x, phys), atol=1e-12)
        np.testing.assert_allclose(from_unit(name, unit, lo, span), phys, rtol=1e-15, atol=1e-14)


def test_roles_are_what_the_formulas_say():
    # a position moves with the axis, a width scales, a slope scales inversely, a shape stays
    assert to_unit("gbellmf", (4, 2, 7), 3, 2) == (2.0, 2.0, 2.0)
    assert to_unit("sigmf", (1.5, 7), 3, 2) == (3.0, 2.0)
    assert to_unit("gauss2mf", (4, 5, 6, 9), 3, 2) == (2.0, 1.0, 3.0, 3.0)
    assert to_unit("trapmf", (3, 3, 5, 7), 3, 2) == (0.0, 0.0, 1.0, 2.0)
    with pytest.raises(MfParamError, match="span > 0"):
        to_unit("trimf", (0, 1, 2), 0, 0)
    with pytest.raises(MfParamError, match="trimf needs 3 parameters"):
        to_unit("trimf", (0, 1), 0, 1)
    with pytest.raises(MfParamError, match="unknown membership function type 'bellmf'"):
        from_unit("bellmf", (0, 1), 0, 1)


# ------------------------------------------------------------------------------ the model file
def _mfs_network(c_scale: float = 1.0) -> AnfisParams:
    mfs = [
        [UnitMf("trimf", (0.0, 0.0, 0.5)), UnitMf("gaussmf", (0.2, 0.5)), UnitMf("trapmf", (0.5, 0.8, 1.0, 1.0))],
        [UnitMf("smf", (0.2, 0.6)), UnitMf("zmf", (0.2, 0.6)), UnitMf("gbellmf", (0.25, 2.0, 0.5))],
    ]
    return AnfisParams.from_mfs(mfs, c_scale * np.linspace(-1.0, 2.0, 9))


def _doc(networks: list[AnfisParams], names=("p", "q")) -> dict:
    from dsgen.model_file import SCHEMA, SCHEMA_VERSION

    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "dsgen_version": "0.1.0",
        "features": {
            "names": list(names),
            "norm_lo": [0.0, 1.0],
            "norm_hi": [1.0, 5.0],
            "thw_star_s": 1.5,
            "premises": {},
        },
        "anfis": {"n_inputs": 2, "n_mfs": 3, "clusters": [p.to_dict() for p in networks]},
        "planes": [{"coefficients": [1.5, 0.0, 0.0], "min_thw_s": 1.5, "points": []} for _ in networks],
    }


def test_mfs_round_trip_through_the_model_file(tmp_path):
    net = _mfs_network()
    model = save_model(_doc([net]), tmp_path / "m.json")
    back = load_model(tmp_path / "m.json")
    (p,) = back.anfis
    assert not p.is_gbell and p.unit_mfs() == net.unit_mfs() and np.array_equal(p.c, net.c)
    assert np.all(np.isnan(p.a)) and model.n_clusters == 1 and not model.is_classifier
    x = np.random.default_rng(0).uniform(0, 1, (500, 2))
    np.testing.assert_array_equal(p.evaluate(x), net.evaluate(x))
    expected = np.stack([[mf(x[:, i]) for mf in row] for i, row in enumerate(net.unit_mfs())], axis=0)
    np.testing.assert_array_equal(p.membership(x), np.moveaxis(expected, 2, 0))
    assert json.loads((tmp_path / "m.json").read_text())["anfis"]["clusters"][0]["mfs"][0][0] == {
        "type": "trimf",
        "params": [0.0, 0.0, 0.5],
    }


def test_old_layout_means_what_it_meant():
    """A model without mfs: bells a, b, e with the formula of every earlier dsgen (the default
    model's ROMs, spec hash and emitted files are unchanged; examples/vivado_zc702 checks the bytes)."""
    cores = trained_like_cores(n_inputs=2, n_cores=2)
    model = model_from_dict(_doc(list(cores)))
    assert all(p.is_gbell and p.mfs is None for p in model.anfis)
    x = np.random.default_rng(1).uniform(0, 1, (300, 2))
    for p, q in zip(model.anfis, cores):
        z = np.abs((x[:, :, None] - q.e[None]) / q.a[None])
        np.testing.assert_array_equal(p.membership(x), 1.0 / (1.0 + z ** (2.0 * q.b[None])))
    a = build_spec(model.anfis, model.norm_lo, model.norm_hi)
    b = build_spec(cores, model.norm_lo, model.norm_hi)
    assert a.spec_hash == b.spec_hash and model.output_ranges is None and model.is_classifier


def _mutate(path: str, value, *, delete: bool = False):
    doc = _doc([_mfs_network(), _mfs_network(0.5)])
    node = doc
    keys = path.split("/")
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    last = int(keys[-1]) if keys[-1].isdigit() else keys[-1]
    if delete:
        del node[last]
    else:
        node[last] = value
    return doc


BAD = [
    ("anfis/clusters/0/mfs/1/2/type", "bellmf", "anfis.clusters[0].mfs[1][2].type': expected one of ['gbellmf'"),
    ("anfis/clusters/0/mfs/0/1/params", [0.2], "mfs[0][1].params': expected 2 numbers [sigma c] for gaussmf"),
    (
        "anfis/clusters/1/mfs/0/0/params",
        [0.6, 0.5, 0.9],
        "clusters[1].mfs[0][0].params': trimf [a b c]: expected a <= b",
    ),
    ("anfis/clusters/0/mfs/0/1/params", [0.0, 0.5], "mfs[0][1].params[0]': expected 1e-6 <= |value| <= 1e6, got 0"),
    ("anfis/clusters/0/mfs/0/0/params", [0.0, 0.0, 2e6], "mfs[0][0].params[2]': expected |value| <= 1e6, got 2e6"),
    ("anfis/clusters/0/mfs/1/2/params", [0.25, 5000, 0.5], "mfs[1][2].params[1]': expected 0.001 <= value <= 1000"),
    ("anfis/clusters/0/mfs/1/2/params", [0.25, 2, "x"], "mfs[1][2].params[2]': expected a finite number"),
    ("anfis/clusters/0/mfs/1", [], "anfis.clusters[0].mfs[1]': expected a list of 3 MFs"),
    (
        "anfis/clusters/0/mfs",
        [[]],
        "anfis.clusters[0].mfs': expected a list of 2 inputs, each a list of its MFs ([3, 3])",
    ),
    ("anfis/clusters/0/a", [[1.0] * 3] * 2, "anfis.clusters[0].a': expected either a, b, e (generalized bells) or mfs"),
    ("anfis/clusters/0/output", {"name": "y", "range": [1, 1]}, "clusters[0].output.range': expected lo < hi"),
    ("anfis/clusters/0/output", {"name": "", "range": [0, 1]}, "clusters[0].output.name': expected a non-empty"),
    ("anfis/clusters/0/output", {"range": [0, 1]}, "field 'anfis.clusters[0].output.name': missing"),
    ("anfis/clusters/0/output", [0, 1], "field 'anfis.clusters[0].output': expected an object"),
]


@pytest.mark.parametrize("path, value, message", BAD, ids=[f"{b[0]}={b[1]}" for b in BAD])
def test_the_model_file_refuses_bad_mfs_naming_the_field(path, value, message):
    with pytest.raises(ModelFileError) as exc:
        model_from_dict(_mutate(path, value), source="m.json")
    assert message in str(exc.value) and str(exc.value).startswith("m.json: ")


def test_one_to_sixteen_networks():
    assert NETWORKS_RANGE == (1, 16)
    model_from_dict(_doc([_mfs_network()] * 16))
    for k in (0, 17):
        with pytest.raises(ModelFileError, match="anfis.clusters': expected a list of 1 to 16 ANFIS"):
            model_from_dict(_doc([_mfs_network()] * k))
    assert set(MF_ROLE_BOUNDS) == set(ROLES)


# ------------------------------------------------------------------------------ the import
PAIRS = [(t, u) for t, u in zip(MF_TYPES, list(MF_TYPES)[1:] + list(MF_TYPES)[:1])]


@pytest.mark.parametrize("types", PAIRS, ids=[f"{t}-{u}" for t, u in PAIRS])
def test_import_of_a_grid_of_every_type_equals_evalfis(types):
    fis = _grid(types, n_out=2)
    model = model_from_fis(fis, input_bits=8)
    assert model.n_clusters == 2 and model.output_ranges == ((-4.0, 6.0), (-4.0, 6.0))
    assert [mf.type for mf in model.anfis[0].unit_mfs()[1]] == [types[1]] * 3
    lo, hi = model.norm_lo, model.norm_hi
    x = np.random.default_rng(3).uniform(lo, hi, (400, 2))
    x = np.vstack([x, [lo, hi], [[p, 2.0] for mf in fis.inputs[0].mfs for p in mf.params if lo[0] <= p <= hi[0]]])
    y = evalfis(fis, x)
    for k, net in enumerate(model.anfis):
        np.testing.assert_allclose(net.evaluate((x - lo) / (hi - lo)), y[:, k], rtol=0, atol=1e-12)
    # fixed point against float at the default widths: within 1e-3 of the output range
    spec = spec_from_model(model)
    rel = fidelity(spec, model.anfis, output_ranges=model.output_ranges).max_rel_error
    assert rel is not None and rel <= TARGET_REL_ERROR
    # the export gives the same FIS back (to rounding) and the same design
    again = model_from_fis(fis_from_model(model))
    assert spec_from_model(again).hashed_dict() | {"model_sha256": ""} == spec_from_model(model).hashed_dict() | {
        "model_sha256": ""
    }
    for a, b in zip(fis_from_model(model)[0].inputs, fis.inputs):
        for ma, mb in zip(a.mfs, b.mfs):
            assert ma.type == mb.type and np.allclose(ma.params, mb.params, rtol=1e-14, atol=1e-13)
    (back,) = fis_from_model(model)  # a regressor of two outputs: one FIS of two outputs again
    assert parse_fis(fis_text(back)).outputs[1].range == (-4.0, 6.0) and back.n_outputs == 2


def test_an_all_gbell_import_keeps_the_bell_layout():
    model = model_from_fis(_grid(("gbellmf", "gbellmf")))
    assert model.anfis[0].is_gbell and "a" in model.data["anfis"]["clusters"][0]
    assert model.data["anfis"]["clusters"][0]["output"] == {"name": "y0", "range": [-4.0, 6.0]}


def test_one_output_is_a_one_network_regressor(tmp_path):
    model = model_from_fis(_grid(("trimf", "gaussmf")), input_bits=8)
    assert model.n_clusters == 1 and not model.is_classifier
    spec = spec_from_model(model)
    assert spec.n_cores == 1 and not spec.regmap.has("CLASS")
    rep = fidelity(spec, model.anfis, output_ranges=model.output_ranges)
    assert rep.meets() and rep.max_rel_error is not None and rep.max_rel_error <= TARGET_REL_ERROR
    assert "one network: no class" in rep.summary() and "no class target" in rep.targets_text()
    bad_class = replace(rep, class_agreement_vs_float=0.0)
    assert bad_class.meets()  # one network: the class is not a target


def test_codes_that_fire_no_rule():
    gap = replace(
        _grid(("trimf", "gaussmf")),
        inputs=(
            Variable(
                "x0", (0, 10), (MF("a", "trimf", (0, 0, 3)), MF("b", "trimf", (2, 4, 5)), MF("c", "trimf", (6, 8, 10)))
            ),
            _grid(("trimf", "gaussmf")).inputs[1],
        ),
    )
    model = model_from_fis(gap)
    dead = unfired_codes(model, 8)
    # between the 2nd and 3rd triangle, [5, 6], and at x = 10, the 3rd triangle's c (trimf is 0 there)
    assert dead == [(0, q) for q in range(128, 154)] + [(0, 255)]
    assert 127 / 255 * 10 < 5.0 <= 128 / 255 * 10 and 153 / 255 * 10 <= 6.0 < 154 / 255 * 10
    spec = spec_from_model(model)  # no rule fires there: the hardware answers the range's midpoint, as MATLAB
    lo, hi = gap.outputs[0].range
    assert spec.y_dz == (round((lo + hi) / 2 * 2**spec.y_fmt.frac_bits),)
    codes = np.array([[q, 0] for q in range(128, 154)] + [[255, 7]], dtype=np.int64)
    trace = accelerator(spec, codes)
    assert trace.dz.all() and np.all(trace.y[:, 0] == spec.y_dz[0])
    x = model.norm_lo + codes / 255.0 * (model.norm_hi - model.norm_lo)
    np.testing.assert_allclose(y_to_float(spec, trace.y[:, 0]), evalfis(gap, x)[:, 0], atol=2**-spec.y_fmt.frac_bits)
    report = sweep(spec, model.anfis)
    assert report.dz_count > 0 and report.max_abs_error_vs_float < 1e-3 * (hi - lo)
    centred = model_from_fis(replace(gap, outputs=(replace(gap.outputs[0], range=(-6.0, 6.0)),)))
    assert spec_from_model(centred).y_dz == () and "y_dz" not in spec_from_model(centred).to_dict()  # 0: the divider's


def test_import_takes_a_different_mf_count_per_input_as_a_rule_list():
    fis = _grid(("trimf", "gaussmf"))
    two = replace(fis.inputs[1], mfs=fis.inputs[1].mfs[:2])
    odd = replace(
        fis, inputs=(fis.inputs[0], two), rules=tuple(Rule((1 + r // 2, 1 + r % 2), (r + 1,)) for r in range(6))
    )
    doc = model_document(odd)
    assert doc["anfis"]["n_mfs"] == [3, 2] and doc["anfis"]["rules"] == [list(r.antecedent) for r in odd.rules]
    model = model_from_dict(doc)
    x = np.random.default_rng(3).uniform(0.0, 1.0, (50, 2))
    lo, hi = model.norm_lo, model.norm_hi
    np.testing.assert_allclose(model.anfis[0].evaluate(x), evalfis(odd, lo + x * (hi - lo))[:, 0], rtol=1e-12)


# ------------------------------------------------------------------------------ fidelity and its refusal
def test_cli_import_reports_the_error_relative_to_the_range(tmp_path):
    path = tmp_path / "g.fis"
    path.write_text(fis_text(_grid(("pimf", "dsigmf"), n_out=2)))
    res = CliRunner().invoke(cli, ["fis", "import", str(path), "--out", str(tmp_path / "m.json")])
    assert res.exit_code == 0, res.output
    assert "(dsigmf, pimf), 9 rules" in res.output and "of the output range (largest per network)" in res.output
    assert "wrote" in res.output and "(2 networks, kind generic); several outputs: a regressor" in res.output
    res = CliRunner().invoke(cli, ["fidelity", str(tmp_path / "m.json"), "--json", str(tmp_path / "f.json")])
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "f.json").read_text())
    assert doc["output_spans"] == [10.0, 10.0] and doc["max_rel_error"] == max(doc["per_core_rel_error"])
    assert doc["max_rel_error"] == pytest.approx(doc["max_abs_error_vs_float"] / 10.0)
    assert "targets (max error <= 0.001 of the output range, no class target (several outputs: a regressor)): met" in (
        res.output
    )
    assert doc["regressor"] is True


def test_a_design_too_coarse_for_the_range_is_refused_naming_the_width(tmp_path):
    """Consequents of +-1e5 in an output range of [-1, 1]: their 18-bit rounding alone is off by
    up to 0.5, a quarter of the range."""
    fis = _grid(("trimf", "gaussmf"), out_range=(-1.0, 1.0))
    big = replace(
        fis.outputs[0], mfs=tuple(MF(mf.name, "constant", (mf.params[0] * 25_000 + 0.3,)) for mf in fis.outputs[0].mfs)
    )
    path = tmp_path / "big.fis"
    path.write_text(fis_text(replace(fis, outputs=(big,))))
    res = CliRunner().invoke(cli, ["fis", "import", str(path), "--out", str(tmp_path / "m.json")])
    assert res.exit_code == 2, res.output
    assert f"error: {path}: the fixed-point design misses 0.001 of the output range" in res.output
    assert "raise c_bits (now 18, the DSP B port's width: raise dsp_b_bits with it)" in res.output
    assert "nothing written" in res.output and not (tmp_path / "m.json").exists()
    # the same figure and advice from dsgen fidelity
    doc = model_document(replace(fis, outputs=(big,)))
    save_model(doc, tmp_path / "m.json")
    res = CliRunner().invoke(cli, ["fidelity", str(tmp_path / "m.json")])
    assert res.exit_code == 1 and "NOT met" in res.output and "raise c_bits" in res.output
    # with wider consequents (a 25-bit DSP B port) their rounding is no longer what limits it
    model = load_model(tmp_path / "m.json")
    coarse = spec_from_model(model)
    wide = spec_from_model(model, SpecOptions(c_bits=25, dsp_b_bits=25, mu_bits=17))
    rep_coarse = fidelity(coarse, model.anfis, output_ranges=model.output_ranges)
    rep_wide = fidelity(wide, model.anfis, output_ranges=model.output_ranges)
    assert rep_wide.max_abs_error_vs_float < rep_coarse.max_abs_error_vs_float
    assert width_advice(wide, model.anfis, rep_wide).startswith("raise mu_bits (now 17) and prod_bits")


def test_width_advice_names_the_memberships_when_the_consequents_are_exact():
    model = model_from_fis(_grid(("gaussmf", "trimf")))
    spec = spec_from_model(model, SpecOptions(mu_bits=6))
    rep = fidelity(spec, model.anfis, output_ranges=model.output_ranges)
    assert "raise mu_bits (now 6) and prod_bits" in width_advice(spec, model.anfis, rep)


# ------------------------------------------------------------------------------ register map and bus script
def test_the_class_register_only_for_a_classifier():
    kw = dict(n_inputs=2, n_mfs=3, input_bits=8, arch_id=0, arch_ids={"paper": 0}, latency_cycles=40, version="0.1.0")
    assert not default_regmap(n_cores=1, class_bits=1, **kw).has("CLASS")
    two = default_regmap(n_cores=2, class_bits=2, **kw)
    assert two.has("CLASS") and two["CLASS"].offset == 0x1C
    one_spec = spec_from_model(model_from_fis(_grid(("smf", "zmf"))))
    script = axi_script(one_spec, make_vectors(one_spec, 3).codes)
    assert "R 28 00000000 00000000 2\n" in script  # 0x1C: SLVERR as any unmapped address
    assert not default_regmap(n_cores=2, class_bits=2, classifier=False, **kw).has("CLASS")
    two_spec = spec_from_model(model_from_fis(_grid(("smf", "zmf"), n_out=2), classifier=True))
    assert two_spec.is_classifier and not two_spec.regressor
    assert "R 28 00000000 FFFFFFFF 0\n" in axi_script(two_spec, make_vectors(two_spec, 3).codes)
    # two outputs of one FIS: a regressor unless declared (issue 11), 0x1C answers SLVERR as for one
    reg_spec = spec_from_model(model_from_fis(_grid(("smf", "zmf"), n_out=2)))
    assert reg_spec.regressor and not reg_spec.is_classifier and not reg_spec.regmap.has("CLASS")
    assert "R 28 00000000 00000000 2\n" in axi_script(reg_spec, make_vectors(reg_spec, 3).codes)
    assert [r.name for r in reg_spec.regmap] == [r.name for r in two_spec.regmap if r.name != "CLASS"]


def test_a_regressor_of_several_outputs_in_the_model_and_the_spec():
    fis = _grid(("smf", "zmf"), n_out=2)
    doc = model_document(fis)
    assert doc["anfis"]["classifier"] is False and not model_from_dict(doc).is_classifier
    declared = model_document(fis, classifier=True)
    assert "classifier" not in declared["anfis"] and model_from_dict(declared).is_classifier  # absent: K >= 2
    # two files of one output each: a classifier (what fis export writes), unless told
    one = _grid(("smf", "zmf"))
    assert "classifier" not in model_document([one, one])["anfis"]
    assert model_document([one, one], classifier=False)["anfis"]["classifier"] is False
    with pytest.raises(FisError, match="a classifier needs two or more outputs"):
        model_document(one, classifier=True)
    assert "classifier" not in model_document(one, classifier=False)["anfis"]  # one network: the default
    for bad, msg in ((1, "expected true or false"), ("no", "expected true or false")):
        with pytest.raises(ModelFileError, match=f"field 'anfis.classifier': {msg}"):
            model_from_dict({**doc, "anfis": {**doc["anfis"], "classifier": bad}})
    single = model_document(one)
    with pytest.raises(ModelFileError, match="'anfis.classifier': true needs two or more networks"):
        model_from_dict({**single, "anfis": {**single["anfis"], "classifier": True}})
    # the spec: the field in the JSON (and the hash) only when true, read back, checked against the map
    reg = spec_from_model(model_from_dict(doc))
    cls = spec_from_model(model_from_dict(declared))
    assert json.loads(reg.to_json())["regressor"] is True and "regressor" not in json.loads(cls.to_json())
    assert DesignSpec.from_dict(json.loads(reg.to_json())) == reg
    with pytest.raises(SpecError, match="lacks the CLASS register of a classifier"):
        dataclasses.replace(reg, regressor=False, spec_hash="")
    with pytest.raises(SpecError, match="has the CLASS register of a regressor"):
        dataclasses.replace(cls, regressor=True, spec_hash="")
    with pytest.raises(SpecError, match="one core is always a regressor"):
        dataclasses.replace(spec_from_model(model_from_fis(one)), regressor=True, spec_hash="")
    # the fidelity figure: no class target for a regressor's outputs
    rep = fidelity(reg, model_from_dict(doc).anfis, output_ranges=model_from_dict(doc).output_ranges)
    assert rep.regressor and not rep.is_classifier and rep.to_dict()["regressor"] is True
    assert replace(rep, class_agreement_vs_float=0.0).meets()
    assert "a regressor's outputs: no class" in rep.summary() and "several outputs: a regressor" in rep.targets_text()
    assert not replace(rep, regressor=False, class_agreement_vs_float=0.0).meets()


# ------------------------------------------------------------------------------ plots
def test_mf_plot_of_a_model_of_any_type(tmp_path):
    from dsgen.plots.training import _span, plot_membership_functions

    net = _mfs_network()
    assert _span(net, 0) == (0.0, 1.0)
    out = tmp_path / "mfs.png"
    plot_membership_functions([net], [copy.copy(net)], ["p", "q"], out)
    assert out.stat().st_size > 1000 and out.read_bytes()[:4] == b"\x89PNG"
    bell = trained_like_cores(n_inputs=2, n_cores=1)[0]
    assert _span(bell, 1) == (float(bell.e[1].min()), float(bell.e[1].max()))


def test_readme_row_and_extending_doc_mention_the_registry():
    root = Path(__file__).resolve().parents[2]
    assert "`dsgen fis import" in (root / "README.md").read_text()
    ext = (root / "docs" / "extending.md").read_text()
    assert "dsgen/fis/mf.py" in ext and "roles" in ext


def test_cli_import_of_several_outputs_a_regressor_unless_declared_and_its_export_round_trip(tmp_path):
    """``tests/data/multi_output.fis`` (3 outputs): a regressor by default (``anfis.classifier: false``),
    a classifier with ``--classifier``; the regressor's export is one FIS of 3 outputs that imports
    back to the same design (the spec's ``regressor`` included)."""
    src = Path(__file__).resolve().parents[1] / "data" / "multi_output.fis"
    run = CliRunner()
    res = run.invoke(cli, ["fis", "import", str(src), "--out", str(tmp_path / "r.json")])
    assert res.exit_code == 0 and "(3 networks, kind generic); several outputs: a regressor" in res.output
    res = run.invoke(cli, ["fis", "import", str(src), "--classifier", "--out", str(tmp_path / "c.json")])
    assert res.exit_code == 0 and "a classifier: CLASS register" in res.output
    assert spec_from_model(load_model(tmp_path / "c.json")).regmap.has("CLASS")
    res = run.invoke(cli, ["fis", "export", str(tmp_path / "r.json"), "--out", str(tmp_path / "fis")])
    assert res.exit_code == 0, res.output
    assert [p.name for p in (tmp_path / "fis").iterdir()] == ["r.fis"] and "3 output(s)" in res.output
    res = run.invoke(cli, ["fis", "import", str(tmp_path / "fis" / "r.fis"), "--out", str(tmp_path / "again.json")])
    assert res.exit_code == 0, res.output
    first, again = (spec_from_model(load_model(tmp_path / f)) for f in ("r.json", "again.json"))
    assert first.regressor and again.hashed_dict() | {"model_sha256": ""} == first.hashed_dict() | {"model_sha256": ""}
    single = tmp_path / "one.fis"
    single.write_text(fis_text(_grid(("smf", "zmf"))))
    res = run.invoke(cli, ["fis", "import", str(single), "--classifier", "--out", str(tmp_path / "x.json")])
    assert res.exit_code != 0 and "a classifier needs two or more outputs" in res.output
    assert "Traceback" not in res.output and not (tmp_path / "x.json").exists()
