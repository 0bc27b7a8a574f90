"""Hybrid ANFIS training (LSE + normalized gradient step), the one-vs-rest classifier, plots."""

from __future__ import annotations

import json

import jax
import numpy as np
import pytest

from dsgen.anfis import jax_forward as jf
from dsgen.anfis.classifier import (
    ClassifierFit,
    accuracy,
    classify,
    confusion_matrix,
    one_vs_rest_targets,
    per_class_accuracy,
    split_indices,
    train_classifier,
)
from dsgen.anfis.init import genfis1
from dsgen.anfis.params import AnfisParams
from dsgen.anfis.step_size import step_size_schedule
from dsgen.anfis.train import (
    BatchFit,
    TrainingHistory,
    TrainOptions,
    apply_guards,
    solve_consequents,
    train_anfis,
)
from dsgen.errors import DsgenError, ModelFileError
from dsgen.io_util import dumps_json

#: Cluster centres and sizes of the synthetic blobs (like the paper's 176 segments: the
#: paper's test split has 6 / 27 / 11 segments per cluster, i.e. 1/4 of these sizes).
BLOB_CENTRES = np.array([[0.2, 0.7, 0.6], [0.8, 0.1, 0.1], [0.45, 0.35, 0.3]])
BLOB_SIZES = (24, 108, 44)
BLOB_SD = 0.08


