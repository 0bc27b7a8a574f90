"""OR rules (docs/rules.md, docs/datapath.md): MATLAB's connective 2 with ``OrMethod`` max and
probor, mixed with AND rules (prod or min) in one rule list, with NOT and unused inputs (which an
OR rule skips), from the FIS through model.json, the design spec and the bit-accurate reference,
against the float FIS evaluation (MATLAB evalfis semantics); the serial lane program's prefixes
and the refusals."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.archs import serial
from dsgen.cli import cli
from dsgen.errors import ModelFileError, SpecError
from dsgen.fis.convert import fis_from_model, model_document
from dsgen.fis.evaluate import evalfis
from dsgen.fis.model import AndMethod, FisModel, OrMethod
from dsgen.fis.writer import fis_text
from dsgen.model_file import model_from_dict
from dsgen.quantized import range_analysis as ra
from dsgen.quantized.build import spec_from_model
from dsgen.quantized.design import ZERO_TABLE, DesignSpec, check_or_rules, or_top, stage_op
from dsgen.quantized.fixed import FixFormat
from dsgen.quantized.options import SpecOptions
from dsgen.reference import accelerator, y_to_float
from tests.unit.test_rule_lists import MF, _all_codes, _fis, _physical

#: Two inputs, 3 + 2 MFs: OR rules with an unused input (on either input) and NOT, AND rules,
#: a trapezoid plateau at 1 (probor saturates there).
_OR2 = _fis(
    "or2",
    [
        (
            (0.0, 10.0),
            [MF("a", "gaussmf", (2.0, 1.0)), MF("b", "gbellmf", (2.5, 2.0, 5.0)), MF("c", "trimf", (5.0, 9.0, 12.0))],
        ),
        ((-1.0, 1.0), [MF("lo", "gaussmf", (0.5, -0.6)), MF("hi", "trapmf", (0.0, 0.5, 0.8, 1.0))]),
    ],
    [(1, 1), (2, 0), (3, -2), (-1, 2), (0, 1), (2, 2)],
    [-1.5, 0.4, 2.2, -0.7, 1.1, 0.3],
    (-2.5, 2.5),
)
OR2_CONNECTIVES = (2, 2, 1, 2, 2, 1)

#: Three inputs: rules that share their first tables but not their op (the prefix sharing of
#: paper and serial must tell them apart), OR rules with unused inputs in the middle and first.
_OR3 = _fis(
    "or3",
    [
        ((0.0, 1.0), [MF("l", "gaussmf", (0.25, 0.1)), MF("r", "gaussmf", (0.3, 0.9))]),
        ((0.0, 1.0), [MF("l", "trimf", (-0.5, 0.0, 0.7)), MF("r", "trimf", (0.3, 1.0, 1.5))]),
        ((0.0, 2.0), [MF("s", "gbellmf", (0.6, 2.0, 0.2)), MF("m", "gaussmf", (0.5, 1.0)), MF("b", "zmf", (1.0, 2.0))]),
    ],
    [(1, 1, 1), (1, 1, 2), (1, 2, -3), (2, 0, 2), (2, 1, 3), (0, 2, 1), (-1, 1, 0)],
    [0.8, -0.4, 1.6, -1.2, 0.5, 2.0, -0.9],
    (-2.0, 2.5),
)
OR3_CONNECTIVES = (1, 2, 2, 2, 1, 2, 1)


def or_model(name: str, or_method: str, and_method: str = "prod") -> FisModel:
    """``or2`` or ``or3`` with their OR rules, *or_method* and *and_method*."""
    fis, conn = {"or2": (_OR2, OR2_CONNECTIVES), "or3": (_OR3, OR3_CONNECTIVES)}[name]
    return dataclasses.replace(
        fis,
        name=f"{name}_{or_method}_{and_method}",
        rules=tuple(dataclasses.replace(r, connective=c) for r, c in zip(fis.rules, conn)),  # type: ignore[arg-type]
        or_method=OrMethod(or_method),
        and_method=AndMethod(and_method),
    )


COMBOS = [("max", "prod"), ("probor", "prod"), ("max", "min"), ("probor", "min")]


def _codes(spec: DesignSpec) -> np.ndarray:
    if spec.n_inputs == 2:
        return _all_codes(spec)
    rng = np.random.default_rng(5)
    corners = np.array(np.meshgrid(*[[0, spec.code_max]] * spec.n_inputs)).reshape(spec.n_inputs, -1).T
    return np.vstack([corners, rng.integers(0, spec.code_max + 1, (40000, spec.n_inputs))])


@pytest.mark.parametrize("name", ["or2", "or3"])
@pytest.mark.parametrize("or_method, and_method", COMBOS)
def test_or_rules_against_the_float_fis(name, or_method, and_method):
    fis = or_model(name, or_method, and_method)
    doc = model_document(fis)
    assert doc["anfis"]["rule_connectives"] == list({"or2": OR2_CONNECTIVES, "or3": OR3_CONNECTIVES}[name])
    assert doc["anfis"]["or_method"] == or_method
    model = model_from_dict(doc)
    spec = spec_from_model(model)
    codes = _codes(spec)
    x = _physical(model, spec, codes)
    y_float = evalfis(fis, x)[:, 0]
    # the model's float network is MATLAB's (an OR rule skips an unused input: not a factor 1)
    unit = (x - model.norm_lo) / (model.norm_hi - model.norm_lo)
    p = model.anfis[0]
    fired = p.rule_weights(unit).sum(axis=1) > 0
    np.testing.assert_allclose(p.evaluate(unit)[fired], y_float[fired], rtol=1e-12, atol=1e-12)
    assert spec.rule_connectives == {"or2": OR2_CONNECTIVES, "or3": OR3_CONNECTIVES}[name]
    assert (spec.or_method, spec.and_method, spec.mu_normalize) == (or_method, and_method, "none")
    assert spec.w_fmt == spec.mu_fmt and set(spec.prod_shifts) == {spec.mu_fmt.frac_bits}
    # a max rule's unused input reads the ZERO table (all 0), an AND rule's the ONE table; a probor
    # rule reads the complement of each of its factors (NOT for an MF, the MF for a NOT, ONE)
    for r, row in enumerate(fis.rules):
        for i, j in enumerate(row.antecedent):
            name_ = spec.input_tables[i][spec.rule_tables[r][i]]
            if row.connective == 2 and or_method == "probor":
                assert name_ == -j
            elif j == 0:
                assert name_ == (ZERO_TABLE if row.connective == 2 else 0)
                assert not any(spec.mf_rom[0][i][spec.rule_tables[r][i]]) or row.connective == 1
    assert spec.rule_or_top == tuple(
        spec.mu_fmt.max_int if c == 2 and or_method == "probor" else 0 for c in spec.rule_connectives
    )
    trace = accelerator(spec, codes)
    err = np.abs(y_to_float(spec, trace.y[:, 0]) - y_float)
    assert err.max() <= 1e-3 * (fis.outputs[0].hi - fis.outputs[0].lo), err.max()
    # w is each rule's ops on its ROM words, recomputed here rule by rule
    mu = trace.cores[0].mu
    F = spec.mu_fmt.frac_bits
    for r, (row, op, top) in enumerate(zip(spec.rule_tables, spec.rule_ops, spec.rule_or_top)):
        w = mu[:, 0, row[0]].copy()
        for i in range(1, spec.n_inputs):
            t = mu[:, i, row[i]]
            w = {"prod": lambda a, b: (a * b) >> F, "min": np.minimum, "max": np.maximum,
                 "probor": lambda a, b: (a * b) >> F}[op](w, t)  # fmt: skip
        if op == "probor":
            w = top - w  # v probor(f) = v - v prod(1 - f)
        assert np.array_equal(trace.cores[0].w[:, r], w), r
    assert trace.cores[0].d.min() >= spec.d_min_bound > 0
    plan = ra.plan_ops(spec.mf_rom_array(), spec.mu_fmt, spec.rule_ops, np.asarray(spec.rule_tables), spec.rule_or_top)
    assert np.all(trace.cores[0].w.max(axis=0) <= np.asarray(plan.w_max))
    back = fis_from_model(model)[0]
    assert [r.connective for r in back.rules] == [r.connective for r in fis.rules]
    assert back.or_method == fis.or_method


#: Rule weights of ``or2`` for :func:`weighted_model` (on an OR and an AND rule each).
WEIGHTS = (0.6, 1.0, 0.35, 1.0, 0.8, 0.5)


def weighted_model(name: str, or_method: str, and_method: str) -> FisModel:
    """``or2`` with :data:`WEIGHTS` (on every table of a min or max rule, on input 0's table of a
    product or probor rule)."""
    fis = or_model(name, or_method, and_method)
    rules = tuple(dataclasses.replace(r, weight=v) for r, v in zip(fis.rules, WEIGHTS))
    return dataclasses.replace(fis, name=f"{fis.name}_weighted", rules=rules)


@pytest.mark.parametrize("or_method", ["max", "probor"])
@pytest.mark.parametrize("and_method", ["prod", "min"])
def test_rule_weights_fold_into_the_tables_their_op_needs(and_method, or_method):
    """max OR and min AND: the weight on every table of the rule; prod AND and probor OR (its
    complement product, w = V - p with V the weight): on input 0's table."""
    fis = weighted_model("or2", or_method, and_method)
    model = model_from_dict(model_document(fis))
    spec = spec_from_model(model)
    assert spec.table_weights
    for r, (row, op) in enumerate(zip(spec.rule_tables, spec.rule_ops)):
        vs = [spec.table_weights[i][t] for i, t in enumerate(row) if spec.input_tables[i][t] != ZERO_TABLE]
        assert vs == ([WEIGHTS[r]] * len(vs) if op in ("min", "max") else [WEIGHTS[r]] + [1.0] * (len(vs) - 1))
    codes = _all_codes(spec)
    y_float = evalfis(fis, _physical(model, spec, codes))[:, 0]
    err = np.abs(y_to_float(spec, accelerator(spec, codes).y[:, 0]) - y_float)
    assert err.max() <= 1e-3 * (fis.outputs[0].hi - fis.outputs[0].lo), err.max()


