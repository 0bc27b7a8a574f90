"""Random seeds: one range for every seed a user can give (k-means, splits, vectors, data)."""

from __future__ import annotations

from typing import Any

import numpy as np

from dsgen.errors import DsgenError

#: Seeds accepted everywhere (numpy's and scikit-learn's 32-bit seed range).
SEED_RANGE: tuple[int, int] = (0, 2**32 - 1)


def check_seed(seed: Any, what: str = "seed") -> int:
    """*seed* as an int, or :class:`DsgenError` unless it is an integer within :data:`SEED_RANGE`."""
    lo, hi = SEED_RANGE
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not lo <= seed <= hi:
        raise DsgenError(f"{what} must be an integer in {lo}..{hi}, got {seed!r}")
    return int(seed)
