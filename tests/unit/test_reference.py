"""Bit-accurate reference: stage functions, restoring divider, agreement with the float model."""

import dataclasses

import numpy as np
import pytest

from dsgen import reference as ref
from dsgen.errors import DataError
from dsgen.fidelity import TARGET_MAX_ABS_ERROR, trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions


@pytest.fixture(scope="module")
def cores():
    return trained_like_cores(seed=2)


@pytest.fixture(scope="module")
def spec(cores):
    return build_spec(cores, [0.0, 10.0, -1.0], [1.0, 30.0, 1.0])


def py_divide(n, d, s, qbits, ybits):
    """Plain Python integers: sign(N) * floor(|N| * 2**s / D), saturated; D = 0 -> 0."""
    if d == 0:
        return 0, True
    a = abs(n) << s if s >= 0 else abs(n) >> -s
    q = a // d
    if q >= 1 << qbits:
        return ((1 << (ybits - 1)) - 1 if n >= 0 else -(1 << (ybits - 1))), False
    return (-q if n < 0 else q), False


def test_quantize_inputs(spec):
    x = np.array([[0.0, 1.0, 0.5], [-0.3, 1.7, 0.5 / 255], [0.5 / 255 - 1e-12, 254.5 / 255, 0.2]])
    q = ref.quantize_inputs(spec, x)
    assert q.dtype == np.int64
    assert q.tolist() == [[0, 255, 128], [0, 255, 1], [0, 255, 51]]
    with pytest.raises(DataError, match="NaN"):
        ref.quantize_inputs(spec, np.array([[np.nan, 0, 0]]))
    with pytest.raises(DataError, match="shape"):
        ref.quantize_inputs(spec, np.zeros((2, 2)))


def test_normalize(spec):
    raw = np.array([[0.5, 20.0, 0.0], [2.0, 10.0, -1.0]])
    assert np.allclose(ref.normalize(spec, raw), [[0.5, 0.5, 0.5], [2.0, 0.0, 0.0]])


def test_mf_rom_is_a_table_lookup(spec):
    codes = np.array([[0, 17, 255], [128, 3, 9]])
    mu = ref.mf_rom(spec, 1, codes)
    assert mu.shape == (2, 3, 3)
    for r in range(2):
        for i in range(3):
            for j in range(3):
                assert mu[r, i, j] == spec.mf_rom[1][i][j][codes[r, i]]
    with pytest.raises(DataError):
        ref.mf_rom(spec, 0, np.array([[0, 0, 256]]))


def test_rule_product_by_hand(spec):
    codes = np.array([[10, 200, 90]])
    mu = ref.mf_rom(spec, 0, codes)
    stages = ref.rule_product_stages(spec, mu)
    w = ref.rule_product(spec, mu)
    for r, (j1, j2, j3) in enumerate(spec.rule_mf):
        p2 = (int(mu[0, 0, j1]) * int(mu[0, 1, j2])) >> spec.prod_shifts[0]
        p3 = (p2 * int(mu[0, 2, j3])) >> spec.prod_shifts[1]
        assert stages[0][0, r] == p2 and stages[1][0, r] == p3 == w[0, r]


def test_sum_of_products(spec):
    rng = np.random.default_rng(0)
    w = rng.integers(0, 1 << 24, (50, 27))
    c = np.array(spec.c_rom[2])
    n_sum = ref.sum_of_products(spec, w, c)
    d_sum = ref.sum_of_products(spec, w)
    assert n_sum.tolist() == [sum(int(a) * int(b) for a, b in zip(row, c)) for row in w]
    assert d_sum.tolist() == [int(row.sum()) for row in w]


