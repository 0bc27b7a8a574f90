"""The block computations of the hybrid trainer's epoch (dsgen.anfis.hybrid): the normal
equations from the transposed regressors against the ``(N, P)`` design matrix, and the
hand-written grid gradient against JAX autodiff through the normalized firing strengths, for
MF types with smooth and piecewise shapes, constant and linear consequents, padded rows and
rows where no rule fires."""

from __future__ import annotations

from functools import partial

import jax
import numpy as np
import pytest

from dsgen.anfis import hybrid as hy
from dsgen.anfis import jax_forward as jf
from dsgen.anfis.genfis import genfis_grid
from dsgen.anfis.grid import GridStructure


def _case(mf_types: tuple[str, ...], n_mfs: tuple[int, ...], order: str, seed: int = 0):  # noqa: ANN202
    rng = np.random.default_rng(seed)
    n = len(mf_types)
    x = rng.uniform(0.0, 1.0, (300, n))
    init = genfis_grid(np.array([[0.0, 1.0]] * n), mf_types, n_mfs, order)
    # move the premises off the symmetric grid (a different gradient per MF)
    prem = tuple(p * (1.0 + 0.05 * rng.standard_normal(p.shape)) for p in init.premises)
    if mf_types[0] == "trimf":  # two narrow triangles: no rule fires for x_1 in (0.2, 0.8)
        prem = (np.array([[0.0, 0.1, 0.2], [0.8, 0.9, 1.0]]),) + prem[1:]
    struct = init.structure
    theta = rng.standard_normal(struct.consequent_shape)
    t = np.sin(3.0 * x[:, 0]) + x[:, -1] ** 2
    m = np.ones(x.shape[0])
    m[-37:] = 0.0  # padding rows
    lo, span = x.min(axis=0), x.max(axis=0) - x.min(axis=0)
    hp = hy._Hyper(*([np.float64(0.0)] * 8), lo, span)
    return struct, prem, theta, x, m, t, hp


CASES = [
    (("gbellmf",) * 3, (3, 3, 3), "linear"),
    (("trimf", "trapmf", "gauss2mf"), (2, 3, 2), "constant"),
]


@pytest.mark.parametrize("mf_types,n_mfs,order", CASES)
def test_grid_gradient_equals_autodiff(mf_types, n_mfs, order) -> None:
    struct, prem, theta, x, m, t, hp = _case(mf_types, n_mfs, order)
    with jf.x64():
        sse = partial(hy._sse, hp=hp, struct=struct)
        ref_v, ref_g = jax.jit(jax.value_and_grad(lambda pr: sse((pr, theta), x, m, t)))(prem)
        val, grads = jax.jit(lambda pr: hy._grid_sse_grad(pr, theta, x, m, t, hp=hp, struct=struct))(prem)
        wn = np.asarray(hy._normalized(struct, prem, x))
    if mf_types[0] == "trimf":
        assert np.any(wn.sum(axis=1) == 0.0), "the case must hold rows where no rule fires"
    np.testing.assert_allclose(float(val), float(ref_v), rtol=1e-12)
    scale = max(float(np.max(np.abs(g))) for g in ref_g)
    for g, r in zip(grads, ref_g):
        assert g.shape == r.shape
        np.testing.assert_allclose(np.asarray(g), np.asarray(r), rtol=1e-9, atol=1e-12 * scale)


