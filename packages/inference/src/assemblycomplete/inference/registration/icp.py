"""Point-to-point ICP over decreasing distance thresholds (Open3D's, or the yaw-only one in numpy)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from ..pointcloud import to_o3d, transform_points
from .config import RegistrationConfig
from .poses import fit_yaw


def icp(source: np.ndarray, tree: cKDTree, target: np.ndarray, init: np.ndarray, thresholds: Sequence[float],
        cfg: RegistrationConfig, *, upright: bool, max_iteration: int | None = None) -> np.ndarray:
    """Point-to-point ICP from ``init`` over ``thresholds`` (yaw-only in numpy with ``upright``,
    Open3D's ``registration_icp`` otherwise), ``max_iteration`` iterations per stage."""
    it = cfg.icp_max_iteration if max_iteration is None else int(max_iteration)
    if upright:
        return _icp_upright(source, tree, target, init, thresholds, it, cfg.icp_scaling)
    return _icp_o3d(source, target, init, thresholds, it, cfg.icp_scaling)


def _icp_o3d(source, target, init, thresholds, max_iteration: int, scaling: bool) -> np.ndarray:
    import open3d as o3d

    reg = o3d.pipelines.registration
    src, tgt = to_o3d(source), to_o3d(target)
    transform = np.asarray(init, dtype=np.float64)
    for thr in thresholds:
        res = reg.registration_icp(
            src, tgt, thr, transform, reg.TransformationEstimationPointToPoint(scaling),
            reg.ICPConvergenceCriteria(max_iteration=max_iteration),
        )
        if len(res.correspondence_set) >= 3 and np.isfinite(res.transformation).all():
            transform = np.asarray(res.transformation).copy()
    return transform


def _icp_upright(source, tree: cKDTree, target, init, thresholds, max_iteration: int, scaling: bool) -> np.ndarray:
    transform = np.asarray(init, dtype=np.float64).copy()
    for thr in thresholds:
        prev = None
        for _ in range(max_iteration):
            moved = transform_points(source, transform)
            d, j = tree.query(moved, distance_upper_bound=thr)
            ok = np.isfinite(d)
            if ok.sum() < 3:
                break
            transform = fit_yaw(source[ok], target[j[ok]], scaling=scaling)
            rmse = float(np.sqrt(np.mean(d[ok] ** 2)))
            if prev is not None and abs(prev - rmse) < 1e-6:
                break
            prev = rmse
    return transform
