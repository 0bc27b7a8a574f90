"""Rule lists (docs/rules.md): scattered rules, unused inputs (0), NOT (negative index) and a
different number of MFs per input, from the FIS through model.json, the design spec and the
bit-accurate reference, against the float FIS evaluation (MATLAB evalfis semantics)."""

from __future__ import annotations

import copy
import dataclasses
import itertools

import numpy as np
import pytest

from dsgen.archs import serial
from dsgen.errors import ModelFileError, SpecError
from dsgen.fis.convert import fis_from_model, model_document
from dsgen.fis.evaluate import evalfis, firing_strengths
from dsgen.fis.model import AndMethod, DefuzzMethod, FisModel, MembershipFunction, Rule, Variable
from dsgen.model_file import model_from_dict
from dsgen.quantized.build import build_spec, spec_from_model
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.options import SpecOptions
from dsgen.reference import GridEvaluator, accelerator, anfis_core, y_to_float

MF = MembershipFunction


def _fis(
    name: str, inputs: list[tuple[tuple[float, float], list[MembershipFunction]]], rules, c, out_range, weights=None
):
    ins = tuple(Variable(f"x{i + 1}", rng, tuple(mfs)) for i, (rng, mfs) in enumerate(inputs))
    outs = (Variable("y", out_range, tuple(MF(f"c{r + 1}", "constant", (v,)) for r, v in enumerate(c))),)
    weights = weights or [1.0] * len(rules)
    return FisModel(
        name=name,
        inputs=ins,
        outputs=outs,
        rules=tuple(Rule(tuple(a), (r + 1,), w) for r, (a, w) in enumerate(zip(rules, weights))),
    )


MODELS = {
    # 3 + 2 MFs, every kind of factor: MFs, NOT on both inputs, an unused input on both
    "ragged_not": _fis(
        "ragged_not",
        [
            (
                (0.0, 10.0),
                [MF("a", "gaussmf", (2.0, 1.0)), MF("b", "gbellmf", (2.5, 2.0, 5.0)), MF("c", "gaussmf", (2.2, 9.0))],
            ),
            ((-1.0, 1.0), [MF("lo", "gaussmf", (0.5, -0.6)), MF("hi", "gbellmf", (0.6, 1.5, 0.7))]),
        ],
        [(1, 1), (2, 0), (3, -2), (-1, 2), (0, 1), (-3, -1)],
        [-1.5, 0.4, 2.2, -0.7, 1.1, 0.0],
        (-2.5, 2.5),
    ),
    # as MATLAB genfis2 writes one: an MF per cluster on each input, rule k uses MF k of each
    "genfis2": _fis(
        "genfis2",
        [
            ((0.0, 1.0), [MF(f"in1c{k}", "gaussmf", (0.3, ctr)) for k, ctr in enumerate((0.1, 0.5, 0.85))]),
            ((0.0, 4.0), [MF(f"in2c{k}", "gaussmf", (1.2, ctr)) for k, ctr in enumerate((3.1, 0.4, 2.0))]),
        ],
        [(1, 1), (2, 2), (3, 3)],
        [0.5, -1.25, 2.0],
        (-2.0, 2.0),
    ),
    # rule weights, two of them on rules that share their MF of input 0 (a weighted copy of it)
    "weighted": _fis(
        "weighted",
        [
            ((0.0, 1.0), [MF(f"a{k}", "gaussmf", (0.35, ctr)) for k, ctr in enumerate((0.0, 0.5, 1.0))]),
            ((0.0, 1.0), [MF("lo", "gbellmf", (0.4, 2.0, 0.0)), MF("hi", "gbellmf", (0.4, 2.0, 1.0))]),
        ],
        [(1, 1), (1, 2), (2, 1), (3, -1), (2, 0)],
        [1.5, -0.5, 0.75, -1.25, 0.2],
        (-2.0, 2.0),
        weights=[1.0, 0.5, 0.3, 1.0, 0.8],
    ),
    # triangles with gaps and an output range off 0: where no rule fires (D = 0) MATLAB and the
    # hardware answer the range's midpoint, 1.5
    "gaps": _fis(
        "gaps",
        [
            (
                (0.0, 10.0),
                [
                    MF("a", "trimf", (0.0, 0.0, 3.0)),
                    MF("b", "trimf", (2.0, 4.0, 5.0)),
                    MF("c", "trimf", (6.0, 8.0, 10.0)),
                ],
            ),
            ((0.0, 1.0), [MF("lo", "trapmf", (0.0, 0.0, 0.3, 0.6)), MF("hi", "trimf", (0.4, 1.0, 1.0))]),
        ],
        [(1, 1), (2, 2), (3, 0), (-1, 2)],
        [0.5, 2.5, 1.0, 2.75],
        (0.0, 3.0),
    ),
    # one input: NOT and MFs (the n = 1 datapath)
    "one_input": _fis(
        "one_input",
        [
            (
                (0.0, 1.0),
                [MF("l", "gaussmf", (0.3, 0.0)), MF("m", "gaussmf", (0.25, 0.5)), MF("r", "gaussmf", (0.3, 1.0))],
            )
        ],
        [(1,), (-2,), (3,)],
        [1.0, -0.5, 0.25],
        (-1.0, 1.0),
    ),
}


