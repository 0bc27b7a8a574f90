"""Subtractive clustering (MATLAB subclust) and the genfis2 network it initializes.

Octave's fuzzy-logic-toolkit (0.4.6) has neither subclust nor genfis2, so the centres are
checked by hand on small data sets (the first centre is the point of highest potential, the
accept / reject / distance rule) and against a literal, loop-by-loop transcription of MATLAB's
subclust.m below; the genfis2 network against MATLAB's formulas (sigma = r (max - min) /
sqrt(8), rule k uses MF k of every input, consequents = muMatrix \\ Xout). The .fis of a
trained subclust network is evaluated by Octave in test_anfis_fit_octave.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dsgen.anfis.fit import FitData, fit_options, fit_table
from dsgen.anfis.grid import GridStructure
from dsgen.anfis.subclust import genfis2, subclust
from dsgen.errors import DsgenError
from dsgen.limits import MFS_RANGE


def matlab_subclust(x: np.ndarray, radii: float, squash=1.25, accept=0.5, reject=0.15):
    """MATLAB's subclust.m, loop for loop (the reference; data bounds from the data)."""
    n, d = x.shape
    r = np.full(d, radii)
    lo, hi = x.min(axis=0), x.max(axis=0)
    u = (x - lo) / (hi - lo)
    pot = np.array([np.sum(np.exp(-4.0 * np.sum(((u[i] - u) / r) ** 2, axis=1))) for i in range(n)])
    ref = pot.max()
    idx = int(np.argmax(pot))
    maxpot = ref
    centers: list[np.ndarray] = []
    find_more = 1
    while find_more and maxpot:
        find_more = 0
        point = u[idx]
        ratio = maxpot / ref
        if ratio > accept:
            find_more = 1
        elif ratio > reject:
            min_dist_sq = -1.0
            for c in centers:
                s = float(np.sum(((point - c) / r) ** 2))
                if min_dist_sq < 0 or s < min_dist_sq:
                    min_dist_sq = s
            find_more = 1 if ratio + math.sqrt(min_dist_sq) >= 1 else 2
        if find_more == 1:
            centers.append(point.copy())
            pot = pot - maxpot * np.exp(-4.0 * np.sum(((point - u) / (squash * r)) ** 2, axis=1))
            pot[pot < 0] = 0
        elif find_more == 2:
            pot[idx] = 0
        if find_more:
            idx = int(np.argmax(pot))
            maxpot = pot[idx]
    return np.array(centers) * (hi - lo) + lo, r * (hi - lo) / math.sqrt(8.0)


def test_two_groups_give_their_two_points_highest_first():
    """[0 0 0 1 1]: P(0) = 3 + 2 e^-16 > P(1) = 2 + 3 e^-16, so 0 is the first centre; after the
    deduction P_ref e^(-4 (1 / 0.625)^2) the point 1 keeps ~2 / 3 of P_ref > 0.5 and is accepted;
    then every potential is 0."""
    cl = subclust(np.array([[0.0], [0.0], [0.0], [1.0], [1.0]]), 0.5)
    np.testing.assert_array_equal(cl.centers, [[0.0], [1.0]])
    assert cl.potentials[0] == pytest.approx(3 + 2 * math.exp(-16))
    ref = 3 + 2 * math.exp(-16)
    assert cl.potentials[1] == pytest.approx(2 + 3 * math.exp(-16) - ref * math.exp(-4 * 1.6**2), rel=1e-14)
    assert cl.sigmas == pytest.approx([0.5 / math.sqrt(8.0)])


def test_middle_ratio_candidate_is_accepted_only_far_from_the_centres():
    """10 points at 0 and 4 at p on [0, 1] (xBounds), radius 0.5. p = 0.3: the candidate keeps
    (4 + 10 e^-1.44 - P_ref e^-4 (0.3/0.625)^2) / P_ref = 0.184 of P_ref, between reject 0.15 and
    accept 0.5, and is 0.6 radii from the centre: 0.184 + 0.6 < 1, refused. p = 0.9: ratio
    ~0.365, 1.8 radii away: accepted."""
    bounds = np.array([[0.0, 1.0]])
    for p, expect in ((0.3, [[0.0]]), (0.9, [[0.0], [0.9]])):
        x = np.array([[0.0]] * 10 + [[p]] * 4)
        cl = subclust(x, 0.5, bounds=bounds)
        np.testing.assert_allclose(cl.centers, expect, atol=1e-15)
    ref = 10 + 4 * math.exp(-4 * 0.36)
    ratio = (4 + 10 * math.exp(-4 * 0.36) - ref * math.exp(-4 * (0.3 / 0.625) ** 2)) / ref
    assert 0.15 < ratio < 0.5 and ratio + 0.6 < 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_centres_equal_a_transcription_of_matlabs_subclust(seed):
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.normal(c, 0.08, (40, 3)) for c in rng.uniform(0, 1, (4, 3))]) * [1.0, 50.0, 0.01]
    for radius in (0.3, 0.5):
        ours = subclust(x, radius)
        centres, sigmas = matlab_subclust(x, radius)
        np.testing.assert_allclose(ours.centers, centres, rtol=1e-12, atol=1e-12 * np.abs(x).max())
        np.testing.assert_allclose(ours.sigmas, sigmas, rtol=1e-15)
        # the first centre is a data point (the one of highest potential), to the scaling's rounding
        assert np.min(np.max(np.abs(x - ours.centers[0]) / np.ptp(x, axis=0), axis=1)) < 1e-15


