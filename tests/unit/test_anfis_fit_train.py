"""The general hybrid trainer (dsgen.anfis.hybrid) and MATLAB's grid initialization
(dsgen.anfis.genfis): genfis against MATLAB's formulas and published values, the first-order
least squares against numpy.linalg.lstsq, block-wise against one-shot, the hand-written gbell
trainer reproduced by autodiff, one run per MF type that lowers the RMSE, domain repair and
rules that do not fire, and the conversions to the .fis and to the model file's unit axes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dsgen.anfis.fit import fit_options
from dsgen.anfis.genfis import GRID_MF_TYPES, genfis_grid, grid_params
from dsgen.anfis.grid import GridAnfis, GridStructure, grid_rule_indices
from dsgen.anfis.hybrid import rmse, train_grid
from dsgen.anfis.init import genfis1
from dsgen.anfis.params import rule_mf_indices
from dsgen.anfis.train import TrainOptions, train_batch
from dsgen.errors import DsgenError
from dsgen.fis.evaluate import evalfis
from dsgen.fis.mf import MF_TYPES, check_params

# ------------------------------------------------------------------------------- genfis grid
#: MATLAB's grid partition of [0, 10] into 3 MFs (genparam: centres 0, 5, 10; a = 10 / 2 / 2 = 2.5),
#: written out by hand from the toolbox's formulas.
S = 2.5 / math.sqrt(2 * math.log(2))
MATLAB_0_10_3 = {
    "gbellmf": [[2.5, 2, 0], [2.5, 2, 5], [2.5, 2, 10]],
    "gaussmf": [[S, 0], [S, 5], [S, 10]],
    "gauss2mf": [[0.4 * S, -1.5, 0.4 * S, 1.5], [0.4 * S, 3.5, 0.4 * S, 6.5], [0.4 * S, 8.5, 0.4 * S, 11.5]],
    "trimf": [[-5, 0, 5], [0, 5, 10], [5, 10, 15]],
    "trapmf": [[-3.5, -1.5, 1.5, 3.5], [1.5, 3.5, 6.5, 8.5], [6.5, 8.5, 11.5, 13.5]],
    "pimf": [[-3.5, -1.5, 1.5, 3.5], [1.5, 3.5, 6.5, 8.5], [6.5, 8.5, 11.5, 13.5]],
    "dsigmf": [[3, -2.5, 3, 2.5], [3, 2.5, 3, 7.5], [3, 7.5, 3, 12.5]],
    "psigmf": [[3, -2.5, -3, 2.5], [3, 2.5, -3, 7.5], [3, 7.5, -3, 12.5]],
}


@pytest.mark.parametrize("name", list(GRID_MF_TYPES))
def test_grid_init_is_matlabs_formula(name):
    np.testing.assert_allclose(grid_params(name, 3, 0.0, 10.0), MATLAB_0_10_3[name], rtol=1e-15, atol=1e-15)
    for row in grid_params(name, 5, -3.0, 7.5):
        check_params(name, row)


def test_grid_init_gauss_matches_matlab_published_values():
    """sigma of MATLAB's genfis gaussmf on [0, 1] for 2, 3, 4 MFs as a MATLAB user tabulated them
    (Hamid-Nasiri/Recurrent-Fuzzy-Neural-Network, createGaussianMembershipFunction.m: 0.4247,
    0.2123, 0.1416; 4 significant digits)."""
    for m, sigma in ((2, 0.4247), (3, 0.2123), (4, 0.1416)):
        p = grid_params("gaussmf", m, 0.0, 1.0)
        assert np.all(np.round(p[:, 0], 4) == sigma)
        np.testing.assert_allclose(p[:, 1], np.linspace(0, 1, m))


def test_grid_init_properties_matlab_documents():
    x = np.linspace(-2.0, 9.0, 1001)
    tri = grid_params("trimf", 4, -2.0, 9.0)
    np.testing.assert_allclose(
        sum(MF_TYPES["trimf"].function(x, r) for r in tri), 1.0, atol=1e-12
    )  # feet at neighbours
    gauss = grid_params("gaussmf", 4, -2.0, 9.0)
    mid = (gauss[0, 1] + gauss[1, 1]) / 2  # half maximum halfway between two centres
    assert MF_TYPES["gaussmf"].function(mid, gauss[0]) == pytest.approx(0.5, rel=1e-12)
    bell = grid_params("gbellmf", 3, 0.2, 0.9)
    old = genfis1(np.array([[0.2], [0.9]]), 3)  # dsgen's genfis1 (the default trainer's start)
    np.testing.assert_array_equal(bell[:, 0], old.a[0])
    np.testing.assert_array_equal(bell[:, 2], old.e[0])


@pytest.mark.parametrize(
    "args, text",
    [
        (("sigmf", 3, 0.0, 1.0), "does not initialize sigmf"),
        (("smf", 3, 0.0, 1.0), "open to one side"),
        (("gaussmf", 1, 0.0, 1.0), "at least 2 MFs"),
        (("gaussmf", 3, 1.0, 1.0), "lo < hi"),
    ],
)
def test_grid_init_refusals(args, text):
    with pytest.raises(DsgenError, match=text):
        grid_params(*args)


def test_mixed_radix_rule_order_is_genfis_order():
    idx = grid_rule_indices([2, 3])
    assert idx.tolist() == [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]]
    assert np.array_equal(grid_rule_indices([3, 3, 3]), rule_mf_indices(3, 3))


# ------------------------------------------------------------------------------- least squares
def _data(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.uniform([0.0, -5.0], [1.0, 20.0], (n, 2))  # physical units of different scales
    t = np.sin(3 * x[:, 0]) * 0.1 * x[:, 1] + 0.02 * x[:, 1] ** 2 + 0.05 * rng.standard_normal(n)
    return x, t


def _ranges(x: np.ndarray) -> np.ndarray:
    return np.stack([x.min(axis=0), x.max(axis=0)], axis=1)


@pytest.mark.parametrize("order", ["linear", "constant"])
def test_first_order_least_squares_equals_lstsq(order):
    """Epoch 1 keeps the initial premises with the least-squares consequents: they equal
    numpy.linalg.lstsq on the design matrix [wn_r x_1, wn_r x_2, wn_r] (physical units) built
    from the NumPy float model."""
    x, t = _data(300)
    init = genfis_grid(_ranges(x), "gbellmf", 3, order)
    fit = train_grid(x, t, init, TrainOptions(epochs=1, lse_rcond=1e-9))
    w = init.rule_weights(x)
    wn = w / w.sum(axis=1, keepdims=True)
    if order == "linear":
        design = (wn[:, :, None] * np.concatenate([x, np.ones((len(x), 1))], axis=1)[:, None, :]).reshape(len(x), -1)
    else:
        design = wn
    ref = np.linalg.lstsq(design, t, rcond=None)[0].reshape(init.structure.consequent_shape)
    got = fit.params[0].consequents
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-9 * np.abs(ref).max())
    np.testing.assert_allclose(fit.train_rmse[0, 0], np.sqrt(np.mean((design @ ref.ravel() - t) ** 2)), rtol=1e-10)


def test_block_wise_training_equals_one_block():
    """Not on trimf: a trimf grid reproduces linear functions (sum_j mu_j(v) v_j = v), so with
    linear outputs some regressor columns are exactly dependent, the consequents' component
    along them is rounding noise and the premise gradient follows it (the output does not)."""
    x, t = _data(700, seed=1)
    xc, tc = _data(300, seed=2)
    init = genfis_grid(_ranges(x), ("gaussmf", "gbellmf"), (3, 2), "linear")
    opts = fit_options(epochs=6, step_size=0.05)
    one = train_grid(x, t, init, opts, x_check=xc, targets_check=tc)
    many = train_grid(x, t, init, opts, x_check=xc, targets_check=tc, chunk_rows=128)  # 6 + 3 blocks, padded
    np.testing.assert_allclose(many.train_rmse, one.train_rmse, rtol=1e-10)
    np.testing.assert_allclose(many.check_rmse, one.check_rmse, rtol=1e-10)
    np.testing.assert_allclose(many.step_size, one.step_size, rtol=1e-12)
    for a, b in zip(many.params[0].premises, one.params[0].premises):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(many.params[0].consequents, one.params[0].consequents, rtol=1e-8, atol=1e-9)
    assert one.train_rmse[0, -1] < one.train_rmse[0, 0]


def test_autodiff_reproduces_the_hand_written_gbell_trainer():
    """On the unit axis, gbell MFs and constant outputs, two networks at once with checking data,
    the general trainer follows dsgen train's trainer (hand-written gradient) epoch by epoch."""
    rng = np.random.default_rng(1)
    x = rng.random((300, 3))
    x[0], x[1] = 0.0, 1.0  # the unit range: the same min-width guard in both
    t = np.stack([np.sin(3 * x[:, 0]) * x[:, 1], (x[:, 2] > 0.5) * 1.0])
    xc = rng.random((100, 3))
    tc = np.stack([np.sin(3 * xc[:, 0]) * xc[:, 1], (xc[:, 2] > 0.5) * 1.0])
    opts = TrainOptions(epochs=25, lse_rcond=1e-7)
    old = train_batch(x, t, xc, tc, genfis1(x, 3), opts)
    new = train_grid(x, t, genfis_grid(_ranges(x), "gbellmf", 3), opts, x_check=xc, targets_check=tc)
    np.testing.assert_allclose(new.train_rmse, old.train_rmse, rtol=1e-9)
    np.testing.assert_allclose(new.check_rmse, old.check_rmse, rtol=1e-9)
    np.testing.assert_array_equal(new.step_size, old.step_size)
    assert new.best_epoch.tolist() == old.best_epoch.tolist()
    assert len(set(old.step_size[0])) > 1  # the step-size rule fired
    for k in range(2):
        prem = np.stack(new.params[k].premises)
        np.testing.assert_allclose(prem[:, :, 0], old.params[k].a, atol=1e-10)
        np.testing.assert_allclose(prem[:, :, 1], old.params[k].b, atol=1e-10)
        np.testing.assert_allclose(prem[:, :, 2], old.params[k].e, atol=1e-10)
        np.testing.assert_allclose(new.params[k].consequents, old.params[k].c, atol=1e-9)


