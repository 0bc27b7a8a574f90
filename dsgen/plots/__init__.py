"""PNG plots of the results people look at (clusters, MFs, training curves, planes).

Every plotting module calls :func:`pyplot` to get matplotlib with the non-interactive Agg
backend, and :func:`save` to write a figure atomically with fixed metadata, so the same
inputs give the same PNG bytes.
"""

from __future__ import annotations

import io
import os
from typing import Any

from dsgen.io_util import atomic_write_bytes


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: str | os.PathLike[str], dpi: int = 110) -> None:
    """Save *fig* as PNG at *path* atomically, without time stamps in the metadata, and close it."""
    plt = pyplot()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None}, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
