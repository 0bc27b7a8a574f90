"""MATLAB ``anfis`` step-size rule as a pure function (one epoch at a time).

After every epoch the gradient-descent step size is adapted from the history of training
errors, exactly as the Fuzzy Logic Toolbox implementation of Jang's ANFIS does it
(``anfisUpdateStepSize`` in MATLAB's ``anfis`` MEX source), with epochs indexed ``i = 0, 1, ...``
internally (the training log shows ``i + 1``):

* **increase** (``step *= increase_rate``) when the error fell in each of the last four
  epochs: ``err[i] < err[i-1] < err[i-2] < err[i-3] < err[i-4]`` (four consecutive decreases
  among the last five values);
* **decrease** (``step *= decrease_rate``) when the error oscillated twice: chronologically
  up, down, up, down over the last four changes (read newest first: down, up, down, up),
  i.e. ``err[i] < err[i-1] > err[i-2] < err[i-3] > err[i-4]``;
* each rule fires at most once every four epochs: it may fire at epoch ``i`` only if
  ``i - last >= 4`` where ``last`` is the epoch it last fired (initially 0). So a steadily
  falling error first raises the step after the fifth epoch (``i = 4``), then after epochs
  9, 13, 17, ...

The state is a small pytree (:class:`StepState`) and :func:`update_step_size` is written with
``jax.numpy`` only, so the very same function runs eagerly on scripted error sequences
(:func:`step_size_schedule`) and inside the jitted, vmapped training loop
(:mod:`dsgen.anfis.train`).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from dsgen.anfis.jax_forward import x64

#: Number of past errors the rule looks at (the current one and four before it).
HISTORY_LEN = 5
#: Minimum number of epochs between two firings of the same rule.
RULE_PERIOD = HISTORY_LEN - 1


class StepState(NamedTuple):
    """Carried state of the step-size rule (all JAX scalars / arrays).

    ``step``: the step size the *next* epoch uses. ``errors``: the last five training errors,
    oldest first (``+inf`` before they exist). ``epoch``: 0-based index of the next epoch.
    ``last_increase`` / ``last_decrease``: epoch index at which each rule last fired (0 at start,
    as MATLAB initializes them).
    """

    step: jax.Array
    errors: jax.Array
    epoch: jax.Array
    last_increase: jax.Array
    last_decrease: jax.Array


def initial_state(step_size: float) -> StepState:
    """The rule's state before the first epoch, with initial step *step_size*.

    Plain NumPy values (JAX accepts them as pytree leaves; building them costs no JAX dispatch).
    """
    return StepState(
        step=np.float64(step_size),
        errors=np.full((HISTORY_LEN,), np.inf, dtype=np.float64),
        epoch=np.int64(0),
        last_increase=np.int64(0),
        last_decrease=np.int64(0),
    )


def update_step_size(state: StepState, error: jax.Array, decrease_rate: float, increase_rate: float) -> StepState:
    """Record the training *error* of epoch ``state.epoch`` and adapt the step for the next one.

    Pure (no side effects), ``jax.numpy`` only: usable eagerly, under ``jit``, ``vmap`` and
    ``lax.scan``. Returns the new state; ``new.step`` is the step size of the next epoch.
    """
    e = jnp.concatenate([state.errors[1:], jnp.reshape(error, (1,))])  # e[4] is the newest
    i = state.epoch
    falling = (e[4] < e[3]) & (e[3] < e[2]) & (e[2] < e[1]) & (e[1] < e[0])
    oscillating = (e[4] < e[3]) & (e[3] > e[2]) & (e[2] < e[1]) & (e[1] > e[0])
    dec = oscillating & (i - state.last_decrease >= RULE_PERIOD)
    inc = falling & (i - state.last_increase >= RULE_PERIOD)
    step = state.step * jnp.where(dec, decrease_rate, 1.0) * jnp.where(inc, increase_rate, 1.0)
    return StepState(
        step=step,
        errors=e,
        epoch=i + 1,
        last_increase=jnp.where(inc, i, state.last_increase),
        last_decrease=jnp.where(dec, i, state.last_decrease),
    )


def step_size_schedule(
    errors: np.ndarray, step_size: float = 0.01, decrease_rate: float = 0.9, increase_rate: float = 1.1
) -> np.ndarray:
    """Step size used in each epoch for a scripted sequence of training *errors*.

    Element ``k`` is the step size of epoch ``k + 1`` (the one that produced ``errors[k]``),
    as MATLAB's ``stepSize`` output reports it. Runs :func:`update_step_size` in a
    ``lax.scan``, the same code path as training.
    """
    errs = np.asarray(errors, dtype=np.float64)
    if errs.ndim != 1:
        raise ValueError("errors must be a 1-D sequence")
    with x64():
        return np.asarray(_schedule(errs, np.float64(step_size), np.float64(decrease_rate), np.float64(increase_rate)))


@jax.jit
def _schedule(errors: jax.Array, step_size: jax.Array, decrease_rate: jax.Array, increase_rate: jax.Array) -> jax.Array:
    def body(state: StepState, err: jax.Array) -> tuple[StepState, jax.Array]:
        return update_step_size(state, err, decrease_rate, increase_rate), state.step

    _, steps = jax.lax.scan(body, initial_state(0.0)._replace(step=step_size), errors)
    return steps
