"""Cluster plots: the 3-D scatter of the normalized features (paper Fig. 5) and the per-cluster
feature histograms with a red mean line (paper Fig. 6)."""

from __future__ import annotations

import os

import numpy as np

from dsgen.cluster import Clustering
from dsgen.features import FEATURE_NAMES, FeatureTable
from dsgen.plots import pyplot, save

#: Axis labels of the three features, raw and normalized.
RAW_LABELS: tuple[str, ...] = ("THW_RMS (s)", "TETH (s)", "TITH (s$^2$)")
NORM_LABELS: tuple[str, ...] = ("THW_RMS$^0$", "TETH$^0$", "TITH$^0$")
#: One colour per cluster, in the paper's numbering (1 aggressive, 2 least, 3 medium).
CLUSTER_COLOURS: tuple[str, ...] = ("tab:red", "tab:green", "tab:blue", "tab:orange", "tab:purple", "tab:brown")


def _colour(k: int) -> str:
    return CLUSTER_COLOURS[(k - 1) % len(CLUSTER_COLOURS)]


def plot_clusters_3d(table: FeatureTable, clustering: Clustering, path: str | os.PathLike[str]) -> None:
    """Scatter the normalized THW_RMS, TETH, TITH of every segment in 3-D, coloured by cluster."""
    plt = pyplot()
    fig = plt.figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(projection="3d")
    x = np.asarray(table.norm)
    for k in range(1, clustering.n_clusters + 1):
        m = clustering.labels == k
        ax.scatter(
            x[m, 0], x[m, 1], x[m, 2], s=14, color=_colour(k), depthshade=False, label=f"cluster {k} ({int(m.sum())})"
        )
        c = clustering.centres_norm[k - 1]
        ax.scatter([c[0]], [c[1]], [c[2]], s=120, marker="X", color=_colour(k), edgecolor="black")
    ax.set_xlabel(NORM_LABELS[0])
    ax.set_ylabel(NORM_LABELS[1])
    ax.set_zlabel(NORM_LABELS[2])
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_zlim(0, 1)
    ax.view_init(elev=22, azim=-60)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"k-means clusters of {len(x)} steady car-following segments", fontsize=10)
    save(fig, path)


def plot_cluster_histograms(
    table: FeatureTable, clustering: Clustering, path: str | os.PathLike[str], bins: int = 15
) -> None:
    """One row per cluster, one column per raw feature: histogram and a red line at the mean."""
    plt = pyplot()
    k_n = clustering.n_clusters
    nf = len(FEATURE_NAMES)
    fig, axes = plt.subplots(k_n, nf, figsize=(3.2 * nf, 2.3 * k_n), squeeze=False)
    raw = np.asarray(table.raw)
    for j in range(nf):
        col = raw[:, j]
        hi = float(col.max()) if len(col) else 1.0
        edges = np.linspace(0.0, hi if hi > 0 else 1.0, bins + 1)
        for k in range(1, k_n + 1):
            ax = axes[k - 1, j]
            vals = col[clustering.labels == k]
            ax.hist(vals, bins=edges, color=_colour(k), alpha=0.75, edgecolor="black", linewidth=0.4)
            mean = float(clustering.mean_raw[k - 1, j])
            ax.axvline(mean, color="red", linewidth=1.6)
            ax.set_title(f"cluster {k}: mean {mean:.2f}, sd {clustering.sd_raw[k - 1, j]:.2f}", fontsize=8)
            if k == k_n:
                ax.set_xlabel(RAW_LABELS[j])
            if j == 0:
                ax.set_ylabel("segments")
            ax.tick_params(labelsize=7)
    fig.tight_layout()
    save(fig, path)
