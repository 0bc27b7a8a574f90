"""The grid evaluator of the integer datapath equals reference.accelerator, block by block."""

import itertools

import numpy as np
import pytest

from dsgen import reference as ref
from dsgen.errors import DataError, SpecError
from dsgen.fidelity import trained_like_cores
from dsgen.quantized.build import build_spec
from dsgen.quantized.options import SpecOptions


def random_spec(rng: np.random.Generator, n: int, m: int):
    """A spec of random shape and narrow widths (shifts, saturation-prone y, small ROMs)."""
    cores = trained_like_cores(n_inputs=n, n_mfs=m, n_cores=int(rng.integers(1, 4)), seed=int(rng.integers(1000)))
    bits = int(rng.integers(2, 7)) if n > 2 else int(rng.integers(3, 9))
    mu_bits = int(rng.integers(4, 18))
    opts = SpecOptions(
        input_bits=bits,
        mu_bits=mu_bits,
        prod_bits=int(rng.integers(mu_bits, 25)),
        c_bits=int(rng.integers(8, 19)),
        y_bits=int(rng.integers(8, 33)),
        mu_normalize=str(rng.choice(["fit", "max", "none"])),
    )
    return build_spec(cores, [0.0] * n, [1.0] * n, opts)


def expected(spec, codes):
    tr = ref.accelerator(spec, codes)
    n = np.stack([t.n for t in tr.cores])
    d = np.stack([t.d for t in tr.cores])
    return n, d, tr.y.T, tr.dz.T, tr.cls


def assert_block_equals_accelerator(grid: ref.GridEvaluator, prefix) -> None:
    blk = grid.block(prefix)
    n, d, y, dz, cls = expected(grid.spec, grid.codes(prefix))
    assert blk.prefix == tuple(prefix)
    assert blk.n.shape == blk.y.shape == (grid.spec.n_cores, grid.block_size)
    assert np.array_equal(blk.n, n) and np.array_equal(blk.d, d)
    assert np.array_equal(blk.y, y) and np.array_equal(blk.dz, dz) and np.array_equal(blk.cls, cls)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.parametrize("m", [2, 3, 4])
def test_grid_equals_accelerator_on_random_specs(n, m):
    rng = np.random.default_rng(100 * n + m)
    for _ in range(2):
        spec = random_spec(rng, n, m)
        paths = [False, True] if ref.GridEvaluator(spec).use_float else [False]
        for use_float in paths:
            grid = ref.GridEvaluator(spec, use_float=use_float)
            assert grid.use_float is use_float
            prefixes = list(grid.prefixes())
            for j in rng.choice(len(prefixes), size=min(3, len(prefixes)), replace=False):
                assert_block_equals_accelerator(grid, prefixes[j])


def test_default_spec_block_and_int_path():
    cores = trained_like_cores()
    spec = build_spec(cores, [0.0] * 3, [1.0] * 3)
    fast, exact = ref.GridEvaluator(spec), ref.GridEvaluator(spec, use_float=False)
    assert fast.use_float and (fast.n_prefix, fast.inner, fast.block_size) == (1, 2, 256 * 256)
    for prefix in [(0,), (201,), (255,)]:
        assert_block_equals_accelerator(fast, prefix)
        a, b = fast.block(prefix), exact.block(prefix)
        assert all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("n", "d", "y", "dz", "cls"))
    assert ref.evaluate_grid(spec, (7,)).y.tolist() == fast.block((7,)).y.tolist()


def test_wide_spec_takes_the_int_path():
    cores = trained_like_cores(n_inputs=3, n_mfs=2, n_cores=2, seed=4)
    spec = build_spec(
        cores, [0.0] * 3, [1.0] * 3, SpecOptions(input_bits=4, dsp_a_bits=41, prod_bits=40, dsp_b_bits=20, c_bits=20)
    )
    grid = ref.GridEvaluator(spec)
    assert not grid.use_float
    with pytest.raises(SpecError, match="float64"):
        ref.GridEvaluator(spec, use_float=True)
    for prefix in grid.prefixes():
        assert_block_equals_accelerator(grid, prefix)