def blobs(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Three well-separated-ish Gaussian clusters in [0,1]^3 (176 points), labels 1..3."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.normal(c, BLOB_SD, (n, 3)) for c, n in zip(BLOB_CENTRES, BLOB_SIZES)])
    labels = np.repeat(np.arange(1, 4), BLOB_SIZES)
    return np.clip(x, 0.0, 1.0), labels


@pytest.fixture(scope="module")
def data() -> dict[str, np.ndarray]:
    x, labels = blobs(0)
    tr, te = split_indices(labels, seed=0)
    return {"x": x, "labels": labels, "tr": tr, "te": te}


@pytest.fixture(scope="module")
def fit(data: dict[str, np.ndarray]) -> ClassifierFit:
    x, lab, tr, te = data["x"], data["labels"], data["tr"], data["te"]
    return train_classifier(x[tr], lab[tr], x[te], lab[te])


def _random_anfis(rng: np.random.Generator, n: int, m: int) -> AnfisParams:
    return AnfisParams(
        a=rng.uniform(0.15, 0.4, (n, m)), b=rng.uniform(1.0, 3.0, (n, m)), e=rng.random((n, m)), c=rng.normal(size=m**n)
    )


_solve = jax.jit(solve_consequents)
_norm_firing = jax.jit(jf.normalized_firing)


# ---------------------------------------------------------------------------------------------
# LSE
# ---------------------------------------------------------------------------------------------

#: A small ridge threshold: these two tests check the solver itself (exactness, ridge only on
#: rank deficiency); the default ``lse_rcond`` regularizes more (see TrainOptions).
SOLVER_RCOND = 1e-4


def test_lse_recovers_known_consequents() -> None:
    rng = np.random.default_rng(11)
    p = _random_anfis(rng, 3, 3)
    x = rng.random((200, 3))
    t = p.evaluate(x)
    with jf.x64():
        wn = _norm_firing(p.a, p.b, p.e, x)
        c = np.asarray(_solve(wn, t, SOLVER_RCOND))
    np.testing.assert_allclose(c, p.c, rtol=0, atol=1e-9)


def test_lse_ridge_only_on_rank_deficiency() -> None:
    rng = np.random.default_rng(12)
    x = rng.random((60, 1))
    # two identical MFs -> two identical regressor columns: exactly rank deficient
    a = np.array([[0.3, 0.3, 0.3]])
    b = np.full((1, 3), 2.0)
    e = np.array([[0.0, 1.0, 1.0]])
    c_true = np.array([1.0, 4.0, 4.0])
    t = AnfisParams(a=a, b=b, e=e, c=c_true).evaluate(x)
    with jf.x64():
        wn = np.asarray(_norm_firing(a, b, e, x))
        c = np.asarray(_solve(wn, t, SOLVER_RCOND))
    assert np.all(np.isfinite(c))
    assert c[1] == pytest.approx(c[2], abs=1e-6)  # split evenly between the duplicates
    np.testing.assert_allclose(wn @ c, t, atol=1e-6)  # still fits the data
    assert np.abs(c).max() < 10


def test_default_ridge_keeps_consequents_bounded_where_rules_hardly_fire() -> None:
    rng = np.random.default_rng(13)
    x = rng.random((40, 3)) * 0.5  # data in one corner: most of the 27 rules hardly fire
    t = (x[:, 0] < 0.25).astype(float)
    p = _random_anfis(rng, 3, 3)
    with jf.x64():
        wn = _norm_firing(p.a, p.b, p.e, x)
        loose = np.asarray(_solve(wn, t, 1e-6))
        default = np.asarray(_solve(wn, t, TrainOptions().lse_rcond))
    assert np.abs(default).max() < 10 < np.abs(loose).max()


#: One shape for the small single-network runs below (they share one compilation).
SMALL_N, SMALL_EPOCHS = 60, 20


def _small_problem(seed: int) -> tuple[AnfisParams, np.ndarray]:
    rng = np.random.default_rng(seed)
    return _random_anfis(rng, 2, 3), rng.random((SMALL_N, 2))


def test_training_stops_at_error_goal_with_exact_consequents() -> None:
    p, x = _small_problem(13)
    t = p.evaluate(x)
    fit = train_anfis(x, t, x, t, initial=p, options=TrainOptions(epochs=SMALL_EPOCHS, error_goal=1e-9))
    assert fit.epochs_run.tolist() == [1]
    assert fit.best_epoch.tolist() == [1]
    np.testing.assert_allclose(fit.params[0].c, p.c, atol=1e-9)
    np.testing.assert_array_equal(fit.params[0].a, p.a)  # no backward pass after the goal
    assert fit.train_rmse[0, 0] < 1e-9
    assert np.all(np.isnan(fit.train_rmse[0, 1:]))
    d = fit.history_dict()
    assert len(d["train_rmse"][0]) == 1 and d["epochs"] == SMALL_EPOCHS


def test_premise_change_has_length_step() -> None:
    p, x = _small_problem(14)
    t = np.sin(4 * x[:, 0]) * x[:, 1]
    init = AnfisParams(a=p.a, b=p.b, e=p.e, c=np.zeros_like(p.c))
    opts = TrainOptions(epochs=SMALL_EPOCHS, step_size=0.05)
    free = train_anfis(x, t, x, t, initial=init, options=opts)
    assert free.train_rmse[0, 1] < free.train_rmse[0, 0]
    # stop after epoch 2; checking data = training data, so epoch 2 is the best one and its
    # premises are exactly one normalized gradient step (length 0.05) from the start
    goal = 0.5 * (free.train_rmse[0, 0] + free.train_rmse[0, 1])
    two = train_anfis(
        x, t, x, t, initial=init, options=TrainOptions(epochs=SMALL_EPOCHS, step_size=0.05, error_goal=goal)
    )
    assert two.epochs_run.tolist() == [2] and two.best_epoch.tolist() == [2]
    q = two.params[0]
    moved = np.sqrt(sum(np.sum((getattr(q, n) - getattr(init, n)) ** 2) for n in "abe"))
    assert moved == pytest.approx(0.05, rel=1e-9)


def test_divergence_raises() -> None:
    p, x = _small_problem(5)
    t = 1e200 * np.random.default_rng(5).random(SMALL_N)  # squared residuals overflow to inf
    with pytest.raises(DsgenError, match="diverged at epoch 1"):
        train_anfis(x, t, x, t, initial=p, options=TrainOptions(epochs=SMALL_EPOCHS))


# ---------------------------------------------------------------------------------------------
# the classifier on blobs
# ---------------------------------------------------------------------------------------------


def test_classifier_accuracy_on_blobs(fit: ClassifierFit, data: dict[str, np.ndarray]) -> None:
    x, lab, te = data["x"], data["labels"], data["te"]
    pred, out = fit.classify(x[te])
    assert out.shape == (te.size, 3)
    cm = confusion_matrix(lab[te], pred, 3)
    assert cm.sum() == te.size
    assert accuracy(cm) >= 0.95
    assert np.all(per_class_accuracy(cm) >= 0.85)
    train_pred, _ = fit.classify(x[data["tr"]])
    assert accuracy(confusion_matrix(lab[data["tr"]], train_pred, 3)) >= 0.97


def test_fit_shapes_and_best_epoch_bookkeeping(fit: ClassifierFit, data: dict[str, np.ndarray]) -> None:
    n_epochs = TrainOptions().epochs
    assert fit.train_rmse.shape == fit.check_rmse.shape == fit.step_size.shape == (3, n_epochs)
    assert fit.epochs_run.tolist() == [n_epochs] * 3
    assert len(fit.params) == len(fit.initial) == 3
    x, lab, te = data["x"], data["labels"], data["te"]
    targets = one_vs_rest_targets(lab[te], 3)
    for k in range(3):
        best = int(fit.best_epoch[k])
        assert best == int(np.argmin(fit.check_rmse[k])) + 1  # first minimum
        rmse = np.sqrt(np.mean((fit.params[k].evaluate(x[te]) - targets[k]) ** 2))
        assert rmse == pytest.approx(fit.check_rmse[k, best - 1], rel=1e-9)
        assert np.all(fit.initial[k].c == 0)
    # the training error falls overall
    assert np.all(fit.train_rmse[:, -1] < fit.train_rmse[:, 0])


def test_step_history_follows_the_pure_rule(fit: ClassifierFit) -> None:
    for k in range(3):
        expected = step_size_schedule(fit.train_rmse[k], 0.01, 0.9, 1.1)
        np.testing.assert_allclose(fit.step_size[k], expected, rtol=1e-15, atol=0)
    assert len(np.unique(fit.step_size)) > 1


def test_vmapped_batch_equals_separate_training(fit: ClassifierFit, data: dict[str, np.ndarray]) -> None:
    x, lab, tr, te = data["x"], data["labels"], data["tr"], data["te"]
    init = genfis1(x[tr])
    for k in (1, 3):
        y = (lab == k).astype(float)
        single = train_anfis(x[tr], y[tr], x[te], y[te], initial=init)
        # same computation; batched and unbatched XLA kernels may round differently
        np.testing.assert_allclose(single.train_rmse[0], fit.train_rmse[k - 1], rtol=1e-7)
        np.testing.assert_allclose(single.params[0].evaluate(x), fit.params[k - 1].evaluate(x), rtol=0, atol=1e-7)
        assert single.best_epoch[0] == fit.best_epoch[k - 1]


def test_training_is_deterministic(fit: ClassifierFit, data: dict[str, np.ndarray]) -> None:
    x, lab, tr, te = data["x"], data["labels"], data["tr"], data["te"]
    again = train_classifier(x[tr], lab[tr], x[te], lab[te])
    for name in ("train_rmse", "check_rmse", "step_size", "best_epoch", "epochs_run"):
        np.testing.assert_array_equal(getattr(again, name), getattr(fit, name))
    for p, q in zip(again.params, fit.params):
        for name in "abec":
            np.testing.assert_array_equal(getattr(p, name), getattr(q, name))
    assert dumps_json(again.to_dict()) == dumps_json(fit.to_dict())


def test_progress_reports_every_tenth(data: dict[str, np.ndarray]) -> None:
    x, lab, tr, te = data["x"], data["labels"], data["tr"], data["te"]
    lines: list[str] = []
    train_classifier(x[tr], lab[tr], x[te], lab[te], progress=lines.append)
    n_epochs = TrainOptions().epochs
    assert len(lines) == 10
    assert lines[0].startswith(f"epoch {n_epochs // 10}/{n_epochs} train rmse ")
    assert lines[-1].startswith(f"epoch {n_epochs}/{n_epochs} train rmse ")
    assert len(lines[-1].split("check rmse ")[1].split()) == 3


def test_x64_flag_restored_after_training(fit: ClassifierFit) -> None:
    assert fit.params[0].c.dtype == np.float64
    assert not jax.config.jax_enable_x64


def test_guards() -> None:
    with jf.x64():
        a, b = apply_guards(np.array([1e-9, -1e-9, 0.0, -0.5, 0.3]), np.array([-3.0, 0.0, 1e-4, 2.0, 0.5]), 1e-3, 0.01)
    np.testing.assert_array_equal(np.asarray(a), [1e-3, -1e-3, 1e-3, -0.5, 0.3])
    np.testing.assert_array_equal(np.asarray(b), [0.01, 0.01, 0.01, 2.0, 0.5])


def test_guards_hold_after_large_steps(data: dict[str, np.ndarray]) -> None:
    x, lab, tr, te = data["x"], data["labels"], data["tr"], data["te"]
    opts = TrainOptions(step_size=1.0, min_width=0.05, min_slope=0.5)
    f = train_classifier(x[tr], lab[tr], x[te], lab[te], options=opts)
    for p in f.params:
        assert np.all(np.abs(p.a) >= 0.05) and np.all(p.b >= 0.5)


@pytest.mark.parametrize(
    "mutate,match",
    [
        (lambda d: d.update(x_train=np.where(d["x_train"] > 0.9, np.nan, d["x_train"])), "NaN"),
        (lambda d: d.update(labels_train=d["labels_train"] + 1), "not a cluster number"),
        (
            lambda d: d.update(labels_train=np.where(d["labels_train"] == 1, 2, d["labels_train"])),
            "cluster.* 1 have no training samples",
        ),
        (lambda d: d.update(x_check=d["x_check"][:, :2]), "inputs"),
        (lambda d: d.update(labels_check=d["labels_check"][:-1]), "checking labels"),
    ],
)
def test_bad_classifier_input(data: dict[str, np.ndarray], mutate, match: str) -> None:
    x, lab, tr, te = data["x"], data["labels"], data["tr"], data["te"]
    args = {"x_train": x[tr], "labels_train": lab[tr], "x_check": x[te], "labels_check": lab[te]}
    mutate(args)
    with pytest.raises(DsgenError, match=match):
        train_classifier(**args)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"epochs": 0},
        {"epochs": 2.5},
        {"step_size": 0.0},
        {"decrease_rate": 1.0},
        {"increase_rate": 0.9},
        {"error_goal": -1.0},
        {"min_width": float("nan")},
        {"lse_rcond": 1.0},
    ],
)
def test_bad_options(kwargs: dict) -> None:
    with pytest.raises(DsgenError, match="epochs|training option"):
        TrainOptions(**kwargs)


