"""Personalization planes ``THW_hat = p0 + p1 * THW_RMS_mean + p2 * TITH`` (paper Sec. 5.3, Eq. 10).

Per cluster, the plane goes through the paper's three points, built from the cluster's
segments (``THW_RMS`` raw, in seconds; ``TITH`` normalized to [0,1], as the paper says):

* ``p1 = (min THW_RMS, max TITH, mean - sd)``: drivers who like short gaps;
* ``p2 = (max THW_RMS, min TITH, mean + sd)``: drivers who like long gaps;
* ``p3 = (mean THW_RMS, mean TITH, mean)``: the cluster's typical driver;

``mean`` and ``sd`` are of the cluster's raw ``THW_RMS`` (``sd`` the sample standard deviation,
``ddof = 1``, as MATLAB's ``std``). The evaluated plane is saturated below at a minimum safe
time headway (default 1.0 s, the paper's cluster-1 floor).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dsgen.errors import DsgenError, ModelFileError

#: Default floor of the personalized THW in seconds (paper: cluster 1 saturated at 1 s).
MIN_SAFE_THW_S = 1.0
#: Degrees of freedom of the standard deviation (1: sample sd, MATLAB ``std``).
SD_DDOF = 1
#: Relative distance below which the three points count as collinear (see :func:`fit_plane`).
COLLINEAR_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class Plane:
    """One cluster's plane. ``coefficients`` ``(p0, p1, p2)``; ``points`` ``(3, 3)``, rows
    ``(THW_RMS s, TITH norm, THW_hat s)`` of p1, p2, p3; ``min_thw_s`` the floor;
    ``degenerate``: the points were collinear and the plane is the least-squares fallback
    (see :func:`fit_plane`, ``on_collinear="lstsq"``)."""

    coefficients: np.ndarray
    points: np.ndarray
    min_thw_s: float
    degenerate: bool = False

    def __post_init__(self) -> None:
        if np.shape(self.coefficients) != (3,) or np.shape(self.points) != (3, 3):
            raise ValueError("coefficients must have shape (3,) and points (3, 3)")

    def unsaturated(self, thw_rms_s: np.ndarray | float, tith_norm: np.ndarray | float) -> Any:
        """``p0 + p1 * thw + p2 * tith`` without the floor (float or array)."""
        p0, p1, p2 = (float(v) for v in self.coefficients)
        return p0 + p1 * np.asarray(thw_rms_s, dtype=np.float64) + p2 * np.asarray(tith_norm, dtype=np.float64)

    def evaluate(self, thw_rms_s: np.ndarray | float, tith_norm: np.ndarray | float) -> Any:
        """Personalized THW in seconds, ``max(min_thw_s, plane)`` (float or array)."""
        out = np.maximum(self.min_thw_s, self.unsaturated(thw_rms_s, tith_norm))
        return float(out) if np.ndim(out) == 0 else out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "coefficients": [float(v) for v in self.coefficients],
            "points": np.asarray(self.points, dtype=np.float64).tolist(),
            "min_thw_s": float(self.min_thw_s),
            "degenerate": bool(self.degenerate),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Plane":
        """Inverse of :meth:`to_dict`; a malformed dict raises :class:`ModelFileError`."""
        try:
            coef = np.asarray(d["coefficients"], dtype=np.float64)
            pts = np.asarray(d["points"], dtype=np.float64)
            floor = float(d["min_thw_s"])
            degenerate = d.get("degenerate", False)
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"malformed plane: {exc}") from exc
        if coef.shape != (3,) or pts.shape != (3, 3):
            raise ModelFileError(
                f"malformed plane: coefficients {coef.shape}, points {pts.shape}, expected (3,) and (3, 3)"
            )
        if not (np.all(np.isfinite(coef)) and np.all(np.isfinite(pts)) and np.isfinite(floor)):
            raise ModelFileError("malformed plane: non-finite value")
        if not isinstance(degenerate, bool):
            raise ModelFileError("malformed plane: degenerate must be true or false")
        return cls(coefficients=coef, points=pts, min_thw_s=floor, degenerate=degenerate)


def plane_points(thw_rms_s: np.ndarray, tith_norm: np.ndarray) -> np.ndarray:
    """``(3, 3)`` the paper's three points of one cluster (rows p1, p2, p3; see module doc)."""
    thw = np.asarray(thw_rms_s, dtype=np.float64)
    tith = np.asarray(tith_norm, dtype=np.float64)
    mean = float(thw.mean())
    sd = float(thw.std(ddof=SD_DDOF))
    return np.array(
        [[thw.min(), tith.max(), mean - sd], [thw.max(), tith.min(), mean + sd], [mean, float(tith.mean()), mean]]
    )