def test_probor_is_the_complement_of_a_product_and_every_op_is_monotone():
    F, top = 17, (1 << 17) - 1
    assert or_top(1.0, FixFormat(0, 0, 17)) == top and or_top(0.5, FixFormat(0, 0, 17)) == 1 << 16
    words = np.array([0, 1, 2, 1000, 65536, top - 1, top])
    for op in ("prod", "min", "max", "probor"):
        v = np.array([[int(stage_op(op, int(a), int(b), F)) for b in words] for a in words])
        assert np.all(np.diff(v, axis=0) >= 0) and np.all(np.diff(v, axis=1) >= 0), op
        assert v.max() <= top
    # w = V - p_n never leaves 0..V (p_n <= V: its tables' words are at most V, each stage a product)
    for name in ("or2", "or3"):
        spec = spec_from_model(model_from_dict(model_document(or_model(name, "probor"))))
        trace = accelerator(spec, _codes(spec))
        sel = np.asarray(spec.rule_or_top) > 0
        assert sel.any() and trace.cores[0].w[:, sel].min() >= 0
        assert np.all(trace.cores[0].w[:, sel] <= np.asarray(spec.rule_or_top)[sel])
        # the OR rules' w reach 1.0 (V) where a degree is 1 (the trapezoid's plateau), and 0 nowhere else
        assert (trace.cores[0].w[:, sel] == spec.mu_fmt.max_int).any() or name == "or3"


