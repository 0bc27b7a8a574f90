"""First-order (MATLAB ``linear``) consequents (docs/datapath.md, first-order consequents): the model
file's physical coefficients, the spec fields ``lin_rom`` and ``f_fmt`` and the bit-accurate
reference against the float FIS evaluation (MATLAB ``evalfis``) on every code."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from dsgen.errors import SpecError
from dsgen.fis.convert import fis_from_model, model_document
from dsgen.fis.evaluate import evalfis
from dsgen.fis.model import FisModel, MembershipFunction, Variable
from dsgen.fis.reader import read_fis
from dsgen.model_file import model_from_dict
from dsgen.quantized.build import spec_from_model
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.options import SpecOptions
from dsgen.quantized.range_analysis import linear_range
from dsgen.reference import GridEvaluator, accelerator, consequents, y_to_float
from tests.unit.test_fis_examples import EXAMPLES
from tests.unit.test_rule_lists import GRID_3X3, MODELS, _all_codes, _physical, wtsum


def linear(fis: FisModel, seed: int = 0) -> FisModel:
    """*fis* with ``linear`` output MFs ``[p1 .. pn q]``: the constant ``q`` kept, slopes of a few
    output ranges across each input's range (so ``p x`` and ``q`` are of the same size)."""
    rng = np.random.default_rng(seed)
    out = fis.outputs[0]
    span = out.hi - out.lo
    spans = np.array([v.hi - v.lo for v in fis.inputs])
    mfs = tuple(
        MembershipFunction(
            mf.name, "linear", (*(float(v) for v in rng.uniform(-1.5, 1.5, fis.n_inputs) * span / spans), mf.params[0])
        )
        for mf in out.mfs
    )
    return dataclasses.replace(fis, outputs=(dataclasses.replace(out, mfs=mfs),))


#: rule lists, NOT, weights, one input, a grid; and a grid on inputs far from 0 (q' = q + p lo large)
LINEAR = {name: linear(fis, k) for k, (name, fis) in enumerate({**MODELS, "grid": GRID_3X3}.items())}
LINEAR["offset"] = linear(
    dataclasses.replace(
        GRID_3X3,
        name="offset",
        inputs=tuple(
            dataclasses.replace(
                v,
                range=(100.0 + v.lo * 200.0, 100.0 + v.hi * 200.0),
                mfs=tuple(
                    dataclasses.replace(mf, params=(mf.params[0] * 200.0, 100.0 + mf.params[1] * 200.0)) for mf in v.mfs
                ),
            )
            for v in GRID_3X3.inputs
        ),
    ),
    7,
)


@pytest.fixture(scope="module")
def built() -> dict[str, tuple[FisModel, object, DesignSpec]]:
    out = {}
    for name, fis in LINEAR.items():
        model = model_from_dict(model_document(fis))
        out[name] = (fis, model, spec_from_model(model))
    return out


def _max_error(fis: FisModel, model, spec: DesignSpec) -> tuple[float, float]:
    """max |y_fixed - y_evalfis| over every code, and the output range."""
    codes = _all_codes(spec)
    trace = accelerator(spec, codes)  # checks every stage's format, f included
    err = np.abs(y_to_float(spec, trace.y[:, 0]) - evalfis(fis, _physical(model, spec, codes))[:, 0])
    return float(err.max()), fis.outputs[0].hi - fis.outputs[0].lo


@pytest.mark.parametrize("name", list(LINEAR))
def test_reference_against_the_float_fis_on_every_code(built, name):
    fis, model, spec = built[name]
    assert spec.is_linear and spec.f_fmt is not None
    err, span = _max_error(fis, model, spec)
    assert err <= 1e-4 * span, err


def test_wtsum_with_linear_consequents_on_every_code():
    fis = linear(wtsum("weighted"), 3)
    model = model_from_dict(model_document(fis))
    spec = spec_from_model(model)
    assert spec.defuzz == "wtsum" and spec.is_linear
    err, span = _max_error(fis, model, spec)
    assert err <= 1e-4 * span, err


def test_the_float_network_is_evalfis_and_the_model_file_holds_physical_units(built):
    fis, model, _ = built["offset"]
    cl = model_document(fis)["anfis"]["clusters"][0]
    rows = [mf.params for mf in fis.outputs[0].mfs]  # grid rules in order, one MF each
    assert cl["p"] == [list(r[:-1]) for r in rows] and cl["c"] == [r[-1] for r in rows]  # as read
    x = np.random.default_rng(4).uniform(0.0, 1.0, (300, 2))
    phys = model.norm_lo + x * (model.norm_hi - model.norm_lo)
    np.testing.assert_allclose(model.anfis[0].evaluate(x), evalfis(fis, phys)[:, 0], rtol=1e-12, atol=1e-12)


def test_the_coefficient_words_and_f(built):
    """f_r = c_r + sum_i lin_ri * code_i is exact; f_fmt holds its exact corner extremes; a
    product alone can leave f_fmt (the VHDL's partial sums are wider: lin_acc_width_c)."""
    _, _, spec = built["offset"]
    c, lin = spec.c_rom_array()[0], spec.lin_rom_array()[0]
    codes = _all_codes(spec)
    f = consequents(spec, 0, codes)
    np.testing.assert_array_equal(f[:, 3], c[3] + codes @ lin[3])
    lo, hi = linear_range(c.astype(object), lin.astype(object), spec.code_max)
    assert f.min(axis=0).tolist() == list(lo) and f.max(axis=0).tolist() == list(hi)
    assert spec.f_fmt.fits(f) and spec.f_fmt.frac_bits == spec.c_fmt.frac_bits
    assert spec.div_shift == spec.y_fmt.frac_bits - spec.f_fmt.frac_bits
    assert spec.n_fmt.width == spec.w_fmt.width + spec.f_fmt.width + (spec.n_rules - 1).bit_length()