def test_per_dimension_radii_and_bad_options():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, (60, 2))
    wide = subclust(x, [2.0, 2.0]).centers.shape[0]
    narrow = subclust(x, [0.2, 0.2]).centers.shape[0]
    assert wide < narrow
    with pytest.raises(DsgenError, match="3 radii for 2"):
        subclust(x, [0.5, 0.5, 0.5])
    with pytest.raises(DsgenError, match="> 0"):
        subclust(x, 0.0)
    with pytest.raises(DsgenError, match="column 2 has no range"):
        subclust(np.column_stack([x[:, 0], np.ones(60)]), 0.5)


def test_genfis2_network_is_matlabs():
    rng = np.random.default_rng(4)
    x = rng.uniform([0.0, -5.0], [1.0, 5.0], (150, 2))
    t = np.sin(3 * x[:, 0]) + 0.1 * x[:, 1]
    net, cl = genfis2(x, t, 0.5)
    k = cl.centers.shape[0]
    s = net.structure
    assert s == GridStructure.scattered(("gaussmf", "gaussmf"), k, "linear") and not s.is_grid
    assert s.n_rules == k and s.counts == (k, k)
    span = np.ptp(np.column_stack([x, t]), axis=0)
    for i in range(2):
        np.testing.assert_allclose(net.premises[i][:, 0], 0.5 * span[i] / math.sqrt(8.0), rtol=1e-15)
        np.testing.assert_array_equal(net.premises[i][:, 1], cl.centers[:, i])
    # MATLAB genfis2: mu_k = exp(-sum_j ((x_j - c_kj) / (sqrt 2 sigma_j))^2), rows [x mu, mu] / sum mu
    mu = np.exp(-np.sum(((x[:, None, :] - cl.centers[None, :, :2]) / (math.sqrt(2) * cl.sigmas[:2])) ** 2, axis=2))
    a = np.concatenate([x[:, None, :] * mu[:, :, None], mu[:, :, None]], axis=2).reshape(len(x), -1)
    a /= mu.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(net.consequents.reshape(-1), np.linalg.lstsq(a, t, rcond=None)[0], rtol=1e-8)
    np.testing.assert_allclose(net.rule_weights(x), mu, rtol=1e-12)


def test_subclust_fit_trains_the_scattered_rules_and_lowers_the_rmse():
    rng = np.random.default_rng(5)
    x = rng.uniform(-1, 1, (300, 3))
    t = np.sin(2 * x[:, 0]) * x[:, 1] + 0.3 * x[:, 2]
    data = FitData(x, t, ("a", "b", "c"), "y")
    top = MFS_RANGE[1]  # docs/rules.md: a rule list holds 1..15 MFs per input
    assert GridStructure.scattered(("gaussmf",) * 3, top, "constant").model_file_problem() is None
    assert f"{top + 1} clusters" in GridStructure.scattered(("gaussmf",) * 3, top + 1, "constant").model_file_problem()
    res = fit_table(data, "gaussmf", 1, "linear", fit_options(epochs=6), init="subclust", radius=0.5)
    trn = res.fit.train_rmse[0]
    assert trn[-1] < trn[0] and np.all(np.isfinite(trn))
    net = res.network
    assert not net.structure.is_grid
    assert "16 clusters" in str(res.model_problem())  # first order is held; too many clusters are not
    np.testing.assert_allclose(net.rule_weights(x), np.prod(np.stack(net.membership(x)), axis=0), rtol=1e-13)
    r = net.evaluate(x) - t
    assert math.sqrt(np.mean(r * r)) == pytest.approx(res.train_rmse, rel=1e-9)
    fis = res.fis("sc")
    assert len(fis.rules) == net.structure.n_rules
    assert all(rule.antecedent == (k + 1,) * 3 for k, rule in enumerate(fis.rules))
    with pytest.raises(DsgenError, match="gaussmf"):
        fit_table(data, "gbellmf", 1, "linear", init="subclust")