# ---------------------------------------------------------------------------------------------
# split, confusion matrix, classify
# ---------------------------------------------------------------------------------------------


def test_split_is_stratified_sorted_and_seeded() -> None:
    _, labels = blobs(0)
    tr, te = split_indices(labels, seed=0)
    assert te.size == 44 and tr.size == 132
    assert np.all(np.diff(tr) > 0) and np.all(np.diff(te) > 0)
    assert np.intersect1d(tr, te).size == 0 and np.union1d(tr, te).size == labels.size
    assert np.bincount(labels[te]).tolist() == [0, 6, 27, 11]  # the paper's test counts
    tr2, te2 = split_indices(labels, seed=0)
    np.testing.assert_array_equal(te, te2)
    _, te3 = split_indices(labels, seed=1)
    assert not np.array_equal(te, te3)
    assert np.bincount(labels[te3]).tolist() == [0, 6, 27, 11]


def test_split_keeps_a_training_sample_and_rejects_bad_fraction() -> None:
    labels = np.array([1, 2, 2, 2, 2, 3, 3, 3])
    tr, te = split_indices(labels, seed=0, test_fraction=0.5)
    assert 1 in labels[tr]
    with pytest.raises(DsgenError, match="test_fraction"):
        split_indices(labels, seed=0, test_fraction=1.0)


