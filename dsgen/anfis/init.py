"""Initial ANFIS parameters: MATLAB ``genfis1`` grid partition with gbell MFs."""

from __future__ import annotations

import numpy as np

from dsgen.anfis.params import AnfisParams
from dsgen.errors import DsgenError

#: Initial bell slope ``b`` of every MF (MATLAB genfis1 for ``gbellmf``).
GENFIS1_SLOPE = 2.0


def data_ranges(x: np.ndarray) -> np.ndarray:
    """``(n, 2)`` per-input ``[min, max]`` of data ``x`` ``(N, n)``."""
    x = np.asarray(x, dtype=np.float64)
    return np.stack([x.min(axis=0), x.max(axis=0)], axis=1)


def genfis1(x: np.ndarray, n_mfs: int = 3, ranges: np.ndarray | None = None) -> AnfisParams:
    """Grid-partition initial ANFIS for inputs ``x`` ``(N, n)``, as MATLAB ``genfis1``.

    Per input ``i`` over ``[lo, hi]`` (the data range, or ``ranges[i]`` when given):
    centres ``e = linspace(lo, hi, m)``, width ``a = (hi - lo) / (2 (m - 1))``, slope
    ``b = 2``; all ``m**n`` consequents 0. Rules follow :func:`rule_mf_indices` (last input
    fastest), as genfis1 enumerates them.

    Raises :class:`DsgenError` for ``n_mfs < 2``, non-finite data, or an input whose range is
    empty (``hi <= lo``: every MF would have zero width).
    """
    if isinstance(n_mfs, bool) or not isinstance(n_mfs, (int, np.integer)) or n_mfs < 2:
        raise DsgenError(f"n_mfs must be an integer >= 2, got {n_mfs!r}")
    m = int(n_mfs)
    if ranges is None:
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[0] == 0 or x.shape[1] == 0:
            raise DsgenError(f"inputs must be a non-empty (N, n) array, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise DsgenError("inputs contain NaN or infinite values")
        rng = data_ranges(x)
    else:
        rng = np.asarray(ranges, dtype=np.float64)
        if rng.ndim != 2 or rng.shape[1] != 2 or rng.shape[0] == 0:
            raise DsgenError(f"ranges must have shape (n, 2), got {rng.shape}")
        if not np.all(np.isfinite(rng)):
            raise DsgenError("ranges contain NaN or infinite values")
    lo, hi = rng[:, 0], rng[:, 1]
    empty = np.flatnonzero(hi <= lo)
    if empty.size:
        i = int(empty[0])
        raise DsgenError(
            f"input {i + 1} has an empty range [{lo[i]!r}, {hi[i]!r}]; genfis1 needs hi > lo (give explicit ranges)"
        )
    n = rng.shape[0]
    e = np.stack([np.linspace(lo[i], hi[i], m) for i in range(n)])
    a = np.repeat(((hi - lo) / (2.0 * (m - 1)))[:, None], m, axis=1)
    b = np.full((n, m), GENFIS1_SLOPE)
    return AnfisParams(a=a, b=b, e=e, c=np.zeros(m**n))
