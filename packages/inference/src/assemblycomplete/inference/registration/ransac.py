"""The coarse pose: FPFH features and RANSAC on their correspondences (Open3D's 3-D estimator, or
the upright one in numpy), on clouds downsampled to at most ``ransac_max_points`` cells."""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np
from scipy.spatial import cKDTree

from ..pointcloud import cell_groups, to_o3d, transform_points
from .config import RegistrationConfig
from .poses import fit_yaw, yaw_matrix


def downsample(points: np.ndarray, v: float) -> np.ndarray:
    """One point (the mean) per occupied cell of size ``v``."""
    cells = np.floor(points / v).astype(np.int64)
    inv, counts = cell_groups(cells)
    out = np.stack([np.bincount(inv, weights=points[:, d], minlength=len(counts)) for d in range(3)], axis=1)
    return out / counts[:, None]


def coarse_voxel(cfg: RegistrationConfig, n_source: int, n_target: int) -> float:
    """Cell size of the clouds FPFH + RANSAC see: 1 (every voxel) unless a cloud has more than
    ``ransac_max_points`` points, then ``sqrt(n / ransac_max_points)`` (rounded up to 0.25):
    the structures are mostly thin, so their point count grows with area."""
    n = max(n_source, n_target)
    if cfg.ransac_max_points <= 0 or n <= cfg.ransac_max_points:
        return 1.0
    return float(np.ceil(4.0 * np.sqrt(n / cfg.ransac_max_points)) / 4.0)


def fpfh_features(points: np.ndarray, cfg: RegistrationConfig, v: float = 1.0) -> np.ndarray:
    """``(n, 33)`` FPFH descriptors (Open3D); radii in voxels, times the coarse cell size ``v``."""
    import open3d as o3d

    pcd = to_o3d(points)
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=cfg.normal_radius * v, max_nn=cfg.normal_max_nn))
    feat = o3d.pipelines.registration.compute_fpfh_feature(
        pcd, o3d.geometry.KDTreeSearchParamHybrid(radius=cfg.fpfh_radius * v, max_nn=cfg.fpfh_max_nn)
    )
    return np.asarray(feat.data).T.copy()


def ransac_pose(source: np.ndarray, target: np.ndarray, fs: np.ndarray, ft: np.ndarray, cfg: RegistrationConfig,
                seed: int, v: float = 1.0) -> np.ndarray | None:
    """One RANSAC pose from feature correspondences (Open3D's 3-D estimator, or the upright one
    with ``cfg.upright``); ``None`` when no consistent correspondence was found."""
    if cfg.upright:
        return _ransac_upright(source, target, fs, ft, cfg, seed, v)
    return _ransac_o3d(source, target, fs, ft, cfg, seed, v)


_O3D_RANDOM = threading.Lock()
"""Open3D's RANSAC draws from one process-wide generator (``open3d.utility.random.seed``): seeding and
drawing happen under this lock, so registrations running in threads stay reproducible."""


@contextmanager
def single_threaded_open3d():
    """Open3D limited to one thread inside the block (restored after): what makes registrations run
    side by side in Python threads give the same poses as one after another."""
    import open3d as o3d

    previous = o3d.utility.get_max_threads()
    o3d.utility.set_max_threads(1)
    try:
        yield
    finally:
        o3d.utility.set_max_threads(previous)


def _ransac_o3d(source, target, fs, ft, cfg: RegistrationConfig, seed: int, v: float) -> np.ndarray | None:
    import open3d as o3d

    reg = o3d.pipelines.registration
    fsrc, ftgt = reg.Feature(), reg.Feature()
    fsrc.data = np.ascontiguousarray(fs.T)
    ftgt.data = np.ascontiguousarray(ft.T)
    # Open3D's RANSAC is parallel (TBB) and then not reproducible even with a fixed seed:
    # run it on ``ransac_threads`` threads (1: same seed, same pose), then restore the limit.
    with _O3D_RANDOM:
        return _ransac_o3d_locked(o3d, reg, source, target, fsrc, ftgt, cfg, seed, v)


