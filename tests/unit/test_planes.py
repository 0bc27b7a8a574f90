"""Personalization planes (paper Eq. 10): geometry, saturation, collinear rejection, I/O."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dsgen.anfis.planes import MIN_SAFE_THW_S, Plane, fit_plane, fit_planes, plane_points
from dsgen.errors import DsgenError, ModelFileError
from dsgen.io_util import dumps_json


def _cluster(seed: int, thw_mean: float, thw_sd: float, n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    thw = rng.normal(thw_mean, thw_sd, n)
    tith = np.clip(0.8 - 0.5 * (thw - thw.min()) + rng.normal(0, 0.05, n), 0, 1)
    return thw, tith


def test_three_points_are_the_papers() -> None:
    thw = np.array([1.0, 1.2, 1.4, 2.0])
    tith = np.array([0.9, 0.3, 0.2, 0.1])
    mean, sd = thw.mean(), thw.std(ddof=1)
    pts = plane_points(thw, tith)
    np.testing.assert_allclose(pts, [[1.0, 0.9, mean - sd], [2.0, 0.1, mean + sd], [mean, tith.mean(), mean]])


def test_plane_passes_through_its_three_points() -> None:
    thw, tith = _cluster(0, 2.44, 0.59)
    pl = fit_plane(thw, tith, min_thw_s=0.0)
    for x, y, z in pl.points:
        assert pl.evaluate(x, y) == pytest.approx(z, abs=1e-12)
    # and is a plane: the value is affine in the inputs
    p0, p1, p2 = pl.coefficients
    assert pl.unsaturated(3.0, 0.25) == pytest.approx(p0 + 3.0 * p1 + 0.25 * p2, abs=1e-15)
    assert p1 > 0  # longer measured gaps -> longer personalized THW (paper Fig. 12)


def test_saturation_at_minimum_safe_thw() -> None:
    thw, tith = _cluster(1, 1.08, 0.27)
    pl = fit_plane(thw, tith)
    assert pl.min_thw_s == MIN_SAFE_THW_S == 1.0
    grid_t, grid_i = np.meshgrid(np.linspace(0.3, 2.0, 30), np.linspace(0, 1, 30))
    raw = pl.unsaturated(grid_t, grid_i)
    out = pl.evaluate(grid_t, grid_i)
    assert raw.min() < 1.0 < raw.max()  # the floor is active somewhere and not everywhere
    np.testing.assert_array_equal(out, np.maximum(1.0, raw))
    assert pl.evaluate(0.3, 1.0) == 1.0
    assert fit_plane(thw, tith, min_thw_s=0.5).evaluate(0.3, 1.0) == max(0.5, pl.unsaturated(0.3, 1.0))


def test_collinear_points_are_rejected() -> None:
    thw = np.array([1.0, 2.0, 3.0])  # mean point on the line through the min/max points
    tith = np.array([0.6, 0.4, 0.2])
    with pytest.raises(DsgenError, match="collinear"):
        fit_plane(thw, tith)
    with pytest.raises(DsgenError, match="same TITH"):
        fit_plane(np.array([1.6, 2.0, 2.5, 3.1]), np.zeros(4))


def test_lstsq_fallback_for_constant_tith() -> None:
    thw = np.array([1.6, 2.0, 2.5, 3.1])
    pl = fit_plane(thw, np.zeros(4), on_collinear="lstsq")
    assert pl.degenerate
    assert pl.coefficients[2] == 0.0
    # least-squares line through (min, mean-sd), (max, mean+sd), (mean, mean)
    x, z = pl.points[:, 0], pl.points[:, 2]
    slope, icept = np.polyfit(x, z, 1)
    np.testing.assert_allclose(pl.coefficients[:2], [icept, slope], rtol=1e-12)
    assert not fit_plane(*_cluster(2, 1.6, 0.2), on_collinear="lstsq").degenerate


@pytest.mark.parametrize(
    "thw,tith,match",
    [
        (np.array([1.0]), np.array([0.5]), "at least 2"),
        (np.array([1.0, np.nan]), np.array([0.5, 0.2]), "NaN"),
        (np.array([1.0, 2.0]), np.array([0.5]), "equal length"),
    ],
)
def test_bad_plane_input(thw: np.ndarray, tith: np.ndarray, match: str) -> None:
    with pytest.raises(DsgenError, match=match):
        fit_plane(thw, tith)


def test_fit_planes_per_cluster_and_names_the_cluster() -> None:
    parts = [_cluster(3, 1.08, 0.27), _cluster(4, 2.44, 0.59), _cluster(5, 1.61, 0.17)]
    thw = np.concatenate([p[0] for p in parts])
    tith = np.concatenate([p[1] for p in parts])
    labels = np.repeat([1, 2, 3], [p[0].size for p in parts])
    planes = fit_planes(thw, tith, labels)
    assert len(planes) == 3
    for k, pl in enumerate(planes):
        ref = fit_plane(*parts[k])
        np.testing.assert_array_equal(pl.coefficients, ref.coefficients)
    tith2 = tith.copy()
    tith2[labels == 2] = 0.0
    with pytest.raises(DsgenError, match="^cluster 2: .*collinear"):
        fit_planes(thw, tith2, labels)
    assert fit_planes(thw, tith2, labels, on_collinear="lstsq")[1].degenerate
    with pytest.raises(DsgenError, match="cluster 3"):
        fit_planes(thw, tith, np.where(labels == 3, 1, labels))


def test_plane_round_trips_and_rejects_malformed() -> None:
    pl = fit_plane(*_cluster(6, 1.61, 0.17))
    text = dumps_json(pl.to_dict())
    back = Plane.from_dict(json.loads(text))
    np.testing.assert_array_equal(back.coefficients, pl.coefficients)
    np.testing.assert_array_equal(back.points, pl.points)
    assert back.min_thw_s == pl.min_thw_s and dumps_json(back.to_dict()) == text
    d = json.loads(text)
    d["coefficients"] = d["coefficients"][:2]
    with pytest.raises(ModelFileError, match="coefficients"):
        Plane.from_dict(d)
    with pytest.raises(ModelFileError, match="malformed plane"):
        Plane.from_dict({"points": pl.points.tolist()})


def test_planes_plot_is_written(tmp_path) -> None:
    from dsgen.plots.training import plot_planes

    parts = [_cluster(7, 1.08, 0.27), _cluster(8, 2.44, 0.59), _cluster(9, 1.61, 0.17)]
    thw = np.concatenate([p[0] for p in parts])
    tith = np.concatenate([p[1] for p in parts])
    labels = np.repeat([1, 2, 3], [p[0].size for p in parts])
    path = tmp_path / "planes.png"
    plot_planes(fit_planes(thw, tith, labels), thw, tith, labels, path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
