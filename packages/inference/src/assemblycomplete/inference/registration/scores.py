"""How well a pose explains both clouds: two-sided inlier share, truncated Chamfer, Open3D's fitness."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

from ..pointcloud import transform_points

Scorer = Callable[[np.ndarray], float]
"""A candidate 4x4 -> its score, higher is better (the Aligner passes the S_com of the target grid)."""


def two_sided_fitness(source: np.ndarray, target: np.ndarray, target_tree: cKDTree, transform: np.ndarray,
                      threshold: float, weight: float = 0.5) -> float:
    """``weight`` x the share of moved source points near the target + (1 - ``weight``) x the
    share of target points near the moved source (within ``threshold``): high only when the
    pose explains both clouds."""
    moved = transform_points(source, transform)
    d1, _ = target_tree.query(moved, distance_upper_bound=threshold)
    d2, _ = cKDTree(moved).query(target, distance_upper_bound=threshold)
    return weight * float(np.isfinite(d1).mean()) + (1.0 - weight) * float(np.isfinite(d2).mean())


def truncated_chamfer(source: np.ndarray, target: np.ndarray, target_tree: cKDTree, transform: np.ndarray,
                      threshold: float, weight: float = 0.5) -> float:
    """Two-sided Chamfer distance with every nearest-neighbour distance capped at ``threshold``
    (``weight`` on the source side): continuous in the pose, so it separates poses that
    share one inlier count, and a missing feature costs the same cap at every pose."""
    moved = transform_points(source, transform)
    d1, _ = target_tree.query(moved)
    d2, _ = cKDTree(moved).query(target)
    return weight * float(np.minimum(d1, threshold).mean()) + (1.0 - weight) * float(np.minimum(d2, threshold).mean())


def evaluate(source: np.ndarray, target_tree: cKDTree, transform: np.ndarray, threshold: float) -> tuple[float, float]:
    """(fitness, inlier RMSE) of ``transform`` at ``threshold``, as Open3D defines them."""
    d, _ = target_tree.query(transform_points(source, transform), distance_upper_bound=threshold)
    ok = np.isfinite(d)
    if not ok.any():
        return 0.0, 0.0
    return float(ok.mean()), float(np.sqrt(np.mean(d[ok] ** 2)))