def test_blocks_tile_the_grid_in_index_order():
    cores = trained_like_cores(n_inputs=4, n_mfs=2, n_cores=2, seed=3)
    spec = build_spec(cores, [0.0] * 4, [1.0] * 4, SpecOptions(input_bits=3))
    grid = ref.GridEvaluator(spec)
    codes = np.concatenate([grid.codes(p) for p in grid.prefixes()])
    Q = spec.code_max + 1
    assert codes.tolist() == [list(c) for c in itertools.product(range(Q), repeat=4)]
    assert grid.codes((2, 5), [0, 9]).tolist() == [[2, 5, 0, 0], [2, 5, 1, 1]]
    y = np.concatenate([grid.block(p).y for p in grid.prefixes()], axis=1)
    assert np.array_equal(y, ref.accelerator(spec, codes).y.T)


def test_grid_with_dz():
    from dsgen.anfis.params import AnfisParams

    p = AnfisParams(
        a=np.full((2, 2), 1e-3),
        b=np.full((2, 2), 200.0),
        e=np.array([[0.2, 0.8], [0.2, 0.8]]),
        c=np.array([1.0, 2.0, 3.0, 4.0]),
    )
    with np.errstate(over="ignore"):
        spec = build_spec([p], [0, 0], [1, 1])
    grid = ref.GridEvaluator(spec)
    blk = grid.block(())
    assert blk.dz.any() and np.all(blk.y[blk.dz] == 0)
    assert_block_equals_accelerator(grid, ())


def test_grid_refusals():
    spec = build_spec(trained_like_cores(), [0.0] * 3, [1.0] * 3)
    grid = ref.GridEvaluator(spec)
    with pytest.raises(DataError, match="1 prefix codes"):
        grid.block((1, 2))
    with pytest.raises(DataError, match="0..255"):
        grid.block((256,))
    with pytest.raises(DataError, match="core 3"):
        grid.sums(3, (0,))


def test_argmax_cores_is_argmax_core_by_core():
    rng = np.random.default_rng(1)
    y = rng.integers(-3, 3, (4, 500))  # many ties
    assert np.array_equal(ref.argmax_cores(y), ref.argmax(y.T))
    assert np.array_equal(ref.argmax_cores(y * 0.25), ref.argmax(y.T))


def test_sweep_size_limit():
    small = build_spec(trained_like_cores(), [0.0] * 3, [1.0] * 3)
    big = build_spec(trained_like_cores(n_inputs=4, n_mfs=2, n_cores=2), [0.0] * 4, [1.0] * 4)
    assert ref.sweep_fits(small) and not ref.sweep_fits(big)
    ref.check_sweep_fits(small)
    with pytest.raises(SpecError, match=f"2\\*\\*32 codes is too large \\(at most 2\\*\\*{ref.MAX_SWEEP_BITS}\\)"):
        ref.check_sweep_fits(big)


def test_one_sweep_limit():
    from dsgen import fidelity
    from dsgen.verify import c_run

    assert fidelity.MAX_SWEEP_BITS is ref.MAX_SWEEP_BITS and c_run.MAX_SWEEP_BITS is ref.MAX_SWEEP_BITS


def test_grid_takes_paper_integers_only():
    import dataclasses

    from dsgen import archs

    cores = trained_like_cores(n_inputs=2, n_mfs=2, n_cores=2, seed=5)
    stream = build_spec(cores, [0.0] * 2, [1.0] * 2, SpecOptions(input_bits=5, arch="stream"))
    assert_block_equals_accelerator(ref.GridEvaluator(stream), ())
    paper = archs.get("paper")
    own = dataclasses.replace(paper.reference(), divider=lambda spec, n, d: ref.divider(spec, n, d))
    archs.register(dataclasses.replace(paper, name="own_divider", config_id=13, reference=lambda: own))
    try:
        spec = build_spec(cores, [0.0] * 2, [1.0] * 2, SpecOptions(input_bits=5, arch="own_divider"))
        with pytest.raises(SpecError, match="'own_divider' has reference stages of its own"):
            ref.GridEvaluator(spec)
    finally:
        archs.unregister("own_divider")
