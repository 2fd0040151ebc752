"""How many patterns: k-means over the candidate points, k from 1 upward (paper Section III.A).

Rule: k + 1 clusters replace k when the k-means cost falls enough, ``J(k+1) < split_ratio *
J(k)``, and the split cuts no connected piece of the candidate band in two. A ring's cost
falls only to about 0.6 of itself when halved, two distant rings' to about 0.15, and the
connectivity guard makes cutting one ring impossible whatever the costs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from sklearn.cluster import KMeans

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
    labels = np.zeros(len(sample), dtype=np.int64)
    centres = sample.mean(axis=0, keepdims=True)
    cost = float(np.sum((sample - centres) ** 2))
    for k in range(2, min(max_clusters, len(sample)) + 1):
        model = KMeans(n_clusters=k, n_init=1, random_state=0).fit(sample)
        if model.inertia_ >= split_ratio * cost or _cuts_a_piece(model.labels_, sample_components):
            break
        labels, centres, cost = model.labels_, model.cluster_centers_, float(model.inertia_)
    if stride == 1:
        return labels.astype(np.int64)
    return _label_by_component(points, components, sample_components, labels, centres)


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