def test_the_plan_bounds_are_exact_on_small_tables():
    mu_fmt = FixFormat(0, 0, 4)
    table_max = np.array([[[15, 8], [12, 15]]])  # (K=1, n=2, m=2)
    tables = np.stack([table_max, table_max - 3], axis=3)  # the least words 3 below
    rules = np.array([[0, 0], [0, 1], [1, 1]])
    ops, tops = ("probor", "prod", "max"), (15, 0, 0)
    plan = ra.plan_ops(tables, mu_fmt, ops, rules, tops)
    # probor: 15 - (least 12 * 9 >> 4 = 6); prod: 15 * 15 >> 4; max(8, 15)
    assert plan.w_max == (15 - (12 * 9 >> 4), 15 * 15 >> 4, 15)
    assert plan.prod_fmts == (mu_fmt,) and plan.prod_shifts == (4,) and plan.w_fmt == mu_fmt
    # probor: 15 - (15 * 12 >> 4 = 11); prod: 12 * 12 >> 4; max(5, 12)
    assert ra.d_min_ops(tables, mu_fmt, ops, rules, tops) == (15 - 11) + (12 * 12 >> 4) + 12


def test_prefix_sharing_and_the_serial_program_tell_the_ops_apart():
    from dsgen.emit.ir import spec_prefix_representatives

    spec = spec_from_model(model_from_dict(model_document(or_model("or3", "max"))), SpecOptions(arch="serial"))
    R = spec.n_rules
    reps = spec_prefix_representatives(spec)
    assert spec.rule_tables[0][:2] == spec.rule_tables[1][:2] and spec.rule_ops[:2] == ("prod", "max")
    assert reps[R + 1] == 1  # the same p_1, p_2 tables, another op: its own register
    assert reps[0 * R + 1] == 0  # p_1 (a table word) is shared
    prog = serial.lane_program(3, spec.n_mfs, spec.input_bits, 1, spec.rule_tables, spec.rule_ops)
    assert len(prog) == serial.ops_per_core(3, spec.n_mfs, spec.rule_tables, spec.rule_ops)
    # rule 1 recomputes from level 1 (an OR level: op n + 1 = 4), after rule 0's MAC (op 3)
    assert [s.op for s in prog[:8]] == [0, 1, 2, 3, 4, 5, 3, 4]
    assert all(s.op != 3 or s.sel < R for s in prog)


