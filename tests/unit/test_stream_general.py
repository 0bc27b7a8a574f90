"""The general Sugeno model on the ``stream`` architecture without a simulator (issue 11): min AND,
wtsum and first-order consequents in the spec, the latency (first order costs no cycle: ``f`` is
computed from delayed codes so that it is valid with ``w``), the package constants and the
emitted VHDL of the standard and deep pipelines (GHDL: ``tests/sim/test_stream_general_sim.py``)."""

from __future__ import annotations

import dataclasses

import pytest

from dsgen.archs import stream
from dsgen.emit.vhdl import render_design
from dsgen.errors import SpecError
from dsgen.fis.convert import model_document
from dsgen.fis.model import AndMethod, DefuzzMethod, FisModel
from dsgen.model_file import model_from_dict
from dsgen.quantized.build import spec_from_model
from dsgen.quantized.design import DesignSpec, check_and_method, check_defuzz, check_linear_arch
from dsgen.quantized.options import SpecOptions
from tests.unit.test_linear_consequents import linear
from tests.unit.test_or_rules import or_model
from tests.unit.test_rule_lists import MF, MODELS, _fis, and_min, wtsum

#: three inputs (2 + 3 + 2 MFs), NOT, don't-cares, first order with min AND and wtsum: the deep
#: pipeline reads the codes of f two cycles after entry (the n = 3 schedule)
THREE = linear(
    dataclasses.replace(
        _fis(
            "three",
            [
                ((0.0, 1.0), [MF("lo", "gaussmf", (0.3, 0.0)), MF("hi", "gaussmf", (0.3, 1.0))]),
                ((-2.0, 2.0), [MF(f"m{k}", "trimf", (c - 2.0, c, c + 2.0)) for k, c in enumerate((-2.0, 0.0, 2.0))]),
                ((0.0, 5.0), [MF("a", "gbellmf", (1.5, 2.0, 1.0)), MF("b", "gbellmf", (1.5, 2.0, 4.0))]),
            ],
            [(1, 1, 1), (2, 0, -1), (-1, 3, 2), (0, 2, 0), (2, 3, 2)],
            [0.5, -1.0, 0.75, 0.25, -0.4],
            (-3.0, 3.0),
        ),
        and_method=AndMethod.MIN,
        defuzz_method=DefuzzMethod.WTSUM,
    ),
    5,
)

#: first-order systems of 1, 2 and 3 inputs
LINEAR_SYSTEMS: dict[str, FisModel] = {
    "one_input": linear(MODELS["one_input"], 4),
    "weighted": linear(MODELS["weighted"], 2),
    "three": THREE,
}


def _spec(fis: FisModel, pipeline: str) -> DesignSpec:
    return spec_from_model(
        model_from_dict(model_document(fis)), SpecOptions(arch="stream", arch_params=stream.pipeline_params(pipeline))
    )


@pytest.mark.parametrize("pipeline", stream.PIPELINES)
@pytest.mark.parametrize("name", list(LINEAR_SYSTEMS))
def test_first_order_costs_no_latency(name, pipeline):
    """The stage latencies of a first-order stream design are those of the zero-order formula;
    f's codes are read so that its last register loads with the products' (f valid at t_prod)."""
    spec = _spec(LINEAR_SYSTEMS[name], pipeline)
    assert spec.is_linear
    p = spec.arch_params
    assert spec.latency == stream.latency(spec.n_inputs, spec.n_rules, spec.div_quotient_bits, p)
    sched = stream.schedule(spec)
    at = stream.lin_read_cycle(spec)
    n = spec.n_inputs
    if pipeline == "deep":
        assert stream.lin_levels(n, p) == {1: 1, 2: 2, 3: 2}[n]  # ceil(log2(n + 1)) fan-in-2 levels
        assert at + stream.DEEP_PRODUCT_REGS + stream.lin_levels(n, p) == sched.t_prod
        assert at == {1: 0, 2: 0, 3: 2}[n]
    else:
        assert stream.lin_levels(n, p) == 0 and at + 1 == sched.t_prod and at == {1: 1, 2: 1, 3: 2}[n]
    pkg = render_design(spec)["dsgen_pkg.vhd"]
    assert f"constant stream_lin_at_c : natural := {at};" in pkg
    assert f"constant stream_lin_levels_c : natural := {stream.lin_levels(n, p)};" in pkg


@pytest.mark.parametrize("pipeline", stream.PIPELINES)
def test_f_fits_before_the_products_for_any_input_count(pipeline):
    params = stream.ARCH.resolve_params(stream.pipeline_params(pipeline))
    for n in range(1, 12):
        lat = stream.latency(n, 7, 12, params)
        assert lat.mf_rom + lat.rule_product >= stream.lin_cycles(n, params), n


def test_the_deep_or_stages_register_the_product_before_the_op():
    """Deep pipeline, OR rules: the product a * b in the M register with its operands beside it,
    the op (max, probor, min, the product's shift) in the P register's cycle."""
    src = render_design(_spec(or_model("or3", "probor", "min"), "deep"))["stream_rule_product.vhd"]
    assert "function stage_m_f(is_or : integer; m, a, b : unsigned; shift : natural)" in src
    assert "b_r(s)(r) <= mu_word_f(mu, s, rule_mf_g(r * n_inputs_g + s));" in src
    assert "p_r(s)(r) <= resize(stage_m_f(rule_or_g(r), m_r(s)(r), a_r(s)(r), b_r(s)(r)" in src
    assert "stage_f(" not in src.replace("stage_m_f(", "")  # no op before M


@pytest.mark.parametrize("pipeline", stream.PIPELINES)
def test_the_stream_vhdl_of_min_wtsum_and_first_order(pipeline):
    zero = render_design(_spec(MODELS["gaps"], pipeline))
    files = {
        "min": render_design(_spec(and_min("gaps"), pipeline)),
        "wtsum": render_design(_spec(wtsum("gaps"), pipeline)),
        "linear": render_design(_spec(LINEAR_SYSTEMS["three"], pipeline)),
    }
    products = "stream_rule_product.vhd" if pipeline == "deep" else "rule_product.vhd"
    assert "minimum(" in files["min"][products] and "minimum(" not in zero[products]
    assert "d_div <= (others => '0') when unsigned(d_sum) = 0" in files["wtsum"]["stream_core.vhd"]
    assert "d => d_div" in files["wtsum"]["stream_core.vhd"]
    assert "d => d_div" not in zero["stream_core.vhd"] and "d => d_div" not in files["min"]["stream_core.vhd"]
    core = files["linear"]["stream_core.vhd"]
    assert "f_o      : out std_logic_vector(n_rules_c * f_width_c - 1 downto 0)" in core
    assert "v => f_fabric_r, p => n_sum" in core and "read_lin_rom_f" in core
    assert ("b_lin : block" in core) == (pipeline == "deep")
    assert "f_o" in files["linear"]["accelerator.vhd"] and "f_o" not in zero["accelerator.vhd"]
    assert "stream_lin_at_c" not in zero["dsgen_pkg.vhd"] and "lin_rom" not in zero["stream_core.vhd"]


def test_the_architecture_checks_still_name_what_each_builds():
    """Every architecture builds min, wtsum and first order now; the checks stay for a new one."""
    for check in (
        lambda: check_defuzz("wtsum", "other", "none"),
        lambda: check_and_method("min", "other", "none", False),
        lambda: check_linear_arch("other"),
    ):
        with pytest.raises(SpecError, match="paper, stream, serial"):
            check()
    with pytest.raises(SpecError, match="AndMethod min with rule weights"):
        check_and_method("min", "stream", "none", True)