# ------------------------------------------------------------------------------- every MF type
#: Initial MFs for the types MATLAB's grid partition does not make (open to one side).
HAND_INIT = {
    "sigmf": [[-2.0, 3.0], [0.8, 5.0], [2.0, 7.0]],
    "smf": [[0.0, 4.0], [2.0, 8.0], [6.0, 10.0]],
    "zmf": [[0.0, 4.0], [2.0, 8.0], [6.0, 10.0]],
}


@pytest.mark.parametrize("name", list(MF_TYPES))
def test_one_training_run_per_mf_type_lowers_the_rmse(name):
    rng = np.random.default_rng(5)
    x = rng.uniform(0.0, 10.0, (80, 1))
    t = np.sin(x[:, 0] / 1.5) + 0.1 * x[:, 0]
    if name in HAND_INIT:
        init = GridAnfis(GridStructure((name,), (3,)), (np.array(HAND_INIT[name]),), np.zeros(3))
    else:
        init = genfis_grid(_ranges(x), name, 3)
    fit = train_grid(x, t, init, TrainOptions(epochs=10, step_size=0.1, lse_rcond=1e-9))
    trn = fit.train_rmse[0]
    assert np.all(np.isfinite(trn)) and fit.epochs_run[0] == 10
    assert trn.min() < 0.98 * trn[0], trn
    best = fit.params[0]
    best.check()  # valid for MATLAB
    assert rmse(best, x, t) == pytest.approx(trn[fit.best_epoch[0] - 1], rel=1e-9)  # NumPy model = JAX model


