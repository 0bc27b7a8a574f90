"""ANFIS parameters: the value every later stage (model file, design spec, emitters) reads.

A zero-order Takagi-Sugeno ANFIS with ``n`` inputs and ``m`` generalized-bell membership
functions per input has ``m**n`` rules. Membership function ``j`` of input ``i``::

    mu_ij(x) = 1 / (1 + |(x - e_ij) / a_ij| ** (2 b_ij))

Rule ``r`` combines MF ``rule_mf_indices(n, m)[r, i]`` of every input ``i``; rules are
ordered with the last input varying fastest (MATLAB genfis1 order), i.e. the MF indices
are the base-``m`` digits of ``r``, most significant first. Output ``y = N / D`` with
``N = sum_r w_r c_r`` and ``D = sum_r w_r``, ``w_r = prod_i mu_{i, j_i(r)}(x_i)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Inputs and MFs per input an ANFIS may have: what the model loader accepts and the design
#: spec builds (a grid of ``m**n`` rules; the register map holds more inputs than this).
INPUTS_RANGE: tuple[int, int] = (1, 8)
MFS_RANGE: tuple[int, int] = (2, 8)


def rule_mf_indices(n_inputs: int, n_mfs: int) -> np.ndarray:
    """``(m**n, n)`` int array: the MF index of each input in each rule (last input fastest)."""
    r = np.arange(n_mfs**n_inputs)
    digits = [(r // n_mfs ** (n_inputs - 1 - i)) % n_mfs for i in range(n_inputs)]
    return np.stack(digits, axis=1).astype(np.int64)


@dataclass(frozen=True, eq=False)
class AnfisParams:
    """Parameters of one ANFIS. ``a``, ``b``, ``e``: ``(n, m)`` float64; ``c``: ``(m**n,)``."""

    a: np.ndarray
    b: np.ndarray
    e: np.ndarray
    c: np.ndarray

    def __post_init__(self) -> None:
        if self.a.ndim != 2 or self.a.shape != self.b.shape or self.a.shape != self.e.shape:
            raise ValueError("a, b, e must all have shape (n_inputs, n_mfs)")
        n, m = self.a.shape
        if self.c.shape != (m**n,):
            raise ValueError(f"c must have shape ({m**n},) for {n} inputs x {m} MFs")

    @property
    def n_inputs(self) -> int:
        return int(self.a.shape[0])

    @property
    def n_mfs(self) -> int:
        return int(self.a.shape[1])

    @property
    def n_rules(self) -> int:
        return int(self.c.shape[0])

    def membership(self, x: np.ndarray) -> np.ndarray:
        """``(N, n, m)`` membership degrees for inputs ``x`` of shape ``(N, n)`` (float64)."""
        x = np.asarray(x, dtype=np.float64)
        with np.errstate(over="ignore"):  # |z| or |z|**(2b) overflowing to inf is mu = 0, the exact limit
            z = np.abs((x[:, :, None] - self.e[None]) / self.a[None])
            return 1.0 / (1.0 + z ** (2.0 * self.b[None]))

    def rule_weights(self, x: np.ndarray) -> np.ndarray:
        """``(N, m**n)`` rule firing strengths (product AND)."""
        mu = self.membership(x)
        idx = rule_mf_indices(self.n_inputs, self.n_mfs)
        w = np.ones((mu.shape[0], self.n_rules))
        for i in range(self.n_inputs):
            w = w * mu[:, i, idx[:, i]]
        return w

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        """Floating-point output ``y = N / D`` for inputs ``x`` of shape ``(N, n)``.

        ``D`` is 0 only where every rule weight underflows (an input far from every MF); ``y``
        is 0 there, as the hardware divider's output for ``D = 0``.
        """
        w = self.rule_weights(x)
        n_sum, d_sum = w @ self.c, w.sum(axis=1)
        return np.divide(n_sum, d_sum, out=np.zeros_like(n_sum), where=d_sum > 0)

    def to_dict(self) -> dict[str, list]:
        return {k: np.asarray(getattr(self, k)).tolist() for k in ("a", "b", "e", "c")}

    @classmethod
    def from_dict(cls, d: dict) -> "AnfisParams":
        return cls(**{k: np.asarray(d[k], dtype=np.float64) for k in ("a", "b", "e", "c")})