@pytest.mark.parametrize("mf_types,n_mfs,order", CASES)
def test_normal_equations_from_transposed_regressors(mf_types, n_mfs, order) -> None:
    struct, prem, _, x, m, t, hp = _case(mf_types, n_mfs, order, seed=1)
    with jf.x64():
        gram, rhs = hy._normal(prem, x, m, t, hp=hp, struct=struct)
        a = np.asarray(hy.regressors(struct, hy._normalized(struct, prem, x), x, hp.lo, hp.span)) * m[:, None]
    assert a.shape == (x.shape[0], struct.n_consequent_params)
    np.testing.assert_allclose(np.asarray(gram), a.T @ a, rtol=1e-12, atol=1e-12 * float(np.max(a.T @ a)))
    np.testing.assert_allclose(np.asarray(rhs), a.T @ (t * m), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("mf_types,n_mfs,order", CASES)
def test_transposed_firing_strengths_equal_the_row_layout(mf_types, n_mfs, order) -> None:
    """``_normalized_t`` (what the least squares uses) is ``_normalized`` transposed, for the grid
    and for a rule list (scattered rules), 0 in the rows where no rule fires."""
    struct, prem, _, x, _, _, _ = _case(mf_types, n_mfs, order, seed=2)
    listed = GridStructure(struct.types, struct.counts, order, ((0, 0, 0), (1, 2, 1), (1, 0, 1)))
    for st in (struct, listed):
        with jf.x64():
            ref = np.asarray(jax.jit(lambda pr, st=st: hy._normalized(st, pr, x))(prem))
            got = np.asarray(jax.jit(lambda pr, st=st: hy._normalized_t(st, pr, x))(prem))
        assert got.shape == (st.n_rules, x.shape[0])
        np.testing.assert_allclose(got, ref.T, rtol=0, atol=1e-15)
        assert np.all(np.abs(got.sum(axis=0) - 1.0) < 1e-12) or mf_types[0] == "trimf"
        if mf_types[0] == "trimf":
            assert np.any(got.sum(axis=0) == 0.0)


def test_per_network_unrolled_equals_vmapped(monkeypatch: pytest.MonkeyPatch) -> None:
    """K networks in one block body, written out per network or vmapped: the same sums."""
    struct, prem, theta, x, _, _, hp = _case(("gaussmf",) * 2, (3, 2), "linear", seed=2)
    rng = np.random.default_rng(5)
    prems = tuple(np.stack([p, p * 1.1]) for p in prem)
    thetas = np.stack([theta, -theta])
    ts = rng.standard_normal((2, x.shape[0]))
    xs, ms, tsb = hy.blocks(x, ts, rows=128)  # 3 blocks, the last padded
    f = partial(hy._errors, hp=hp, struct=struct, method="hybrid")
    with jf.x64():
        unrolled = jax.jit(lambda nets: hy._per_network(f, nets, xs, ms, tsb))((prems, thetas))
        monkeypatch.setattr(hy, "_UNROLLED_NETS", 1)
        vmapped = jax.jit(lambda nets: hy._per_network(f, nets, xs, ms, tsb))((prems, thetas))
        one = [
            hy._sse((tuple(p[k] for p in prems), thetas[k]), x, np.ones(x.shape[0]), ts[k], hp=hp, struct=struct)
            for k in range(2)
        ]
    for a, b in zip(jax.tree_util.tree_leaves(unrolled), jax.tree_util.tree_leaves(vmapped)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(np.asarray(unrolled[0]), [float(v) for v in one], rtol=1e-11)
    assert GridStructure(("gaussmf",) * 2, (3, 2), "linear") == struct


def test_optimized_epoch_equals_the_fast_compile_epoch(monkeypatch: pytest.MonkeyPatch) -> None:
    """The optimized program (its dots through YNNPACK where jaxlib takes the option) trains the
    same networks as the unoptimized one, to rounding."""
    from dsgen.anfis.fit import fit_options

    rng = np.random.default_rng(7)
    x = rng.uniform(0.0, 1.0, (400, 2))
    t = np.sin(3.0 * x[:, 0]) * x[:, 1]
    xc = rng.uniform(0.0, 1.0, (100, 2))
    tc = np.sin(3.0 * xc[:, 0]) * xc[:, 1]
    init = genfis_grid(np.array([[0.0, 1.0]] * 2), "gbellmf", 3, "linear")
    opts = fit_options(epochs=3)
    fits = []
    for limit in (10**12, 0):  # every problem on the fast-compile program, then on the optimized one
        monkeypatch.setattr(hy, "FAST_COMPILE_MAX_WORK", limit)
        fits.append(hy.train_grid(x, t, init, opts, x_check=xc, targets_check=tc, chunk_rows=128))
    fast, optimized = fits
    np.testing.assert_allclose(optimized.train_rmse, fast.train_rmse, rtol=1e-11)
    np.testing.assert_allclose(optimized.check_rmse, fast.check_rmse, rtol=1e-11)
    assert optimized.best_epoch.tolist() == fast.best_epoch.tolist()
    for a, b in zip(optimized.params, fast.params):
        np.testing.assert_allclose(a.consequents, b.consequents, rtol=1e-8, atol=1e-10)
        for p, q in zip(a.premises, b.premises):
            np.testing.assert_allclose(p, q, rtol=1e-11, atol=1e-13)