def test_refusals_name_what_is_not_built(tmp_path):
    fis = or_model("or2", "max")
    model = model_from_dict(model_document(fis))
    assert spec_from_model(model, SpecOptions(arch="stream")).rule_connectives  # every built-in arch builds them
    with pytest.raises(
        SpecError, match="OR rules are built by the paper, stream and serial architectures, not .yet. by"
    ):
        check_or_rules("new_arch", "none")
    with pytest.raises(SpecError, match="OR rules need mu_normalize 'none'"):
        check_or_rules("paper", "fit")
    probor = or_model("or2", "probor")
    never = dataclasses.replace(probor, rules=(dataclasses.replace(probor.rules[0], weight=0.0),) + probor.rules[1:])
    path = tmp_path / "w.fis"
    path.write_text(fis_text(never))
    res = CliRunner().invoke(cli, ["fis", "import", str(path), "--out", str(tmp_path / "m.json")])
    assert res.exit_code == 2 and "rule 1: a probor OR rule of weight 0 (it never fires" in res.output
    assert not (tmp_path / "m.json").exists()
    doc = model_document(probor)
    doc["anfis"]["rule_weights"] = [0.0] + [1.0] * 5
    with pytest.raises(SpecError, match=r"rule 1: a probor OR rule of weight 0 \(V = 0\) never fires"):
        spec_from_model(model_from_dict(doc))
    # a spec whose weight is not on every table of a max (or min) rule is refused
    spec = spec_from_model(model_from_dict(model_document(weighted_model("or2", "max", "min"))))
    d = spec.to_dict()
    r = next(r for r, v in enumerate(WEIGHTS) if v != 1.0 and OR2_CONNECTIVES[r] == 2)
    t1 = spec.rule_tables[r][1]
    d["table_weights"][1][t1] = 0.99  # the rule's input-1 table: max(v a, u b) != v max(a, b)
    with pytest.raises(SpecError, match=r"rule \d: an OR rule \(max\) with a weight that is not on every table"):
        DesignSpec.from_dict({**d, "spec_hash": ""})
    for key, value, message in (
        ("rule_connectives", [2, 3, 1, 1, 1, 1], r"anfis.rule_connectives\[1\].*expected an integer in 1..2"),
        ("rule_connectives", [2, 1], "anfis.rule_connectives.*expected a list of 6 connectives"),
        ("or_method", "einstein_sum", "anfis.or_method.*expected one of max, probor"),
    ):
        bad = model_document(fis)
        bad["anfis"][key] = value
        with pytest.raises(ModelFileError, match=message):
            model_from_dict(bad)


