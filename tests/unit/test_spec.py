"""DesignSpec: range analysis, refused overrides, hash stability/sensitivity, immutability."""

import dataclasses
import json

import numpy as np
import pytest

from dsgen import reference as ref
from dsgen.anfis.params import AnfisParams
from dsgen.errors import SpecError
from dsgen.fidelity import trained_like_cores
from dsgen.quantized import range_analysis as ra
from dsgen.quantized.build import build_spec
from dsgen.quantized.design import DesignSpec
from dsgen.quantized.options import SpecOptions

LO, HI = [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]


@pytest.fixture(scope="module")
def cores():
    return trained_like_cores()


@pytest.fixture(scope="module")
def spec(cores):
    return build_spec(cores, LO, HI)


def scaled(cores, factor):
    return tuple(AnfisParams(a=p.a, b=p.b, e=p.e, c=p.c * factor) for p in cores)


def corner_and_random_codes(spec, n_random=3000, seed=1):
    rng = np.random.default_rng(seed)
    q = spec.code_max
    corners = np.array(np.meshgrid(*[[0, 1, q // 2, q - 1, q]] * spec.n_inputs)).reshape(spec.n_inputs, -1).T
    return np.concatenate([corners, rng.integers(0, q + 1, (n_random, spec.n_inputs))])


def test_default_formats(spec):
    assert spec.arch == "paper" and (spec.n_inputs, spec.n_mfs, spec.n_rules, spec.n_cores) == (3, 3, 27, 3)
    assert spec.in_fmt.width == 8 and spec.mu_fmt.width == 17 and spec.mu_fmt.signed == 0
    assert [f.width for f in spec.prod_fmts] == [24, 24] and spec.w_fmt == spec.prod_fmts[-1]
    assert spec.c_fmt.width == 18 and spec.c_fmt.signed == 1
    assert spec.y_fmt.width == 32 and spec.y_fmt.signed == 1
    assert spec.n_fmt.width == 24 + 18 + 5 and spec.d_fmt.width == 24 + 5
    assert spec.n_fmt.frac_bits == spec.w_fmt.frac_bits + spec.c_fmt.frac_bits
    assert spec.div_shift == spec.y_fmt.frac_bits - spec.c_fmt.frac_bits
    assert spec.latency_cycles == 44 <= 53
    assert spec.latency.core == 1 + 2 + 7 + 33


def test_c_format_holds_max_consequent(spec, cores):
    cmax = max(float(np.abs(p.c).max()) for p in cores)
    assert spec.c_fmt.max_value >= cmax
    # one integer bit fewer would not hold it
    assert cmax * 2.0 ** (spec.c_fmt.frac_bits + 1) > spec.c_fmt.max_int
    assert spec.y_fmt.max_value >= cmax


@pytest.mark.parametrize("factor", [1.0, 40.0, 3000.0, 1e-3])
def test_range_analysis_never_overflows(cores, factor):
    big = scaled(cores, factor)
    spec = build_spec(big, LO, HI)
    codes = corner_and_random_codes(spec)
    tr = ref.accelerator(spec, codes, check=True)  # check=True raises on any format overflow
    for t in tr.cores:
        assert spec.mu_fmt.fits(t.mu) and spec.w_fmt.fits(t.w)
        for p, f in zip(t.products, spec.prod_fmts):
            assert f.fits(p)
        assert spec.n_fmt.fits(t.n) and spec.d_fmt.fits(t.d) and spec.y_fmt.fits(t.y)
        assert not t.dz.any()
    # the output range stays that of the consequents
    y = ref.y_to_float(spec, tr.y)
    cmax = max(float(np.abs(p.c).max()) for p in big)
    assert np.abs(y).max() <= cmax * (1 + 1e-6)


@pytest.mark.parametrize("norm", ["max", "none"])
def test_other_mu_normalizations_also_safe(cores, norm):
    spec = build_spec(cores, LO, HI, SpecOptions(mu_normalize=norm))
    assert spec.mu_normalize == norm
    ref.accelerator(spec, corner_and_random_codes(spec), check=True)


def test_d_min_bound_is_a_lower_bound(cores):
    for norm in ("fit", "max", "none"):
        spec = build_spec(cores, LO, HI, SpecOptions(mu_normalize=norm))
        codes = corner_and_random_codes(spec, n_random=20000)
        d = np.stack([ref.anfis_core(spec, k, codes).d for k in range(spec.n_cores)])
        assert 0 < spec.d_min_bound <= d.min()
    # with max normalization D is at least about one full-scale rule
    spec = build_spec(cores, LO, HI)
    assert spec.d_min_bound > 2 ** (spec.w_fmt.width - 2)


@pytest.mark.parametrize(
    "opts,needle",
    [
        (dict(mu_bits=18), "mu_bits=18"),
        (dict(prod_bits=25), "prod_bits=25"),
        (dict(c_bits=19), "c_bits=19"),
        (dict(c_int_bits=2), "minimum safe value is 5"),
        (dict(y_frac=30), "maximum safe y_frac is"),
        (dict(prod_shifts=(5, 17)), "minimum safe shift is 10"),
        (dict(prod_shifts=(10,)), "prod_shifts has 1 entries"),
        (dict(mu_frac=18, mu_bits=17), "mu_frac=18"),
    ],
)
def test_refused_overrides(cores, opts, needle):
    with pytest.raises(SpecError, match=needle.replace("(", r"\(")):
        build_spec(cores, LO, HI, SpecOptions(**opts))


def test_bad_option_values():
    with pytest.raises(SpecError, match="arch"):
        SpecOptions(arch="fancy")
    with pytest.raises(SpecError, match="input_bits"):
        SpecOptions(input_bits=0)
    with pytest.raises(SpecError, match="unknown spec option"):
        SpecOptions.from_dict({"widths": 3})


def test_accepted_overrides(cores):
    s = build_spec(cores, LO, HI, SpecOptions(mu_bits=12, prod_bits=(20, 18), c_bits=16, y_frac=20, input_bits=6))
    assert s.mu_fmt.width == 12 and [f.width for f in s.prod_fmts] == [20, 18]
    assert s.c_fmt.width == 16 and s.y_fmt.frac_bits == 20 and len(s.mf_rom[0][0][0]) == 64
    ref.accelerator(s, corner_and_random_codes(s), check=True)


def test_bad_models(cores):
    with pytest.raises(SpecError, match="norm_hi"):
        build_spec(cores, LO, [1.0, 0.0, 1.0])
    with pytest.raises(SpecError, match="3 values"):
        build_spec(cores, [0, 0], [1, 1])
    bad = AnfisParams(a=cores[0].a, b=cores[0].b, e=cores[0].e, c=np.full(27, np.nan))
    with pytest.raises(SpecError, match="non-finite"):
        build_spec([bad], LO, HI)
    other = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=1)
    with pytest.raises(SpecError, match="core 2"):
        build_spec([cores[0], other[0]], LO, HI)
    with pytest.raises(SpecError, match="at least one"):
        build_spec([], LO, HI)


def test_hash_stable_and_json_identical(cores, spec):
    again = build_spec(cores, LO, HI)
    assert again.spec_hash == spec.spec_hash and again.to_json() == spec.to_json()
    assert len(spec.spec_hash) == 64 and spec.spec_hash32 == int(spec.spec_hash[:8], 16)
    assert spec.regmap["SPEC_HASH"].reset == spec.spec_hash32
    assert spec.compute_hash() == spec.spec_hash


def test_hash_sensitive_to_one_consequent(cores, spec):
    c = cores[1].c.copy()
    c[13] += 0.01
    changed = list(cores)
    changed[1] = AnfisParams(a=cores[1].a, b=cores[1].b, e=cores[1].e, c=c)
    assert build_spec(changed, LO, HI).spec_hash != spec.spec_hash
    assert build_spec(cores, LO, HI, model_sha256="ab" * 32).spec_hash != spec.spec_hash
    assert build_spec(cores, LO, [1.0, 1.0, 2.0]).spec_hash != spec.spec_hash


def test_round_trip_and_tamper_detection(spec):
    d = json.loads(spec.to_json())
    back = DesignSpec.from_dict(d)
    assert back == spec and back.spec_hash == spec.spec_hash
    d["c_rom"][0][0] += 1
    with pytest.raises(SpecError, match="does not match"):
        DesignSpec.from_dict(d)
    with pytest.raises(SpecError, match="malformed"):
        DesignSpec.from_dict({"schema_version": 1})


def test_immutable(spec):
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.div_shift = 3  # type: ignore[misc]
    assert isinstance(spec.mf_rom, tuple) and isinstance(spec.mf_rom[0][0][0], tuple)
    assert isinstance(spec.c_rom[0], tuple) and isinstance(spec.prod_fmts, tuple)
    with pytest.raises(ValueError):
        spec.mf_rom_array()[0, 0, 0, 0] = 1
    with pytest.raises(ValueError):
        spec.c_rom_array()[0, 0] = 1
    with pytest.raises(SpecError, match="spec_hash does not match"):
        dataclasses.replace(spec, div_shift=spec.div_shift + 1)


@pytest.mark.parametrize("n,m", [(1, 2), (1, 5), (2, 4), (4, 2), (4, 5)])
def test_parametric_shapes(n, m):
    cores = trained_like_cores(n_inputs=n, n_mfs=m, n_cores=2, seed=3)
    spec = build_spec(cores, [0.0] * n, [1.0] * n)
    assert spec.n_rules == m**n and len(spec.prod_fmts) == n - 1
    assert spec.latency.rule_product == max(n - 1, 1)
    assert spec.latency.sum_of_products == int(np.ceil(np.log2(m**n))) + 2
    assert all(f.width <= spec.dsp_a_bits - 1 for f in spec.prod_fmts)
    ref.accelerator(spec, corner_and_random_codes(spec, n_random=500), check=True)


def test_mu_tables_rounding_rule(cores):
    fmt = ra.choose_mu_format(SpecOptions())
    t = ra.mu_tables(cores[0], 8, fmt, "none")
    x = np.arange(256) / 255.0
    mu = cores[0].membership(np.repeat(x[:, None], 3, axis=1))
    expect = np.clip(np.floor(mu * 2.0**17 + 0.5), 0, 2**17 - 1).astype(np.int64).transpose(1, 2, 0)
    assert np.array_equal(t, expect)
    tn = ra.mu_tables(cores[0], 8, fmt, "max")
    assert np.all(tn.max(axis=1) == fmt.max_int)  # one full-scale word per input and code
    tf = ra.mu_tables(cores[0], 8, fmt, "fit", 64)
    top = tf.max(axis=1)  # (n, Q): the chosen scale of each input and code
    assert np.all((top <= fmt.max_int) & (top > fmt.max_int - 64))
    rel = mu / mu.max(axis=2, keepdims=True)  # (Q, n, m)
    assert np.array_equal(tf, np.floor(rel * top.T[:, :, None] + 0.5).astype(np.int64).transpose(1, 2, 0))

    # the fitted scale rounds at least as well as full scale
    def res(t, s):
        return (np.abs(rel * s[:, :, None] - t.transpose(2, 0, 1)) ** 2).sum()

    assert res(tf, top.T.astype(float)) <= res(tn, np.full(top.T.shape, float(fmt.max_int)))


def test_save_and_load(spec, tmp_path):
    from dsgen.quantized.design import load_spec, save_spec

    p = tmp_path / "spec.json"
    save_spec(spec, p)
    first = p.read_bytes()
    save_spec(load_spec(p), p)
    assert p.read_bytes() == first and load_spec(p) == spec
    p.write_text("{not json")
    with pytest.raises(SpecError, match="spec.json, line 1: not valid JSON"):
        load_spec(p)
    with pytest.raises(SpecError, match="cannot read"):
        load_spec(tmp_path / "missing.json")
