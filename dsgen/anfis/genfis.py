"""MATLAB ``genfis`` grid partition for every MF type it supports: the initial ANFIS.

MATLAB's grid partition (``genfis1``, and ``genfis`` with ``GridPartition``) takes each input's
training-data range ``[lo, hi]`` and ``m`` MFs, puts their centres at ``linspace(lo, hi, m)``
and derives every shape from ``a = (hi - lo) / (2 (m - 1))``, half the distance between two
centres (the toolbox's ``genparam``, Roger Jang 1994, unchanged in later releases)::

    gbellmf   [a, 2, c]
    gaussmf   [a / sqrt(2 ln 2), c]                (half maximum halfway between centres)
    gauss2mf  [s, c - 0.6 a, s, c + 0.6 a]         s = 0.4 a / sqrt(2 ln 2)
    trimf     [c - 2a, c, c + 2a]                  (feet at the neighbouring centres)
    trapmf    [c - 1.4a, c - 0.6a, c + 0.6a, c + 1.4a]
    pimf      [c - 1.4a, c - 0.6a, c + 0.6a, c + 1.4a]
    dsigmf    [k, c - a, k, c + a]                 k = 10 m / (hi - lo)
    psigmf    [k, c - a, -k, c + a]

``sigmf``, ``smf`` and ``zmf`` are open to the left or right, so MATLAB's grid partition does
not offer them ("not supported since they are either open-left or open-right"); neither does
dsgen (train them from an initial network of your own, :func:`dsgen.anfis.hybrid.train_grid`).
Every consequent starts at 0 (the first least-squares step sets them).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from dsgen.anfis.grid import GridAnfis, GridStructure
from dsgen.errors import DsgenError
from dsgen.limits import GRID_MF_TYPE_NAMES

__all__ = ["GRID_MF_TYPES", "grid_params", "genfis_grid"]

#: ``sqrt(2 ln 2)``: a Gaussian of this many sigmas is at half its maximum.
_HALF_MAX = math.sqrt(2.0 * math.log(2.0))


def _gbell(c: np.ndarray, a: float, m: int, lo: float, hi: float) -> np.ndarray:
    return np.stack([np.full(m, a), np.full(m, 2.0), c], axis=1)


def _gauss(c: np.ndarray, a: float, m: int, lo: float, hi: float) -> np.ndarray:
    return np.stack([np.full(m, a / _HALF_MAX), c], axis=1)


def _gauss2(c: np.ndarray, a: float, m: int, lo: float, hi: float) -> np.ndarray:
    s = np.full(m, 0.4 * a / _HALF_MAX)
    return np.stack([s, c - 0.6 * a, s, c + 0.6 * a], axis=1)


def _tri(c: np.ndarray, a: float, m: int, lo: float, hi: float) -> np.ndarray:
    return np.stack([c - 2.0 * a, c, c + 2.0 * a], axis=1)


def _trap(c: np.ndarray, a: float, m: int, lo: float, hi: float) -> np.ndarray:
    return np.stack([c - 1.4 * a, c - 0.6 * a, c + 0.6 * a, c + 1.4 * a], axis=1)


def _dsig(c: np.ndarray, a: float, m: int, lo: float, hi: float) -> np.ndarray:
    k = np.full(m, 10.0 / (hi - lo) * m)
    return np.stack([k, c - a, k, c + a], axis=1)


def _psig(c: np.ndarray, a: float, m: int, lo: float, hi: float) -> np.ndarray:
    k = np.full(m, 10.0 / (hi - lo) * m)
    return np.stack([k, c - a, -k, c + a], axis=1)


#: The MF types MATLAB's grid partition initializes, with its formula (module doc); the names
#: are :data:`dsgen.limits.GRID_MF_TYPE_NAMES` (what the command line offers).
GRID_MF_TYPES = dict(zip(GRID_MF_TYPE_NAMES, (_gbell, _gauss, _gauss2, _tri, _trap, _trap, _dsig, _psig), strict=True))


def grid_params(mf_type: str, n_mfs: int, lo: float, hi: float) -> np.ndarray:
    """``(m, P)``: the parameters MATLAB's grid partition gives *n_mfs* MFs of *mf_type* over
    ``[lo, hi]`` (module doc).

    Raises:
        DsgenError: a type the grid partition does not offer, ``n_mfs < 2`` (no distance between
            centres), or ``hi <= lo`` / a non-finite bound.
    """
    if mf_type not in GRID_MF_TYPES:
        raise DsgenError(
            f"MATLAB's grid partition does not initialize {mf_type} (sigmf, smf and zmf are open to one side); "
            f"it offers {', '.join(GRID_MF_TYPES)}"
        )
    if isinstance(n_mfs, bool) or not isinstance(n_mfs, (int, np.integer)) or n_mfs < 2:
        raise DsgenError(f"the grid partition needs at least 2 MFs per input, got {n_mfs!r}")
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        raise DsgenError(f"the grid partition needs a range lo < hi, got [{lo!r}, {hi!r}]")
    m = int(n_mfs)
    a = (hi - lo) / 2.0 / (m - 1)
    c = np.linspace(lo, hi, m)
    return GRID_MF_TYPES[mf_type](c, a, m, lo, hi)


def genfis_grid(
    ranges: np.ndarray, mf_types: str | Sequence[str], n_mfs: int | Sequence[int], order: str = "constant"
) -> GridAnfis:
    """The initial grid ANFIS over input *ranges* ``(n, 2)`` (each ``[min, max]`` of the
    training data), with *mf_types* and *n_mfs* per input (or one value for all) and *order*
    consequents, all 0: MATLAB ``genfis`` with ``GridPartition``.

    Raises:
        DsgenError: see :func:`grid_params` (naming the input), or sizes that do not match.
    """
    rng = np.asarray(ranges, dtype=np.float64)
    if rng.ndim != 2 or rng.shape[1] != 2 or rng.shape[0] == 0:
        raise DsgenError(f"ranges must have shape (n, 2), got {rng.shape}")
    n = rng.shape[0]
    types = (mf_types,) * n if isinstance(mf_types, str) else tuple(mf_types)
    counts = (n_mfs,) * n if isinstance(n_mfs, (int, np.integer)) else tuple(n_mfs)
    if len(types) != n or len(counts) != n:
        raise DsgenError(f"{len(types)} MF types and {len(counts)} MF counts for {n} inputs")
    premises = []
    for i in range(n):
        try:
            premises.append(grid_params(types[i], counts[i], rng[i, 0], rng[i, 1]))
        except DsgenError as exc:
            raise DsgenError(f"input {i + 1}: {exc.bare_message}") from None
    structure = GridStructure(types, tuple(int(m) for m in counts), order)
    return GridAnfis(structure, tuple(premises), np.zeros(structure.consequent_shape))