def test_crossing_points_are_repaired_and_nothing_is_nan():  # the shapes of the trimf run above
    """A step as long as the input range makes trimf points cross: they are projected back
    (MATLAB's MEX would stop with 'Illegal parameters in fisTriangleMf()'), every error stays
    finite, and rows where no rule fires give 0 instead of NaN."""
    rng = np.random.default_rng(2)
    x = rng.uniform(0.0, 10.0, (80, 1))
    t = np.sin(x[:, 0] / 1.5) + 0.1 * x[:, 0]
    narrow = np.array([[0.0, 1.0, 2.0], [4.0, 5.0, 6.0], [8.0, 9.0, 10.0]])  # gaps: no rule fires there
    init = GridAnfis(GridStructure(("trimf",), (3,)), (narrow,), np.zeros(3))
    assert np.any(init.rule_weights(x).sum(axis=1) == 0)
    fit = train_grid(x, t, init, TrainOptions(epochs=10, step_size=3.0, lse_rcond=1e-9))
    assert fit.repairs[0] > 0
    assert np.all(np.isfinite(fit.train_rmse[0]))
    fit.params[0].check()
    assert np.all(np.isfinite(fit.params[0].evaluate(x)))


def test_training_refusals():
    x, t = _data(50)
    bad = GridAnfis(GridStructure(("trimf", "trimf"), (2, 2)), (np.array([[0, 1, 0.5], [0, 0.5, 1]]),) * 2, np.zeros(4))
    with pytest.raises(DsgenError, match=r"initial network 1: input 1 MF 1: trimf \[a b c\]: expected b <= c"):
        train_grid(x, t, bad)
    x2 = x.copy()
    x2[:, 1] = 3.0
    with pytest.raises(DsgenError, match="training input 2 is constant"):
        train_grid(x2, t, genfis_grid(_ranges(x), "gaussmf", 2))
    with pytest.raises(DsgenError, match="without checking targets"):
        train_grid(x, t, genfis_grid(_ranges(x), "gaussmf", 2), x_check=x)