def test_all_and_connectives_are_the_model_without_them():
    """A rule list whose connectives are all 1 is the AND model: same spec hash, no field."""
    fis = or_model("or2", "max")
    fis = dataclasses.replace(fis, rules=tuple(dataclasses.replace(r, connective=1) for r in fis.rules))
    doc = model_document(fis)
    assert "rule_connectives" not in doc["anfis"] and "or_method" not in doc["anfis"]
    doc["anfis"]["rule_connectives"] = [1] * 6
    doc["anfis"]["or_method"] = "max"
    a = spec_from_model(model_from_dict(doc))
    b = spec_from_model(model_from_dict(model_document(fis)))
    assert a.spec_hash == b.spec_hash and "rule_connectives" not in a.to_dict() and "or_method" not in a.to_dict()
    spec = spec_from_model(model_from_dict(model_document(or_model("or2", "max"))))
    assert DesignSpec.from_dict(spec.to_dict()).spec_hash == spec.spec_hash and spec.to_dict()["or_method"] == "max"


@pytest.mark.parametrize("name, or_method, and_method", [("or2", "max", "min"), ("or3", "probor", "prod")])
def test_export_and_import_again_is_the_same_design(name, or_method, and_method, tmp_path):
    """``fis export`` writes the connectives and the OR method back; importing the file gives the
    same quantized design (whatever the recorded model SHA-256)."""
    from dsgen.fis.convert import model_from_fis
    from dsgen.fis.reader import read_fis

    fis = weighted_model(name, or_method, and_method) if name == "or2" else or_model(name, or_method, and_method)
    model = model_from_dict(model_document(fis))
    path = tmp_path / "back.fis"
    path.write_text(fis_text(fis_from_model(model)[0]))
    back = read_fis(path)
    assert [r.connective for r in back.rules] == [r.connective for r in fis.rules]
    assert back.or_method.value == or_method and back.and_method.value == and_method
    a = spec_from_model(model).hashed_dict()
    b = spec_from_model(model_from_fis(back)).hashed_dict()
    assert {k: v for k, v in a.items() if k != "model_sha256"} == {k: v for k, v in b.items() if k != "model_sha256"}


def test_the_verification_names_an_or_rule_whose_w_differs():
    """A simulation whose OR rule is one LSB off (a probor without its saturation, say) fails at
    stage w of that rule, before N, D and y (the per-stage compare of ``dsgen verify``)."""
    from dsgen.verify import compare as cmp
    from dsgen.verify.vectors import make_vectors
    from tests.unit.test_vectors import results_text

    spec = spec_from_model(model_from_dict(model_document(or_model("or2", "probor"))))
    vs = make_vectors(spec, 50, seed=2)
    sim = cmp.parse_results(spec, results_text(spec, vs.expected))
    assert cmp.compare(spec, vs.codes, vs.expected, sim).mismatches == 0
    r = OR2_CONNECTIVES.index(2, 1)  # an OR rule
    v = int(np.argmax(vs.expected.cores[0].w[:, r] > 0))
    sim.w[v, 0, r] += 1
    sim.y[v, 0] += 1
    first = cmp.compare(spec, vs.codes, vs.expected, sim).first
    assert (first.vector, first.stage, first.core) == (v, "w", 0) and str(r) in first.where