def _ransac_o3d_locked(o3d, reg, source, target, fsrc, ftgt, cfg: RegistrationConfig, seed: int,
                       v: float) -> np.ndarray | None:
    previous = o3d.utility.get_max_threads() if cfg.ransac_threads else None
    if cfg.ransac_threads:
        o3d.utility.set_max_threads(cfg.ransac_threads)
    try:
        o3d.utility.random.seed(seed)
        result = reg.registration_ransac_based_on_feature_matching(
            to_o3d(source),
            to_o3d(target),
            fsrc,
            ftgt,
            cfg.mutual_filter,
            cfg.ransac_distance * v,
            reg.TransformationEstimationPointToPoint(False),
            cfg.ransac_n,
            [
                reg.CorrespondenceCheckerBasedOnEdgeLength(cfg.ransac_edge_length),
                reg.CorrespondenceCheckerBasedOnDistance(cfg.ransac_distance * v),
            ],
            reg.RANSACConvergenceCriteria(cfg.ransac_max_iteration, cfg.ransac_confidence),
        )
    finally:
        if previous is not None:
            o3d.utility.set_max_threads(previous)
    if len(result.correspondence_set) == 0 or not np.isfinite(result.transformation).all():
        return None
    return np.asarray(result.transformation).copy()


def _correspondences(fs: np.ndarray, ft: np.ndarray, mutual: bool) -> tuple[np.ndarray, np.ndarray]:
    _, j = cKDTree(ft).query(fs, k=1)
    i = np.arange(len(fs))
    if mutual:
        _, back = cKDTree(fs).query(ft, k=1)
        keep = back[j] == i
        if keep.sum() >= 2:
            i, j = i[keep], j[keep]
    return i, j


def _ransac_upright(source, target, fs, ft, cfg: RegistrationConfig, seed: int, v: float) -> np.ndarray | None:
    rng = np.random.default_rng(seed)
    ci, cj = _correspondences(fs, ft, cfg.mutual_filter)
    cs, ct = source[ci], target[cj]
    n = len(ci)
    if n < 2:
        return None
    best_t, best_score = None, -1
    dist = cfg.ransac_distance * v
    d2 = dist**2
    # hypotheses are scored on a fixed random subset of the correspondences (memory: batch x subset)
    sub = rng.permutation(n)[: cfg.upright_score_subset]
    ss, st = cs[sub], ct[sub]
    batch = 256
    tries = max(1, min(cfg.ransac_max_iteration, cfg.upright_hypotheses))
    for start in range(0, tries, batch):
        m = min(batch, tries - start)
        a = rng.integers(0, n, size=m)
        b = rng.integers(0, n, size=m)
        ps, pt = cs[b] - cs[a], ct[b] - ct[a]
        ls, lt = np.linalg.norm(ps[:, :2], axis=1), np.linalg.norm(pt[:, :2], axis=1)
        good = (np.minimum(ls, lt) > 1e-6) & (np.minimum(ls, lt) >= cfg.ransac_edge_length * np.maximum(ls, lt))
        good &= np.abs(ps[:, 2] - pt[:, 2]) <= dist
        if not good.any():
            continue
        a, b, ps, pt = a[good], b[good], ps[good], pt[good]
        theta = np.arctan2(ps[:, 0] * pt[:, 1] - ps[:, 1] * pt[:, 0], ps[:, 0] * pt[:, 0] + ps[:, 1] * pt[:, 1])
        c, s = np.cos(theta), np.sin(theta)
        mid_s = 0.5 * (cs[a] + cs[b])
        mid_t = 0.5 * (ct[a] + ct[b])
        rx = c * mid_s[:, 0] - s * mid_s[:, 1]
        ry = s * mid_s[:, 0] + c * mid_s[:, 1]
        tx, ty, tz = mid_t[:, 0] - rx, mid_t[:, 1] - ry, mid_t[:, 2] - mid_s[:, 2]
        # residuals of every correspondence under every hypothesis: (h, n)
        ex = c[:, None] * ss[None, :, 0] - s[:, None] * ss[None, :, 1] + tx[:, None] - st[None, :, 0]
        ey = s[:, None] * ss[None, :, 0] + c[:, None] * ss[None, :, 1] + ty[:, None] - st[None, :, 1]
        ez = ss[None, :, 2] + tz[:, None] - st[None, :, 2]
        score = ((ex * ex + ey * ey + ez * ez) <= d2).sum(axis=1)
        k = int(np.argmax(score))
        if score[k] > best_score:
            best_score = int(score[k])
            best_t = yaw_matrix(theta[k])
            best_t[:3, 3] = (tx[k], ty[k], tz[k])
    if best_t is None or best_score < 2:
        return None
    # refit on the inliers of the best hypothesis
    res = np.linalg.norm(transform_points(cs, best_t) - ct, axis=1)
    inl = res <= dist
    if inl.sum() >= 3:
        best_t = fit_yaw(cs[inl], ct[inl])
    return best_t