def test_confusion_matrix_and_accuracies() -> None:
    true = np.array([1, 1, 2, 2, 2, 3, 3, 3, 3, 3, 3])
    pred = np.array([1, 1, 2, 2, 2, 1, 2, 3, 3, 3, 3])
    cm = confusion_matrix(true, pred, 3)
    assert cm.tolist() == [[2, 0, 0], [0, 3, 0], [1, 1, 4]]  # rows actual, cols identified
    assert accuracy(cm) == pytest.approx(9 / 11)
    np.testing.assert_allclose(per_class_accuracy(cm), [1.0, 1.0, 4 / 6])
    with pytest.raises(DsgenError, match="not a cluster number"):
        confusion_matrix(true, pred + 1, 3)


def test_classify_ties_go_to_the_lowest_class() -> None:
    n, m = 1, 2
    same = AnfisParams(a=np.full((n, m), 0.5), b=np.full((n, m), 2.0), e=np.array([[0.0, 1.0]]), c=np.array([1.0, 0.0]))
    higher = AnfisParams(a=same.a, b=same.b, e=same.e, c=np.array([0.0, 1.0]))
    cls, out = classify((same, same, higher), np.array([[0.0], [1.0]]))
    assert cls.tolist() == [1, 3]
    assert out[0, 0] == out[0, 1]


