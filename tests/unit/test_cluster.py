"""k-means clusters: the paper's numbering, statistics, stability ARI, plots and the command."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from dsgen.cluster import cluster_segments, format_clustering, paper_order, stability_ari
from dsgen.commands.analysis import cluster_cmd, cluster_file
from dsgen.errors import DsgenError
from dsgen.features import FeatureTable, norm_range, normalize, write_features_csv


def table_from_raw(raw: np.ndarray) -> FeatureTable:
    lo, hi = norm_range(raw)
    n = len(raw)
    return FeatureTable(
        trip_names=tuple(f"t{i // 4}" for i in range(n)),
        driver_ids=tuple(f"d{i // 8}" for i in range(n)),
        start_s=np.zeros(n),
        duration_s=np.full(n, 30.0),
        raw=raw,
        norm=normalize(raw, lo, hi),
        norm_lo=lo,
        norm_hi=hi,
        segments=None,
        n_trips=len({i // 4 for i in range(n)}),
        source="constructed",
    )


def three_styles(seed: int = 0) -> tuple[FeatureTable, np.ndarray]:
    """Blobs: aggressive (THW 1.0, high TETH/TITH), cautious (THW 2.5), medium (THW 1.6); shuffled."""
    rng = np.random.default_rng(seed)
    blobs = [((1.0, 30.0, 15.0), 20, "aggr"), ((2.5, 0.0, 0.0), 30, "caut"), ((1.6, 8.0, 1.0), 25, "med")]
    raw, truth = [], []
    for centre, n, name in blobs:
        raw.append(np.abs(np.asarray(centre) + rng.normal(0, [0.08, 1.0, 0.5], (n, 3))))
        truth += [name] * n
    raw_a = np.vstack(raw)
    perm = rng.permutation(len(raw_a))
    return table_from_raw(raw_a[perm]), np.asarray(truth)[perm]


def test_paper_order():
    assert paper_order(np.array([0.5, 0.1, 0.9])).tolist() == [3, 1, 2]
    assert paper_order(np.array([0.9, 0.5, 0.1])).tolist() == [2, 3, 1]
    assert paper_order(np.array([0.3, 0.1])).tolist() == [2, 1]
    assert paper_order(np.array([0.4, 0.1, 0.9, 0.2])).tolist() == [4, 1, 2, 3]
    assert paper_order(np.array([0.7])).tolist() == [1]


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_cluster_numbering_on_constructed_styles(seed):
    table, truth = three_styles()
    c = cluster_segments(table, seed=seed)
    expect = {"aggr": 1, "caut": 2, "med": 3}
    assert c.labels.tolist() == [expect[t] for t in truth]
    assert c.count.tolist() == [20, 30, 25]
    # centres in paper order: THW centre of 1 lowest, of 2 highest
    assert c.centres_norm[0, 0] < c.centres_norm[2, 0] < c.centres_norm[1, 0]
    assert c.mean_raw[0, 1] > c.mean_raw[2, 1] > c.mean_raw[1, 1]


def test_cluster_statistics_are_per_label_mean_and_sample_sd():
    table, _ = three_styles()
    c = cluster_segments(table)
    for k in (1, 2, 3):
        m = table.raw[c.labels == k]
        assert np.allclose(c.mean_raw[k - 1], m.mean(axis=0))
        assert np.allclose(c.sd_raw[k - 1], m.std(axis=0, ddof=1))
    st = c.stats()
    assert st[1]["count"] == 30 and st[1]["thw_rms_mean"] == pytest.approx(c.mean_raw[1, 0])
    d = c.to_dict()
    assert json.loads(json.dumps(d)) == d and d["n_clusters"] == 3 and len(d["stats"]) == 3
    assert "stability" in format_clustering(c, 1.0) and "cluster" in format_clustering(c)


def test_stability_ari_is_one_for_clear_clusters():
    table, _ = three_styles()
    assert stability_ari(table, seeds=range(4)) == pytest.approx(1.0)


def test_stability_ari_reports_the_worst_seed():
    # Four equal blobs on the corners of a square, two clusters, one k-means start: the
    # horizontal and vertical splits are equally good, so seeds disagree.
    rng = np.random.default_rng(3)
    corners = np.array([[1.0, 0.0, 0.0], [1.0, 20.0, 0.0], [3.0, 0.0, 0.0], [3.0, 20.0, 0.0]])
    raw = np.vstack([c + rng.normal(0, 0.01, (10, 3)) * [1, 10, 10] for c in corners])
    table = table_from_raw(np.abs(raw))
    ari = stability_ari(table, seeds=range(12), n_clusters=2, n_init=1)
    assert ari < 0.5


def test_cluster_errors():
    table, _ = three_styles()
    small = table_from_raw(table.raw[:2])
    with pytest.raises(DsgenError, match="cannot form 3 clusters"):
        cluster_segments(small)
    same = table_from_raw(np.tile([[1.0, 2.0, 3.0]], (5, 1)))
    with pytest.raises(DsgenError, match="distinct"):
        cluster_segments(same)
    with pytest.raises(DsgenError, match="n_clusters >= 1"):
        cluster_segments(table, n_clusters=0)


def test_plots_are_png_and_byte_stable(tmp_path):
    from dsgen.plots.clusters import plot_cluster_histograms, plot_clusters_3d

    table, _ = three_styles()
    c = cluster_segments(table)
    for fn in (plot_clusters_3d, plot_cluster_histograms):
        a, b = tmp_path / f"{fn.__name__}_a.png", tmp_path / f"{fn.__name__}_b.png"
        fn(table, c, a)
        fn(table, c, b)
        data = a.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
        assert data == b.read_bytes()


def test_cluster_command_on_a_features_file(tmp_path):
    table, truth = three_styles()
    f = tmp_path / "features.csv"
    write_features_csv(table, f)
    js = tmp_path / "c.json"
    res = CliRunner().invoke(cluster_cmd, [str(f), "--seed", "3", "--json", str(js)])
    assert res.exit_code == 0, res.output
    assert "75 segments" in res.output and "adjusted Rand index across seeds = 1.000" in res.output
    doc = json.loads(js.read_text())
    assert doc["stability_ari"] == 1.0 and doc["seed"] == 3
    assert doc["labels"] == [{"aggr": 1, "caut": 2, "med": 3}[t] for t in truth]
    run = cluster_file(f, seed=3)
    assert run.clustering.labels.tolist() == doc["labels"]


def test_cluster_command_bad_input(tmp_path):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    res = CliRunner().invoke(cluster_cmd, [str(bad)])
    assert res.exit_code != 0 and isinstance(res.exception, DsgenError)
    assert "missing column" in str(res.exception)