# ------------------------------------------------------------------------------- conversions
@pytest.mark.parametrize("kind", ["gbellmf", "trapmf"])
def test_unit_axis_network_and_fis_equal_the_physical_network(kind):
    """What model.json holds (unit axes: bells a, b, e, or MFs by type) and what the .fis holds
    (physical axes, MATLAB evalfis semantics) both evaluate to the trained network."""
    x, t = _data(300, seed=4)  # the shapes of the least-squares test: its compiled epoch is reused
    fit = train_grid(x, t, genfis_grid(_ranges(x), kind, 3), TrainOptions(epochs=3, step_size=0.05))
    net = fit.params[0]
    rng = _ranges(x)
    lo, span = rng[:, 0], rng[:, 1] - rng[:, 0]
    unit = net.unit_params(lo, span)
    assert unit.is_gbell == (kind == "gbellmf")
    y = net.evaluate(x)
    np.testing.assert_allclose(unit.evaluate((x - lo) / span), y, rtol=1e-12, atol=1e-12)
    fis = net.to_fis(["a", "b"], rng, name="fit", output_name="y", output_range=(float(t.min()), float(t.max())))
    assert len(fis.rules) == 9 and [len(v.mfs) for v in fis.inputs] == [3, 3]
    fired = net.rule_weights(x).sum(axis=1) > 0
    np.testing.assert_allclose(evalfis(fis, x)[fired, 0], y[fired], rtol=1e-12, atol=1e-12)


def test_linear_fis_equals_the_network_and_its_model_file_network():
    x, t = _data(300, seed=6)
    init = genfis_grid(_ranges(x), "gbellmf", 3, "linear")
    net = train_grid(x, t, init, TrainOptions(epochs=2)).params[0]
    fis = net.to_fis(["a", "b"], _ranges(x), name="lin", output_name="y", output_range=(-1.0, 1.0))
    assert {mf.type for mf in fis.outputs[0].mfs} == {"linear"} and len(fis.outputs[0].mfs[0].params) == 3
    assert len(fis.rules) == 9
    np.testing.assert_allclose(evalfis(fis, x)[:, 0], net.evaluate(x), rtol=1e-12, atol=1e-12)
    assert net.model_file_problem() is None
    lo, span = _ranges(x)[:, 0], np.ptp(_ranges(x), axis=1)
    unit = net.unit_params(lo, span)  # first order on the unit axes (AnfisParams.p)
    assert unit.p is not None and unit.p.shape == (9, 2)
    np.testing.assert_allclose(unit.evaluate((x - lo) / span), net.evaluate(x), rtol=1e-12, atol=1e-12)
    assert GridStructure(("gaussmf",) * 2, (2, 3)).model_file_problem() is None  # a ragged grid: docs/rules.md
    assert "16 MFs on an input" in GridStructure(("gaussmf",) * 2, (2, 16)).model_file_problem()