# ---------------------------------------------------------------------------------------------
# serialization
# ---------------------------------------------------------------------------------------------


def test_fit_round_trips_through_json(fit: ClassifierFit) -> None:
    text = dumps_json(fit.to_dict())
    back = ClassifierFit.from_dict(json.loads(text))
    assert isinstance(back, ClassifierFit)
    assert dumps_json(back.to_dict()) == text
    np.testing.assert_array_equal(back.check_rmse, fit.check_rmse)
    hist = TrainingHistory.from_dict(json.loads(dumps_json(fit.history_dict())))
    np.testing.assert_array_equal(hist.step_size, fit.step_size)
    assert hist.epochs == fit.options.epochs


@pytest.mark.parametrize(
    "breaker,match",
    [
        (lambda d: d.pop("check_rmse"), "lacks check_rmse"),
        (lambda d: d["train_rmse"][0].pop(), r"train_rmse\[0\] must have"),
        (lambda d: d.update(best_epoch=[0, 1, 1]), "out of range"),
        (lambda d: d["options"].update(bogus=1), "unknown training option"),
        (lambda d: d.update(epochs=d["epochs"] + 1), "epochs"),
    ],
)
def test_malformed_fit_dict(fit: ClassifierFit, breaker, match: str) -> None:
    d = json.loads(dumps_json(fit.to_dict()))
    breaker(d)
    with pytest.raises(ModelFileError, match=match):
        BatchFit.from_dict(d)


# ---------------------------------------------------------------------------------------------
# plots
# ---------------------------------------------------------------------------------------------


def test_training_plots_are_written_and_byte_stable(fit: ClassifierFit, data: dict[str, np.ndarray], tmp_path) -> None:
    from dsgen.plots import training as tp

    x, lab, tr = data["x"], data["labels"], data["tr"]
    names = ["THW_RMS", "TETH", "TITH"]
    jobs = {
        "mfs": lambda p: tp.plot_membership_functions(fit.initial, fit.params, names, p),
        "curves": lambda p: tp.plot_training_curves(fit, p),
        "response": lambda p: tp.plot_anfis_response(fit.params, x[tr], lab[tr], names, p),
    }
    for name, job in jobs.items():
        job(tmp_path / f"{name}.png")
        data_bytes = (tmp_path / f"{name}.png").read_bytes()
        assert data_bytes[:8] == b"\x89PNG\r\n\x1a\n" and len(data_bytes) > 5000
    jobs["curves"](tmp_path / "again.png")
    assert (tmp_path / "again.png").read_bytes() == (tmp_path / "curves.png").read_bytes()
