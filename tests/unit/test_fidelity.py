"""Fidelity sweep: equals a brute-force run of the reference, and meets the targets."""

import numpy as np
import pytest

from dsgen import reference as ref
from dsgen.errors import SpecError
from dsgen.fidelity import TARGET_CLASS_AGREEMENT, TARGET_MAX_ABS_ERROR, sweep, trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions


def brute_force(spec, cores):
    """Every code through reference.accelerator and AnfisParams.evaluate."""
    Q = spec.code_max + 1
    codes = np.stack(np.unravel_index(np.arange(Q**spec.n_inputs), (Q,) * spec.n_inputs), axis=1)
    tr = ref.accelerator(spec, codes)
    xq = codes / spec.code_max
    with np.errstate(over="ignore", invalid="ignore"):
        y_float = np.stack([p.evaluate(xq) for p in cores], axis=1)
    err = np.abs(ref.y_to_float(spec, tr.y) - y_float)
    return codes, tr, y_float, err


@pytest.mark.parametrize("n,m,bits", [(1, 4, 8), (2, 4, 8), (3, 3, 5), (4, 2, 4), (2, 5, 7)])
def test_sweep_equals_brute_force(n, m, bits):
    cores = trained_like_cores(n_inputs=n, n_mfs=m, n_cores=3, seed=n + m)
    spec = build_spec(cores, [0.0] * n, [1.0] * n, SpecOptions(input_bits=bits))
    rep = sweep(spec, cores)
    codes, tr, y_float, err = brute_force(spec, cores)
    assert rep.n_codes == len(codes)
    assert rep.max_abs_error_vs_float == pytest.approx(err.max(), rel=1e-9, abs=1e-15)
    k, idx = rep.worst_core, np.ravel_multi_index(rep.worst_code, (spec.code_max + 1,) * n)
    assert err[idx, k] == pytest.approx(err.max(), rel=1e-9, abs=1e-15)
    assert rep.per_core_max_abs_error == pytest.approx(tuple(err.max(axis=0)), rel=1e-9, abs=1e-15)
    assert rep.mean_abs_error_vs_float == pytest.approx(err.mean(), rel=1e-6)
    agree = (tr.cls == np.argmax(y_float, axis=1) + 1).mean()
    assert rep.class_agreement_vs_float == pytest.approx(agree, abs=1e-12)
    assert rep.dz_count == int(tr.dz.sum()) == 0
    assert rep.meets(), rep.summary()


def test_sweep_counts_dz():
    from dsgen.anfis.params import AnfisParams

    p = AnfisParams(
        a=np.full((2, 2), 1e-3),
        b=np.full((2, 2), 200.0),
        e=np.array([[0.2, 0.8], [0.2, 0.8]]),
        c=np.array([1.0, 2.0, 3.0, 4.0]),
    )
    spec = build_spec([p], [0, 0], [1, 1])
    rep = sweep(spec, [p])
    _, tr, _, _ = brute_force(spec, [p])
    assert rep.dz_count == int(tr.dz.sum()) > 0


def test_sweep_refusals():
    cores = trained_like_cores(n_inputs=4, n_mfs=2, n_cores=2)
    spec = build_spec(cores, [0.0] * 4, [1.0] * 4)
    with pytest.raises(SpecError, match="2\\*\\*32"):
        sweep(spec, cores)
    small = build_spec(cores, [0.0] * 4, [1.0] * 4, SpecOptions(input_bits=4))
    with pytest.raises(SpecError, match="cores"):
        sweep(small, cores[:1])
    other = trained_like_cores(n_inputs=4, n_mfs=2, n_cores=2, seed=11)
    with pytest.raises(SpecError, match="differ"):
        sweep(small, other)


@pytest.mark.slow
def test_full_sweep_meets_targets_on_trained_like_default():
    """All 2**24 codes x 3 cores of the default spec (the only full sweep in the suite)."""
    cores = trained_like_cores()
    spec = build_spec(cores, [0.0] * 3, [1.0] * 3)
    rep = sweep(spec, cores)
    assert rep.n_codes == 1 << 24
    assert rep.max_abs_error_vs_float <= TARGET_MAX_ABS_ERROR, rep.summary()
    assert rep.class_agreement_vs_float >= TARGET_CLASS_AGREEMENT, rep.summary()
    assert rep.dz_count == 0
    # the worst code really has that error in the reference
    wc = np.array([rep.worst_code])
    y = ref.y_to_float(spec, ref.accelerator(spec, wc).y[0, rep.worst_core])
    assert abs(y - cores[rep.worst_core].evaluate(wc / 255.0)[0]) == pytest.approx(rep.max_abs_error_vs_float)


def test_sample_sweep_matches_exhaustive_on_all_codes():
    from dsgen.fidelity import sample_sweep

    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=3, seed=4)
    spec = build_spec(cores, [0.0] * 2, [1.0] * 2, SpecOptions(input_bits=6))
    full = sweep(spec, cores)
    samp = sample_sweep(spec, cores, 4000, seed=1, chunk=1000)
    assert samp.n_codes == 4000 and samp.max_abs_error_vs_float <= full.max_abs_error_vs_float + 1e-15
    assert samp.meets()
    again = sample_sweep(spec, cores, 4000, seed=1, chunk=1000)
    assert again == samp  # reproducible


def test_sample_sweep_on_32_bit_input_space():
    from dsgen.fidelity import sample_sweep

    cores = trained_like_cores(n_inputs=4, n_mfs=3, n_cores=3, seed=6)
    spec = build_spec(cores, [0.0] * 4, [1.0] * 4)
    rep = sample_sweep(spec, cores, 20000)
    assert rep.meets(), rep.summary()


def test_fidelity_picks_exhaustive_or_sample():
    from dsgen.fidelity import fidelity

    cores = trained_like_cores(n_inputs=2, n_mfs=2, n_cores=2, seed=8)
    spec = build_spec(cores, [0.0] * 2, [1.0] * 2, SpecOptions(input_bits=5))
    assert fidelity(spec, cores) == sweep(spec, cores)
    cores4 = trained_like_cores(n_inputs=4, n_mfs=2, n_cores=2, seed=8)
    spec4 = build_spec(cores4, [0.0] * 4, [1.0] * 4, SpecOptions(input_bits=7))
    assert fidelity(spec4, cores4, n_samples=3000).n_codes == 3000