@pytest.mark.parametrize("y_frac", [None, 10, 0, -3])
def test_divider_matches_python_integers(cores, y_frac):
    spec = build_spec(cores, [0] * 3, [1] * 3, SpecOptions(y_frac=y_frac))
    rng = np.random.default_rng(5)
    nf, df = spec.n_fmt, spec.d_fmt
    n = np.concatenate(
        [rng.integers(nf.min_int // 2, nf.max_int // 2, 3000), [0, 1, -1, nf.max_int, nf.min_int, 12345, -12345, 7, -7]]
    )
    d = np.concatenate([rng.integers(0, df.max_int, 3000), [1, 0, 3, 1, 1, 0, 1 << 20, 2, 2]])
    d[::97] = 0  # D = 0 cases
    d[5::89] = 1  # huge quotients: saturation
    y, dz = ref.divider(spec, n, d)
    yf, dzf = ref.divider_fast(spec, n, d)
    expect = [py_divide(int(a), int(b), spec.div_shift, spec.div_quotient_bits, spec.y_fmt.width) for a, b in zip(n, d)]
    assert y.tolist() == [e[0] for e in expect] and dz.tolist() == [e[1] for e in expect]
    assert np.array_equal(y, yf) and np.array_equal(dz, dzf)
    assert spec.y_fmt.fits(y)
    # the cases cover truncation toward zero, saturation both ways and D = 0
    assert dz.any() and (y == spec.y_fmt.max_int).any() and (y == spec.y_fmt.min_int).any()


@pytest.mark.parametrize(
    "shift,case",
    [
        (-70, "a_shift"),
        (-3, "a_shift"),
        (0, "a_shift"),
        (11, "a_shift"),
        (20, "d_shift"),
        (72, "d_shift"),
        (73, "any"),
        (81, "any"),
    ],
)
def test_divider_cases_every_branch(cores, shift, case):
    """Every branch of divider_cases (also shifts no built spec has) against plain integers."""
    built = build_spec(cores, [0] * 3, [1] * 3, SpecOptions(y_bits=12))
    spec = dataclasses.replace(built, div_shift=shift, spec_hash="")
    cases = ref.divider_cases(spec)
    kind = "a_shift" if cases.ovf_a_shift is not None else "d_shift" if cases.ovf_d_shift is not None else "any"
    assert kind == case and cases.ovf_any == (kind == "any") and not cases.quotient_saturates
    assert (cases.y_max, cases.y_min) == (spec.y_fmt.max_int, spec.y_fmt.min_int)
    rng = np.random.default_rng(3)
    n = np.concatenate([rng.integers(-1000, 1000, 300), [0, 1, -1, 1 << 40, -(1 << 40)]])
    d = np.concatenate([rng.integers(0, 1 << 20, 300), [1, 1, 1, 3, 0]])
    expect = [py_divide(int(a), int(b), shift, spec.div_quotient_bits, spec.y_fmt.width) for a, b in zip(n, d)]
    for divide in (ref.divider, ref.divider_fast):
        y, dz = divide(spec, n, d)
        assert y.tolist() == [e[0] for e in expect] and dz.tolist() == [e[1] for e in expect]


def test_divider_truncates_toward_zero(spec):
    s = spec.div_shift
    n = np.array([7, -7, 1, -1]) << 0
    d = np.array([2, 2, 3, 3]) << s  # quotient = n / d_raw exactly in y units
    y, _ = ref.divider(spec, n, d)
    assert y.tolist() == [3, -3, 0, 0]


def test_argmax_ties_lowest():
    y = np.array([[1, 5, 5], [-3, -2, -9], [4, 4, 4]])
    assert ref.argmax(y).tolist() == [2, 2, 1]


def test_reference_close_to_float(spec, cores):
    rng = np.random.default_rng(7)
    x = rng.uniform(0, 1, (20000, 3))
    codes = ref.quantize_inputs(spec, x)
    tr = ref.accelerator(spec, codes)
    xq = codes / spec.code_max
    y_float = np.stack([p.evaluate(xq) for p in cores], axis=1)
    err = np.abs(ref.y_to_float(spec, tr.y) - y_float)
    assert err.max() <= TARGET_MAX_ABS_ERROR
    assert (tr.cls == np.argmax(y_float, axis=1) + 1).mean() >= 0.999
    assert tr.y.shape == (20000, 3) and tr.dz.shape == (20000, 3) and not tr.dz.any()
    for k, t in enumerate(tr.cores):
        assert t.core == k and np.array_equal(t.w, t.products[-1])


def test_classify_end_to_end(spec):
    raw = np.array([[0.2, 15.0, 0.3], [0.9, 28.0, -0.5]])
    tr = ref.classify(spec, raw)
    assert set(tr.cls.tolist()) <= {1, 2, 3}
    assert np.array_equal(tr.codes, ref.quantize_inputs(spec, ref.normalize(spec, raw)))


def test_dz_when_every_membership_is_zero():
    # a core whose MFs are so narrow that some codes get no membership at all
    from dsgen.anfis.params import AnfisParams

    p = AnfisParams(
        a=np.full((2, 2), 1e-3),
        b=np.full((2, 2), 200.0),
        e=np.array([[0.2, 0.8], [0.2, 0.8]]),
        c=np.array([1.0, 2.0, 3.0, 4.0]),
    )
    with np.errstate(over="ignore"):
        spec = build_spec([p], [0, 0], [1, 1])
    assert spec.d_min_bound == 0
    tr = ref.anfis_core(spec, 0, np.array([[0, 0], [51, 51], [204, 51]]))
    assert tr.dz.tolist() == [True, False, False] and tr.y[0] == 0
    assert ref.y_to_float(spec, tr.y[1:]).tolist() == pytest.approx([1.0, 3.0], abs=1e-6)


def test_n1_core():
    cores = trained_like_cores(n_inputs=1, n_mfs=4, n_cores=2, seed=9)
    spec = build_spec(cores, [0], [1])
    codes = np.arange(256)[:, None]
    tr = ref.accelerator(spec, codes)
    assert tr.cores[0].products == () and tr.cores[0].w.shape == (256, 4)
    y_float = np.stack([p.evaluate(codes / 255) for p in cores], axis=1)
    assert np.abs(ref.y_to_float(spec, tr.y) - y_float).max() <= TARGET_MAX_ABS_ERROR


def test_unknown_core_and_arch(spec):
    with pytest.raises(DataError, match="core 3"):
        ref.anfis_core(spec, 3, np.zeros((1, 3), dtype=np.int64))
    assert ref.arch_stages(spec).divider is ref.divider