#: A 3 x 3 grid of Gaussians written as a FIS (every combination once, last input fastest).
GRID_3X3 = _fis(
    "g",
    [((0.0, 1.0), [MF(f"a{j}", "gaussmf", (0.3, j / 2)) for j in range(3)])] * 2,
    [(1 + r // 3, 1 + r % 3) for r in range(9)],
    [0.1 * r for r in range(9)],
    (-1.0, 1.0),
)


@pytest.fixture(scope="module")
def built() -> dict[str, tuple[FisModel, object, DesignSpec]]:
    out = {}
    for name, fis in MODELS.items():
        model = model_from_dict(model_document(fis))
        out[name] = (fis, model, spec_from_model(model))
    return out


def _all_codes(spec: DesignSpec) -> np.ndarray:
    return np.array(list(itertools.product(range(spec.code_max + 1), repeat=spec.n_inputs)), dtype=np.int64)


def _physical(model, spec: DesignSpec, codes: np.ndarray) -> np.ndarray:
    return model.norm_lo + codes / float(spec.code_max) * (model.norm_hi - model.norm_lo)


def test_the_model_file_holds_the_rule_list_as_written():
    doc = model_document(MODELS["ragged_not"])
    assert doc["anfis"]["n_mfs"] == [3, 2]
    assert doc["anfis"]["rules"] == [[1, 1], [2, 0], [3, -2], [-1, 2], [0, 1], [-3, -1]]
    assert len(doc["anfis"]["clusters"][0]["c"]) == 6
    model = model_from_dict(doc)
    back = fis_from_model(model)[0]  # export keeps the rules as written
    assert [r.antecedent for r in back.rules] == [r.antecedent for r in MODELS["ragged_not"].rules]


@pytest.mark.parametrize("name", list(MODELS))
def test_the_float_model_is_matlab_evalfis(built, name):
    fis, model, spec = built[name]
    x = np.random.default_rng(1).uniform(0.0, 1.0, (200, fis.n_inputs))
    phys = model.norm_lo + x * (model.norm_hi - model.norm_lo)
    fired = firing_strengths(fis, phys).sum(axis=1) > 0  # elsewhere the network is 0, MATLAB the range's midpoint
    assert fired.mean() > 0.5
    y = model.anfis[0].evaluate(x)
    np.testing.assert_allclose(y[fired], evalfis(fis, phys)[fired, 0], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(model.anfis[0].rule_weights(x), firing_strengths(fis, phys), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("name", list(MODELS))
def test_reference_against_the_float_fis_on_every_code(built, name):
    """y and every rule's normalized firing strength w_r / D, fixed point against evalfis."""
    fis, model, spec = built[name]
    codes = _all_codes(spec)
    trace = accelerator(spec, codes)
    phys = _physical(model, spec, codes)
    span = fis.outputs[0].hi - fis.outputs[0].lo
    err = np.abs(y_to_float(spec, trace.y[:, 0]) - evalfis(fis, phys)[:, 0])
    assert err.max() <= 1e-3 * span, err.max()
    core = trace.cores[0]
    f = firing_strengths(fis, phys)
    fired = f.sum(axis=1) > 0
    assert np.array_equal(~fired, trace.dz[:, 0]) and (name == "gaps") == bool(trace.dz.any())
    w_rel = core.w[fired] / core.d[fired, None]
    np.testing.assert_allclose(w_rel, f[fired] / f[fired].sum(axis=1, keepdims=True), atol=1e-4)


def test_no_rule_fires_gives_the_midpoint_of_the_output_range(built):
    fis, _, spec = built["gaps"]
    assert spec.y_dz == (int(1.5 * 2**spec.y_fmt.frac_bits),) and spec.to_dict()["y_dz"] == list(spec.y_dz)
    trace = accelerator(spec, np.array([[140, 0], [150, 20]]))  # x1 in (5, 6), between triangles b and c; x2 < 0.4
    assert trace.dz.all() and np.all(trace.y == spec.y_dz[0])
    assert all(spec_from_model(built[n][1]).y_dz == () for n in ("ragged_not", "genfis2"))  # centred ranges


def test_the_spec_names_the_tables_of_each_input(built):
    _, _, spec = built["ragged_not"]
    assert spec.input_tables == ((1, 2, 3, -1, -3, 0), (1, 2, -1, -2, 0))
    assert spec.n_mfs == 6 and spec.n_rules == 6
    assert [len(t) for t in spec.mf_rom[0]] == [6, 5]
    assert spec.mf_rom_array().shape == (1, 2, 6, 256) and not spec.mf_rom_array()[0, 1, 5].any()  # padding
    table = {t: k for k, t in enumerate(spec.input_tables[0])}
    assert spec.rule_mf[3] == (table[-1], spec.input_tables[1].index(2))
    d = spec.to_dict()
    assert d["input_tables"] and d["rule_tables"]
    again = DesignSpec.from_dict(d)
    assert again == spec and again.spec_hash == spec.spec_hash


def test_a_grid_written_as_a_rule_list_is_the_grid():
    """``anfis.rules`` in grid order gives the grid's spec, so no field joins the hash."""
    fis = GRID_3X3
    doc = model_document(fis)
    assert "rules" not in doc["anfis"]
    listed = copy.deepcopy(doc)
    listed["anfis"]["rules"] = [[1 + r // 3, 1 + r % 3] for r in range(9)]
    a, b = (model_from_dict(x) for x in (doc, listed))
    sa, sb = (build_spec(m.anfis, m.norm_lo, m.norm_hi) for m in (a, b))
    assert sb.is_grid and "input_tables" not in sb.to_dict() and sa.spec_hash == sb.spec_hash


def test_a_rule_weight_is_folded_into_a_table_of_input_0(built):
    fis, model, spec = built["weighted"]
    assert model.data["anfis"]["rule_weights"] == [1.0, 0.5, 0.3, 1.0, 0.8]
    assert spec.input_tables[0] == (1, 1, 2, 2, 3) and spec.table_weights[0] == (1.0, 0.5, 0.8, 0.3, 1.0)
    assert spec.rule_mf[1][0] == 1 and spec.rule_mf[2][0] == 3  # rule 2 reads MF 1 x 0.5, rule 3 MF 2 x 0.3
    T = spec.mf_rom_array()[0, 0]
    assert np.all(np.abs(T[1] - 0.5 * T[0]) <= 1)  # the same normalization, scaled, rounded
    assert "table_weights" in spec.to_dict() and DesignSpec.from_dict(spec.to_dict()) == spec
    assert [r.weight for r in fis_from_model(model)[0].rules] == [1.0, 0.5, 0.3, 1.0, 0.8]  # exported as read


def test_the_grid_evaluator_takes_a_rule_list(built):
    _, _, spec = built["ragged_not"]
    ev = GridEvaluator(spec)
    codes = np.concatenate([ev.codes(p) for p in ev.prefixes()])
    blocks = [ev.block(p) for p in ev.prefixes()]
    ref = accelerator(spec, codes)
    assert np.array_equal(np.concatenate([b.y for b in blocks], axis=1).T, ref.y)
    assert np.array_equal(np.concatenate([b.d for b in blocks], axis=1)[0], ref.cores[0].d)


def test_every_architecture_builds_a_rule_list(built):
    _, model, _ = built["genfis2"]
    for arch in ("paper", "stream", "serial"):
        spec = spec_from_model(model, SpecOptions(arch=arch))
        assert spec.n_rules == 3 and spec.latency_cycles == spec.latency.total
        t = anfis_core(spec, 0, np.array([[0, 255], [128, 64]]))
        assert t.w.shape == (2, 3)
    prog = serial.lane_program(2, 3, 8, 1, rules=spec.rule_mf)
    macs = [s.sel for s in prog if s.op == 2]
    assert macs == [0, 1, 2]  # every rule once, in order
    assert len(prog) == serial.ops_per_core(2, 3, spec.rule_mf) == 3 * 3  # no shared prefix: n + 1 each


BAD_RULES = [
    ({"rules": [[1, 3]]}, "anfis.rules[0][1]': expected an integer in -2..2, got 3"),
    ({"rules": [[0, 0]]}, "anfis.rules[0]': expected a rule that uses at least one input"),
    ({"rules": [[1, 1], [1, 1]]}, "anfis.rules[1]': expected a rule different from every other; rules[0] is the same"),
    ({"rules": [[1]]}, "anfis.rules[0]': expected 2 MF indices"),
    ({"rules": []}, "anfis.rules': expected a list of 1 to 4096 rules"),
    ({"n_mfs": [3]}, "anfis.n_mfs': expected an integer or a list of 2 MF counts"),
]


@pytest.mark.parametrize("change, message", BAD_RULES, ids=[m for _, m in BAD_RULES])
def test_the_model_file_refuses_a_bad_rule_list(change, message):
    doc = model_document(MODELS["ragged_not"])
    doc["anfis"].update(change)
    with pytest.raises(ModelFileError) as info:
        model_from_dict(doc)
    assert message in str(info.value)


def test_the_model_file_refuses_bells_on_a_ragged_input():
    doc = model_document(MODELS["genfis2"])
    doc["anfis"]["n_mfs"] = [3, 3]
    model_from_dict(doc)  # a list of equal counts is fine
    bell = {"a": [[0.2] * 3] * 2, "b": [[2.0] * 3] * 2, "e": [[0.1, 0.5, 0.9]] * 2, "c": [0.0, 1.0, 2.0]}
    doc["anfis"]["n_mfs"] = [3, 2]
    doc["anfis"]["rules"] = [[1, 1], [2, 2], [3, 1]]
    doc["anfis"]["clusters"] = [bell]
    with pytest.raises(ModelFileError, match="a, b, e need the same MF count on every input"):
        model_from_dict(doc)


def test_a_ragged_grid_without_a_rule_list_is_every_combination():
    """``n_mfs`` [3, 2] and no ``rules``: the grid of 3 x 2 MFs (last input fastest), the same
    design as that grid written as a rule list; a spec of it belongs to its model."""
    fis = MODELS["ragged_not"]
    doc = model_document(fis)
    doc["anfis"].pop("rules")
    doc["anfis"]["clusters"][0]["c"] = [0.25 * r - 0.5 for r in range(6)]
    implicit = model_from_dict(doc)
    listed = copy.deepcopy(doc)
    listed["anfis"]["rules"] = [[1 + r // 2, 1 + r % 2] for r in range(6)]
    explicit = model_from_dict(listed, file_sha256="ab" * 32)
    a, b = (build_spec(m.anfis, m.norm_lo, m.norm_hi) for m in (implicit, explicit))
    assert a.input_tables == ((1, 2, 3), (1, 2)) and a.rule_mf == ((0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1))
    assert a.spec_hash == b.spec_hash and not a.is_grid
    from dsgen.quantized.resolve import check_spec_belongs

    check_spec_belongs(spec_from_model(explicit), explicit, spec_source="s", model_source="m")


def wtsum(name: str) -> FisModel:
    """Model *name* of :data:`MODELS` with ``DefuzzMethod = wtsum`` (``y = sum_r w_r z_r``)."""
    return dataclasses.replace(MODELS[name], defuzz_method=DefuzzMethod.WTSUM)


@pytest.mark.parametrize("name", ["gaps", "ragged_not", "weighted"])
def test_wtsum_against_the_float_fis_on_every_code(name):
    fis = wtsum(name)
    doc = model_document(fis)
    assert doc["anfis"]["defuzz"] == "wtsum"
    model = model_from_dict(doc)
    spec = spec_from_model(model)
    assert spec.defuzz == "wtsum" and spec.mu_normalize == "none" and spec.to_dict()["defuzz"] == "wtsum"
    codes = _all_codes(spec)
    trace = accelerator(spec, codes)
    err = np.abs(y_to_float(spec, trace.y[:, 0]) - evalfis(fis, _physical(model, spec, codes))[:, 0])
    assert err.max() <= 1e-3 * (fis.outputs[0].hi - fis.outputs[0].lo), err.max()
    fired = trace.cores[0].d > 0
    assert np.array_equal(trace.dz[:, 0], ~fired) and (name == "gaps") == bool((~fired).any())
    assert fis_from_model(model)[0].defuzz_method == DefuzzMethod.WTSUM


def test_wtsum_is_built_by_every_architecture():
    model = model_from_dict(model_document(wtsum("genfis2")))
    paper = spec_from_model(model)
    for arch in ("stream", "serial"):
        spec = spec_from_model(model, SpecOptions(arch=arch))
        assert spec.defuzz == "wtsum" and spec.d_one == paper.d_one and spec.y_fmt == paper.y_fmt


def and_min(name: str) -> FisModel:
    """Model *name* of :data:`MODELS` with ``AndMethod = min`` (``w_r = min_i f_ri``)."""
    return dataclasses.replace(MODELS[name], and_method=AndMethod.MIN, name=f"{name}_min")


@pytest.mark.parametrize("name", ["gaps", "ragged_not", "genfis2", "one_input"])
def test_min_and_against_the_float_fis_on_every_code(name):
    fis = and_min(name)
    model = model_from_dict(model_document(fis))
    spec = spec_from_model(model)
    assert spec.and_method == "min" and spec.to_dict()["and_method"] == "min" and spec.mu_normalize == "none"
    assert spec.w_fmt == spec.mu_fmt and not any(spec.prod_shifts)
    codes = _all_codes(spec)
    trace = accelerator(spec, codes)
    err = np.abs(y_to_float(spec, trace.y[:, 0]) - evalfis(fis, _physical(model, spec, codes))[:, 0])
    assert err.max() <= 1e-3 * (fis.outputs[0].hi - fis.outputs[0].lo), err.max()
    mu = trace.cores[0].mu
    idx = np.asarray(spec.rule_mf)
    w = np.min(np.stack([mu[:, i, idx[:, i]] for i in range(spec.n_inputs)]), axis=0)
    assert np.array_equal(trace.cores[0].w, w)  # the stage is the minimum of the ROM words
    assert trace.cores[0].d.min() >= spec.d_min_bound
    assert fis_from_model(model)[0].and_method == AndMethod.MIN


def test_min_and_on_a_grid_on_every_architecture():
    fis = GRID_3X3
    model = model_from_dict(model_document(dataclasses.replace(fis, and_method=AndMethod.MIN)))
    spec = spec_from_model(model)
    assert spec.is_grid and spec.and_method == "min"  # the grid's tables and rules, min stages
    ev = GridEvaluator(spec)
    codes = np.concatenate([ev.codes(p) for p in ev.prefixes()])
    assert np.array_equal(ev.block(()).y[0], accelerator(spec, codes).y[:, 0])
    for arch in ("stream", "serial"):
        other = spec_from_model(model, SpecOptions(arch=arch))
        assert other.and_method == "min" and other.prod_fmts == spec.prod_fmts and other.w_fmt == spec.w_fmt


@pytest.mark.parametrize("name", ["ragged_not", "weighted", "gaps"])
def test_export_import_gives_the_same_design(built, name):
    """``import(export(model))``: the rules, weights and tables come back; the specs differ only
    in the model file they record."""
    _, model, spec = built[name]
    again = spec_from_model(model_from_dict(model_document(fis_from_model(model))))
    strip = {"model_sha256", "spec_hash", "regmap"}
    assert {k: v for k, v in again.to_dict().items() if k not in strip} == {
        k: v for k, v in spec.to_dict().items() if k not in strip
    }


def test_too_many_tables_for_the_config_register():
    """8 MFs, their 8 NOTs and ONE are 17 tables on one input: CONFIG's n_mfs field holds 15."""
    mfs = [MF(f"m{j}", "gaussmf", (0.1, j / 7)) for j in range(8)]
    rules = [(j,) for j in range(1, 9)] + [(-j,) for j in range(1, 9)]
    fis = _fis(
        "wide", [((0.0, 1.0), mfs), ((0.0, 1.0), mfs[:2])], [r + (0,) for r in rules] + [(0, 1)], [0.0] * 17, (-1, 1)
    )
    with pytest.raises(SpecError, match="input 1 needs 17 tables .* n_mfs field holds at most 15"):
        spec_from_model(model_from_dict(model_document(fis)))
