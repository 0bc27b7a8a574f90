"""Fixtures shared by the unit and simulation tests."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest


def write_small_model(path: Path) -> Path:
    """A valid model.json of three trained-like 2-input x 3-MF ANFIS (fast to emit and simulate)."""
    from dsgen.fidelity import trained_like_cores
    from dsgen.model_file import SCHEMA, SCHEMA_VERSION, save_model

    cores = trained_like_cores(n_inputs=2, n_mfs=3, n_cores=3, seed=5)
    save_model({
        "schema": SCHEMA, "schema_version": SCHEMA_VERSION, "dsgen_version": "0.1.0",
        "features": {"names": ["thw_rms", "tith"], "norm_lo": [0.0, 0.0], "norm_hi": [3.0, 1.0],
                     "thw_star_s": 1.5, "premises": {}},
        "anfis": {"n_inputs": 2, "n_mfs": 3, "clusters": [c.to_dict() for c in cores]},
        "planes": [{"coefficients": [0.5, 0.8, -0.3], "min_thw_s": 1.0, "points": []} for _ in cores],
    }, path)
    return path


@pytest.fixture
def small_model() -> Callable[[Path], Path]:
    """``small_model(path)`` writes :func:`write_small_model` there and returns the path."""
    return write_small_model