def fit_plane(
    thw_rms_s: np.ndarray, tith_norm: np.ndarray, min_thw_s: float = MIN_SAFE_THW_S, *, on_collinear: str = "error"
) -> Plane:
    """The plane of one cluster through :func:`plane_points` (solves the 3x3 system).

    The points are collinear (no unique plane) when, after scaling ``THW_RMS`` and ``TITH`` to
    their spans (so p1 = (0, 1) and p2 = (1, 0)), either span is zero (typically: every
    ``TITH`` of a least-aggressive cluster is 0, because its THW never drops below THW*) or the
    scaled p3 = (u, v) has ``|u + v - 1| <`` :data:`COLLINEAR_TOL`. Then ``on_collinear``
    decides: ``"error"`` (default) raises :class:`DsgenError`; ``"lstsq"`` returns the
    least-squares fallback, marked ``degenerate=True``: a constant input gets coefficient 0 and
    the other two coefficients are the least-squares line through the three points (e.g.
    ``THW_hat = p0 + p1 * THW_RMS`` when TITH is constant); otherwise the minimum-norm
    least-squares solution of the 3x3 system.

    Raises :class:`DsgenError` also for fewer than two segments, non-finite values or
    mismatched lengths.
    """
    if on_collinear not in ("error", "lstsq"):
        raise DsgenError(f"on_collinear must be 'error' or 'lstsq', got {on_collinear!r}")
    thw = np.asarray(thw_rms_s, dtype=np.float64)
    tith = np.asarray(tith_norm, dtype=np.float64)
    if thw.ndim != 1 or thw.shape != tith.shape:
        raise DsgenError(f"THW_RMS and TITH must be 1-D of equal length, got {thw.shape} and {tith.shape}")
    if thw.size < 2:
        raise DsgenError(f"a plane needs at least 2 segments, got {thw.size}")
    if not (np.all(np.isfinite(thw)) and np.all(np.isfinite(tith))):
        raise DsgenError("THW_RMS or TITH contains NaN or infinite values")
    if isinstance(min_thw_s, bool) or not np.isfinite(min_thw_s):
        raise DsgenError(f"min_thw_s must be a finite number, got {min_thw_s!r}")
    pts = plane_points(thw, tith)
    m = np.column_stack([np.ones(3), pts[:, 0], pts[:, 1]])
    span_t = pts[1, 0] - pts[0, 0]
    span_i = pts[0, 1] - pts[1, 1]
    if span_t <= 0 or span_i <= 0:
        which = "THW_RMS" if span_t <= 0 else "TITH"
        value = pts[0, 0] if span_t <= 0 else pts[0, 1]
        reason = f"every segment has the same {which} ({float(value)!r})"
        keep = [0, 2] if span_t <= 0 else [0, 1]
    else:
        u = (pts[2, 0] - pts[0, 0]) / span_t
        v = (pts[2, 1] - pts[1, 1]) / span_i
        if abs(u + v - 1.0) >= COLLINEAR_TOL:
            coef = np.linalg.solve(m, pts[:, 2])
            return Plane(coefficients=coef, points=pts, min_thw_s=float(min_thw_s))
        reason = "the mean point lies on the line through the min/max points"
        keep = [0, 1, 2]
    if on_collinear == "error":
        raise DsgenError(
            f"the three plane points are collinear: {reason}, so no unique plane "
            "exists (on_collinear='lstsq', `dsgen train --degenerate-planes lstsq`, fits a "
            "least-squares fallback without the TITH term)"
        )
    coef = np.zeros(3)
    coef[keep] = np.linalg.lstsq(m[:, keep], pts[:, 2], rcond=None)[0]
    return Plane(coefficients=coef, points=pts, min_thw_s=float(min_thw_s), degenerate=True)


def fit_planes(
    thw_rms_s: np.ndarray,
    tith_norm: np.ndarray,
    labels: np.ndarray,
    n_classes: int = 3,
    min_thw_s: float = MIN_SAFE_THW_S,
    *,
    on_collinear: str = "error",
) -> tuple[Plane, ...]:
    """One :func:`fit_plane` per cluster 1..K (index ``k - 1`` = cluster ``k``); errors name
    the cluster."""
    thw = np.asarray(thw_rms_s, dtype=np.float64)
    tith = np.asarray(tith_norm, dtype=np.float64)
    lab = np.asarray(labels)
    if lab.ndim != 1 or lab.shape != thw.shape or lab.shape != tith.shape:
        raise DsgenError(
            f"labels, THW_RMS and TITH must be 1-D of equal length, got {lab.shape}, {thw.shape}, {tith.shape}"
        )
    planes = []
    for k in range(1, n_classes + 1):
        sel = lab == k
        try:
            planes.append(fit_plane(thw[sel], tith[sel], min_thw_s, on_collinear=on_collinear))
        except DsgenError as exc:
            raise DsgenError(f"cluster {k}: {exc}") from exc
    return tuple(planes)
