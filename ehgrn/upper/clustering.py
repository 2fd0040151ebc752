"""How many patterns: k-means over the candidate points, k from 1 upward (paper Section III.A).

Rule: the smallest k whose k-means clustering cuts no connected piece of the candidate band in
two, and in which every cluster is compact: its k-means cost J is at most ``1 / split_ratio``
times the summed cost of the band pieces it holds. Two arcs of one ring cut by an obstacle
(ratio about 1.7) may share a pattern; two rings 12 m apart (ratio about 6) may not; one ring
is never cut. When k-means finds no such clustering up to the cap, the band pieces themselves
are the clusters.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from sklearn.cluster import KMeans
from threadpoolctl import ThreadpoolController

from ehgrn.upper.proteins import Grid


def band_components(mask: NDArray[np.bool_], grid: Grid) -> NDArray[np.int64]:
    """Label of each candidate cell's 8-connected piece of the band, in mask order."""
    labels, _ = ndimage.label(mask.reshape(grid.shape), structure=np.ones((3, 3), dtype=int))
    return labels.ravel()[mask]


def cluster_candidates(
    points: NDArray,
    components: NDArray[np.int64],
    max_clusters: int,
    split_ratio: float,
    sample_size: int,
) -> NDArray[np.int64]:
    """Cluster label (0..k-1) of every candidate point (N, 2); empty input gives no label."""
    count = len(points)
    if count == 0:
        return np.zeros(0, dtype=np.int64)
    stride = max(1, int(np.ceil(count / sample_size)))
    sample = points[::stride]
    sample_components = components[::stride]
    _, pieces = np.unique(sample_components, return_inverse=True)
    labels, centres = _choose_clusters(sample, pieces, max_clusters, split_ratio)
    if stride == 1:
        return labels
    return _label_by_component(points, components, sample_components, labels, centres)


def _choose_clusters(
    sample: NDArray, pieces: NDArray[np.int64], max_clusters: int, split_ratio: float
) -> tuple[NDArray[np.int64], NDArray]:
    piece_count = int(pieces.max()) + 1
    if piece_count == 1:
        return np.zeros(len(sample), dtype=np.int64), sample.mean(axis=0, keepdims=True)
    piece_cost = _costs(sample, pieces, piece_count)
    for k in range(1, min(max_clusters, piece_count) + 1):
        labels = _kmeans_labels(sample, k)
        if _cuts_a_piece(labels, pieces):
            continue
        cluster_of_piece = np.zeros(piece_count, dtype=np.int64)
        cluster_of_piece[pieces] = labels
        held = np.bincount(cluster_of_piece, weights=piece_cost, minlength=k)
        if np.all(_costs(sample, labels, k) * split_ratio <= held + 1e-12):
            return labels.astype(np.int64), _centres(sample, labels, k)
    return pieces.astype(np.int64), _centres(sample, pieces, piece_count)


#: scikit-learn's k-means adds its OpenMP threads' partial sums in whatever order they
#: finish, so with two threads the same scene could cluster differently from one run to the
#: next (seen on the Fig. 4 scene from 13.5 s on); one thread makes a run repeat exactly.
_THREADS = ThreadpoolController()


def _kmeans_labels(sample: NDArray, clusters: int) -> NDArray:
    """k-means labels of ``sample`` (n, 2) into ``clusters``, the same on every run."""
    if clusters == 1:
        return np.zeros(len(sample), dtype=np.int64)
    with _THREADS.limit(limits=1, user_api="openmp"):
        return KMeans(n_clusters=clusters, n_init=2, random_state=0).fit(sample).labels_


def _centres(points: NDArray, labels: NDArray, count: int) -> NDArray:
    sizes = np.bincount(labels, minlength=count)[:, None]
    sums = np.column_stack(
        [np.bincount(labels, weights=points[:, axis], minlength=count) for axis in (0, 1)]
    )
    return sums / np.maximum(sizes, 1)


def _costs(points: NDArray, labels: NDArray, count: int) -> NDArray:
    """Sum of squared distances of each group's points to its centroid (m^2), per group."""
    squared = np.sum((points - _centres(points, labels, count)[labels]) ** 2, axis=1)
    return np.bincount(labels, weights=squared, minlength=count)


def _cuts_a_piece(labels: NDArray, components: NDArray) -> bool:
    """True when some connected piece of the band holds points of two clusters."""
    pairs = np.unique(np.column_stack([components, labels]), axis=0)
    return len(np.unique(pairs[:, 0])) != len(pairs)


def _label_by_component(
    points: NDArray,
    components: NDArray,
    sample_components: NDArray,
    sample_labels: NDArray,
    centres: NDArray,
) -> NDArray[np.int64]:
    """Every point takes its band piece's cluster; pieces the sample missed, the nearest centre."""
    cluster_of_piece = np.full(components.max() + 1, -1, dtype=np.int64)
    cluster_of_piece[sample_components] = sample_labels
    labels = cluster_of_piece[components]
    unsampled = labels < 0
    if np.any(unsampled):
        distances = np.sum((points[unsampled, None, :] - centres[None]) ** 2, axis=2)
        labels[unsampled] = np.argmin(distances, axis=1)
    return labels
