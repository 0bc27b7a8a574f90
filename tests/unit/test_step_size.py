"""MATLAB anfis step-size rule on scripted training-error sequences."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from dsgen.anfis.jax_forward import x64
from dsgen.anfis.step_size import initial_state, step_size_schedule, update_step_size


def test_steady_decrease_raises_after_epochs_5_9_13_17() -> None:
    errors = 1.0 / np.arange(1, 21)  # strictly falling for 20 epochs
    steps = step_size_schedule(errors, 0.01, 0.9, 1.1)
    # steps[k] is the step of epoch k+1: 0.011 from epoch 6 on, i.e. "after epoch 5"
    expected = np.array([0.01] * 5 + [0.011] * 4 + [0.0121] * 4 + [0.01331] * 4 + [0.014641] * 3)
    np.testing.assert_allclose(steps, expected, rtol=0, atol=1e-15)
    changes = np.flatnonzero(np.diff(steps)) + 1  # 1-based epoch after which it changed
    assert changes.tolist() == [5, 9, 13, 17]


def test_oscillation_lowers_the_step() -> None:
    errors = np.array([1.0, 2.0] * 6)  # up, down, up, down, ...
    steps = step_size_schedule(errors, 0.01, 0.9, 1.1)
    assert np.all(steps[:5] == 0.01)
    assert steps[5] == pytest.approx(0.009, abs=1e-15)  # after epoch 5
    assert steps[9] == pytest.approx(0.0081, abs=1e-15)  # after epoch 9, not before
    assert np.all(steps[5:9] == steps[5])


def test_rules_have_independent_four_epoch_timers() -> None:
    # falling for five epochs (increase after epoch 5), then two oscillations (decrease after 9)
    errors = np.array([5.0, 4.0, 3.0, 2.0, 1.0, 2.0, 1.5, 2.5, 1.0, 1.2, 1.1])
    steps = step_size_schedule(errors, 0.01, 0.9, 1.1)
    np.testing.assert_allclose(steps[:5], 0.01, rtol=0, atol=0)
    np.testing.assert_allclose(steps[5:9], 0.011, rtol=0, atol=1e-15)
    np.testing.assert_allclose(steps[9:], 0.011 * 0.9, rtol=0, atol=1e-15)


def test_flat_or_noisy_error_keeps_the_step() -> None:
    assert np.all(step_size_schedule(np.ones(12)) == 0.01)  # equal errors: no strict change
    # falls only three epochs in a row, then rises: neither rule ever matches
    errs = np.array([4.0, 3.0, 2.0, 1.0, 1.5, 1.2, 1.1, 1.0, 1.3, 1.2])
    assert np.all(step_size_schedule(errs) == 0.01)


def test_custom_rates_are_used() -> None:
    steps = step_size_schedule(1.0 / np.arange(1, 7), 0.5, 0.5, 2.0)
    assert steps[-1] == 1.0


def test_eager_update_matches_scan() -> None:
    rng = np.random.default_rng(3)
    errors = np.cumsum(rng.normal(-0.1, 0.3, 40))
    via_scan = step_size_schedule(errors, 0.02, 0.8, 1.2)
    with x64():
        update = jax.jit(update_step_size)  # one compile; the loop runs in Python
        state = initial_state(0.02)
        eager = []
        for err in errors:
            eager.append(float(state.step))
            state = update(state, np.float64(err), 0.8, 1.2)
    np.testing.assert_array_equal(via_scan, np.array(eager))
    assert len(set(via_scan.tolist())) > 1  # the sequence does exercise the rule