def test_the_spec_fields_are_left_out_at_zero_order_and_checked(built):
    _, _, spec = built["ragged_not"]
    d = spec.to_dict()
    assert len(d["lin_rom"][0]) == spec.n_rules and d["f_fmt"]["signed"] == 1
    assert DesignSpec.from_dict(json.loads(spec.to_json())) == spec
    zero = spec_from_model(model_from_dict(model_document(MODELS["ragged_not"])))
    assert not zero.is_linear and "lin_rom" not in zero.to_dict() and "f_fmt" not in zero.to_dict()
    bad = json.loads(spec.to_json())
    bad["lin_rom"][0][0][0] += 1
    with pytest.raises(SpecError, match="spec_hash does not match"):
        DesignSpec.from_dict(bad)
    del bad["f_fmt"]
    with pytest.raises(SpecError, match="signed f_fmt"):
        DesignSpec.from_dict(bad)


def test_stream_and_serial_build_linear_consequents(built):
    _, model, spec = built["grid"]
    for arch in ("stream", "serial"):
        other = spec_from_model(model, SpecOptions(arch=arch))
        assert other.lin_rom == spec.lin_rom and other.f_fmt == spec.f_fmt


def test_the_grid_evaluator_takes_linear_consequents(built):
    _, _, spec = built["grid"]
    grid = GridEvaluator(spec)
    (prefix,) = list(grid.prefixes())
    blk = grid.block(prefix)
    trace = accelerator(spec, grid.codes(prefix))
    np.testing.assert_array_equal(blk.n[0], trace.cores[0].n)
    np.testing.assert_array_equal(blk.y[0], trace.y[:, 0])


@pytest.mark.parametrize("name", ["ragged_not", "weighted", "offset"])
def test_export_import_gives_the_same_design(built, name):
    fis, model, spec = built[name]
    back = fis_from_model(model)[0]
    assert [mf.params for mf in back.outputs[0].mfs] == [mf.params for mf in fis.outputs[0].mfs]  # as read
    again = spec_from_model(model_from_dict(model_document(back)))
    strip = {"model_sha256", "spec_hash", "regmap"}
    assert {k: v for k, v in again.to_dict().items() if k not in strip} == {
        k: v for k, v in spec.to_dict().items() if k not in strip
    }


def test_a_constant_output_beside_a_linear_one_is_first_order_with_zero_slopes():
    fis = LINEAR["genfis2"]
    out = fis.outputs[0]
    mixed = (out.mfs[0], MembershipFunction("k", "constant", (0.5,)), out.mfs[2])
    fis = dataclasses.replace(fis, outputs=(dataclasses.replace(out, mfs=mixed),))
    cl = model_document(fis)["anfis"]["clusters"][0]
    assert cl["p"][1] == [0.0, 0.0] and cl["c"][1] == 0.5
    model = model_from_dict(model_document(fis))
    err, span = _max_error(fis, model, spec_from_model(model))
    assert err <= 1e-4 * span


def test_the_gauss_linear_example_imports_and_exports_as_read():
    fis = read_fis(EXAMPLES / "gauss_linear.fis")
    model = model_from_dict(model_document(fis))
    err, span = _max_error(fis, model, spec_from_model(model))
    assert err <= 1e-5 * span, err
    back = fis_from_model(model)[0]
    assert sorted(mf.params for mf in back.outputs[0].mfs) == sorted(mf.params for mf in fis.outputs[0].mfs)
    assert isinstance(back.outputs[0], Variable) and back.outputs[0].range == fis.outputs[0].range


def test_width_advice_names_the_coefficients_when_they_limit_the_precision(built):
    from dsgen.fidelity import fidelity, width_advice

    _, model, _ = built["offset"]
    spec = spec_from_model(model, SpecOptions(c_bits=3))
    rep = fidelity(spec, model.anfis)
    assert rep.per_core_max_abs_error[0] > 1e-3  # a 3-bit base format: far coarser than the default
    assert width_advice(spec, model.anfis, rep).startswith(
        f"raise c_bits (at most dsp_b_bits; the first-order coefficient words are {spec.c_fmt}, f {spec.f_fmt})"
    )


def test_the_c_model_holds_the_coefficients_and_integrity_checks_them(built, tmp_path):
    from dsgen.emit.c import emit_c
    from dsgen.verify.integrity import check_c_tables

    _, _, spec = built["weighted"]
    emit_c(spec, None, tmp_path)
    findings, compared = check_c_tables(spec, tmp_path)
    assert findings == [] and compared == spec.mf_rom_array().size + spec.c_rom_array().size + spec.lin_rom_array().size
    path = tmp_path / "host" / "accel_model.c"
    text = path.read_text()
    word = spec.lin_rom[0][0][0]
    at = text.index(f"{{ {word}LL, ", text.index("LinRom["))
    path.write_text(text[:at] + f"{{ {word + 1}LL, " + text[at + len(f"{{ {word}LL, ") :])
    findings, _ = check_c_tables(spec, tmp_path)
    assert [f.message for f in findings] == [
        f"table LinRom[0][0][0] ([core][rule][input]): expected {word}, the file holds {word + 1}"
    ]
