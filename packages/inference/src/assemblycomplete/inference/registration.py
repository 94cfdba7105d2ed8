"""Rigid registration of a (scaled) reference cloud onto the incomplete structure.

Stages (paper section IV-A-2), each one function below and each switchable by
:attr:`RegistrationConfig.method`:

* ``none``: the identity (the reference stays where it is);
* ``ransac``: FPFH features (:func:`fpfh_features`, Open3D's ``compute_fpfh_feature``) and
  RANSAC on feature correspondences (:func:`ransac_pose`, Open3D's
  ``registration_ransac_based_on_feature_matching`` seeded through
  ``open3d.utility.random.seed``) for a coarse pose;
* ``icp``: point-to-point ICP over several decreasing distance thresholds (:func:`icp`),
  started from the centroid alignment (``icp_init="centroid"``) or the identity;
* ``ransac_icp``: RANSAC, then the ICP cascade started from the RANSAC pose (the paper).

Beyond the paper (our chain, :data:`PRESETS` ``"ours"``): every RANSAC pose is projected onto
the nearest yaw-only pose and turned by multiples of 90 degrees (:func:`pose_hypotheses`);
the hypotheses are refined by the coarse ICP stages and the one with the best two-sided inlier
share is finished (:func:`select_pose`); a scale search after ICP keeps the rescaling the
caller's ``scorer`` (the ``S_com`` of the target grid, from
:class:`~.alignment.Aligner`) rates best (:func:`scale_search`). The paper's literal chain
(:data:`PRESETS` ``"paper"``) is one RANSAC pose, Open3D's 3-D ICP from it, no scale search.

``upright=True`` restricts the rotation to a yaw about z. Open3D has no such estimator, so
both stages are done here in numpy: RANSAC draws pairs of FPFH correspondences, fits the yaw
by a 2-D Kabsch on their xy components and the translation from their centroids, scores each
hypothesis by its inlier correspondences and refits on the inliers of the best; ICP
alternates nearest neighbours (``scipy.spatial.cKDTree``) with the same yaw-only
least-squares fit. Same seed, same pose.

All distances are in voxel units. Inputs with fewer than ``min_points`` points raise
:class:`~.pointcloud.InferenceError` before Open3D sees them; a RANSAC that finds no
consistent correspondence falls back to the centroid alignment (``result.fallback``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import threading
import time
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from .pointcloud import InferenceError, cell_groups, to_o3d, transform_points
from .scaling import scale_about

METHODS = ("none", "ransac", "icp", "ransac_icp")
SELECTIONS = ("fitness", "chamfer", "score")
Scorer = Callable[[np.ndarray], float]
"""A candidate 4x4 -> its score, higher is better (the Aligner passes the S_com of the target grid)."""


@dataclass
class RegistrationResult:
    transform: np.ndarray
    """4x4 mapping source points onto the target."""
    fitness: float
    """Share of source points with a target point within the last distance threshold."""
    inlier_rmse: float
    method: str
    seconds: dict[str, float] = field(default_factory=dict)
    fallback: str | None = None
    """Set when a stage could not run as configured (e.g. ``"centroid"``)."""


@dataclass(frozen=True)
class RegistrationConfig:
    """Every setting of the registration chain, one line each (distances in voxels).

    ``conf/registration/*.yaml`` builds one with ``hydra.utils.instantiate``; the defaults are
    our chain (:data:`PRESETS` ``"ours"``).
    """

    method: str = "ransac_icp"
    """Stages: ``none``, ``ransac``, ``icp`` or ``ransac_icp``."""
    upright: bool = False
    """Rotation restricted to a yaw about z (own numpy RANSAC and ICP)."""
    normal_radius: float = 2.5
    """Radius of the normal estimation before FPFH."""
    normal_max_nn: int = 30
    """Neighbours at most in the normal estimation."""
    fpfh_radius: float = 5.0
    """Radius of the FPFH descriptors."""
    fpfh_max_nn: int = 100
    """Neighbours at most in an FPFH descriptor."""
    ransac_distance: float = 1.5
    """RANSAC inlier distance (and the distance checker's)."""
    ransac_n: int = 3
    """Correspondences per RANSAC hypothesis."""
    ransac_edge_length: float = 0.9
    """Edge-length checker: the similarity of corresponding edge lengths."""
    ransac_max_iteration: int = 20_000
    """RANSAC iterations at most."""
    ransac_confidence: float = 0.999
    """RANSAC stops early at this confidence."""
    mutual_filter: bool = False
    """Keep only mutual nearest-neighbour feature correspondences."""
    ransac_restarts: int = 2
    """RANSAC runs (seeds ``seed * restarts + r``), one pose each."""
    ransac_max_points: int = 800
    """Clouds above this many points are downsampled for FPFH and RANSAC only."""
    ransac_threads: int = 1
    """Open3D threads during RANSAC: 1 makes it reproducible (its TBB threads race otherwise); 0 leaves Open3D's default."""
    restart_selection: str = "fitness"
    """How one hypothesis is chosen: ``fitness`` (coarse ICP each, best two-sided inlier share), ``chamfer`` (full ICP each, lowest truncated Chamfer) or ``score`` (full ICP each, best ``scorer``)."""
    selection_thresholds: tuple[float, ...] | None = None
    """``fitness``: the inlier shares summed over these distances; ``None``: the ICP thresholds from the last coarse stage on."""
    icp_thresholds: tuple[float, ...] = (4.0, 2.0, 1.0, 0.6)
    """ICP stages' correspondence distances (sorted, largest first)."""
    icp_max_iteration: int = 30
    """ICP iterations per stage (the finishing stages)."""
    icp_init: str = "centroid"
    """Where ICP starts without RANSAC: ``centroid`` (the centroids aligned) or ``identity``."""
    icp_scaling: bool = False
    """Umeyama's scale inside ICP (shrinks the reference onto partial structures: off)."""
    scale_search: int = 5
    """After ICP: rescalings tried on ``1 +- scale_span`` (0 or 1: no scale search)."""
    scale_span: float = 0.15
    """Half-width of the scale search."""
    scale_refine: int = 2
    """Bisection rounds about the best rescaling (half the spacing each)."""
    scale_selection: str = "score"
    """Which rescaling is kept: ``score`` (the ``scorer``, else Chamfer) or ``chamfer`` (truncated two-sided Chamfer)."""
    scale_source_weight: float = 0.5
    """Weight of the reference side in the scale search's Chamfer."""
    upright_hypotheses: int = 5000
    """Upright RANSAC: hypotheses drawn."""
    upright_score_subset: int = 1000
    """Upright RANSAC: correspondences each hypothesis is scored on."""
    yaw_flips: int = 4
    """Hypotheses per RANSAC pose: its yaw-only projection turned by 360 / yaw_flips degrees steps."""
    project_upright: bool = True
    """Project each 3-D RANSAC pose onto the nearest yaw-only pose (objects stand on a baseplate)."""
    keep_full: bool = False
    """Keep the unprojected 3-D pose as a hypothesis too."""
    refine_max_iteration: int = 10
    """ICP iterations per stage for the hypotheses' coarse stages and the scale search."""
    min_points: int = 10
    """Fewer points than this in either cloud is an error."""
    seed: int = 0
    """RANSAC seed when a call gives none."""

    def __post_init__(self) -> None:
        def put(name, value):
            object.__setattr__(self, name, value)

        if self.method not in METHODS:
            raise ValueError(f"registration method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.icp_init not in ("centroid", "identity"):
            raise ValueError(f"icp_init must be 'centroid' or 'identity', got {self.icp_init!r}")
        thresholds = [float(t) for t in self.icp_thresholds]
        if not thresholds or any(not t > 0 for t in thresholds):
            raise ValueError(f"icp_thresholds must be positive, got {list(self.icp_thresholds)}")
        put("icp_thresholds", tuple(sorted(thresholds, reverse=True)))
        if self.restart_selection not in SELECTIONS:
            raise ValueError(f"restart_selection must be one of {', '.join(SELECTIONS)}, got {self.restart_selection!r}")
        if self.scale_selection not in ("score", "chamfer"):
            raise ValueError(f"scale_selection must be 'score' or 'chamfer', got {self.scale_selection!r}")
        if self.selection_thresholds is not None:
            sel = [float(v) for v in self.selection_thresholds]
            if not sel or any(not v > 0 for v in sel):
                raise ValueError(f"selection_thresholds must be positive distances, got {sel}")
            put("selection_thresholds", tuple(sel))
        for name in ("normal_max_nn", "fpfh_max_nn", "ransac_n", "ransac_max_iteration", "icp_max_iteration",
                     "scale_search", "upright_hypotheses", "upright_score_subset", "ransac_max_points",
                     "ransac_threads", "min_points", "seed"):
            put(name, int(getattr(self, name)))
        for name in ("normal_radius", "fpfh_radius", "ransac_distance", "ransac_edge_length", "ransac_confidence",
                     "scale_span", "scale_source_weight"):
            put(name, float(getattr(self, name)))
        put("ransac_restarts", max(1, int(self.ransac_restarts)))
        put("yaw_flips", max(1, int(self.yaw_flips)))
        put("refine_max_iteration", max(1, int(self.refine_max_iteration)))
        put("scale_refine", max(0, int(self.scale_refine)))
        for name in ("upright", "mutual_filter", "icp_scaling", "project_upright", "keep_full"):
            put(name, bool(getattr(self, name)))

    @property
    def uses_ransac(self) -> bool:
        return self.method in ("ransac", "ransac_icp")

    @property
    def uses_icp(self) -> bool:
        return self.method in ("icp", "ransac_icp")

    def replace(self, **changes) -> RegistrationConfig:
        return dataclasses.replace(self, **changes)


PRESETS: dict[str, RegistrationConfig] = {
    "ours": RegistrationConfig(),
    "paper": RegistrationConfig(
        ransac_restarts=1, yaw_flips=1, project_upright=False, keep_full=False, scale_search=0, icp_init="identity",
    ),
}
"""The two chains Table 2 compares. ``ours``: the defaults (the RANSAC poses projected to upright
ones and turned four ways, the inlier-share selection over several thresholds, the scale search).
``paper``: the paper's literal chain: one RANSAC pose (Open3D FPFH + RANSAC, full 3-D), Open3D's
point-to-point ICP from it over the decreasing thresholds, no scale search; ICP alone starts from
the scaled reference where it is (``icp_init: identity``). ``conf/registration/ours.yaml`` and
``paper.yaml`` hold the same settings (a test compares them)."""


# --------------------------------------------------------------------------- helpers
def yaw_matrix(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    r = np.eye(4)
    r[:2, :2] = [[c, -s], [s, c]]
    return r


def about(point: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """``transform`` (4x4) applied about ``point`` instead of the origin."""
    fwd, back = np.eye(4), np.eye(4)
    fwd[:3, 3], back[:3, 3] = point, -np.asarray(point)
    return fwd @ transform @ back


def upright_projection(transform: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The yaw-only transform closest to ``transform`` (rotation projected onto rotations about
    z, least squares) that moves ``centre`` where ``transform`` moves it."""
    r = np.asarray(transform)[:3, :3]
    t = yaw_matrix(float(np.arctan2(r[1, 0] - r[0, 1], r[0, 0] + r[1, 1])))
    t[:3, 3] = transform_points(np.asarray(centre)[None], transform)[0] - t[:3, :3] @ centre
    return t


def centroid_alignment(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = target.mean(axis=0) - source.mean(axis=0)
    return t


def fit_yaw(src: np.ndarray, dst: np.ndarray, *, scaling: bool = False) -> np.ndarray:
    """Least-squares yaw-about-z rotation + translation (+ uniform scale if ``scaling``)
    mapping ``src`` onto ``dst``: a 2-D Kabsch on the xy components, Umeyama's scale."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    p, q = src - cs, dst - cd
    dot = np.sum(p[:, 0] * q[:, 0] + p[:, 1] * q[:, 1])
    cross = np.sum(p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0])
    theta = np.arctan2(cross, dot)
    t = yaw_matrix(theta)
    if scaling:
        den = float(np.sum(p * p))
        if den > 1e-12:
            # maximise sum q . (s R p): s = (cos*dot + sin*cross + sum pz qz) / |p|^2
            num = np.cos(theta) * dot + np.sin(theta) * cross + float(np.sum(p[:, 2] * q[:, 2]))
            if num > 0:
                t[:3, :3] *= num / den
    t[:3, 3] = cd - t[:3, :3] @ cs
    return t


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


def downsample(points: np.ndarray, v: float) -> np.ndarray:
    """One point (the mean) per occupied cell of size ``v``."""
    cells = np.floor(points / v).astype(np.int64)
    inv, counts = cell_groups(cells)
    out = np.stack([np.bincount(inv, weights=points[:, d], minlength=len(counts)) for d in range(3)], axis=1)
    return out / counts[:, None]


def evaluate(source: np.ndarray, target_tree: cKDTree, transform: np.ndarray, threshold: float) -> tuple[float, float]:
    """(fitness, inlier RMSE) of ``transform`` at ``threshold``, as Open3D defines them."""
    d, _ = target_tree.query(transform_points(source, transform), distance_upper_bound=threshold)
    ok = np.isfinite(d)
    if not ok.any():
        return 0.0, 0.0
    return float(ok.mean()), float(np.sqrt(np.mean(d[ok] ** 2)))


# --------------------------------------------------------------------------- stages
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


def pose_hypotheses(source: np.ndarray, starts: list[np.ndarray], cfg: RegistrationConfig) -> list[tuple[np.ndarray, bool]]:
    """``(transform, upright)`` candidates from the RANSAC poses: each pose (3-D, or yaw-only with
    ``upright``), its yaw-only projection (``project_upright``; the 3-D pose kept too with
    ``keep_full``) and ``yaw_flips - 1`` turns of that about the vertical through its centroid."""
    centre = source.mean(axis=0)
    out: list[tuple[np.ndarray, bool]] = []
    for t in starts:
        bases = [(t, cfg.upright)]
        if cfg.project_upright and not cfg.upright:
            up = (upright_projection(t, centre), True)
            bases = [bases[0], up] if cfg.keep_full else [up]
        for base, up in bases:
            out.append((base, up))
            if cfg.yaw_flips > 1 and up:
                m = transform_points(centre[None], base)[0]
                for k in range(1, cfg.yaw_flips):
                    out.append((about(m, yaw_matrix(2.0 * np.pi * k / cfg.yaw_flips)) @ base, True))
    return out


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


def select_pose(source: np.ndarray, target: np.ndarray, tree: cKDTree, cands: list[tuple[np.ndarray, bool]],
                cfg: RegistrationConfig, scorer: Scorer | None = None) -> tuple[np.ndarray, bool]:
    """The refined pose of the best hypothesis (``restart_selection``) and whether it is upright."""
    selection = cfg.restart_selection
    if selection == "score" and scorer is None:
        selection = "fitness"
    last = cfg.icp_thresholds[-1] if cfg.uses_icp else cfg.ransac_distance
    if selection == "score":
        # refine every hypothesis fully, keep the one the caller's score (S_com) likes best
        if cfg.uses_icp:
            cands = [(icp(source, tree, target, t, cfg.icp_thresholds, cfg, upright=up), up) for t, up in cands]
        scores = [float(scorer(t)) for t, _ in cands]
        return cands[int(np.argmax(scores))]
    if selection == "fitness":
        # refine each start with the coarse ICP stages, keep the pose whose inliers explain
        # both clouds best, finish that one with the fine stages
        ths = cfg.icp_thresholds
        coarse, fine = (ths[:2], ths[2:]) if len(cands) > 1 else ((), ths)
        if cfg.uses_icp and coarse:
            it = cfg.refine_max_iteration
            cands = [(icp(source, tree, target, t, coarse, cfg, upright=up, max_iteration=it), up) for t, up in cands]
        # the inlier share at one threshold saturates on small structures (every roughly overlapping
        # pose explains both clouds within 2 voxels): sum it over the remaining ICP thresholds
        if cfg.selection_thresholds is not None:
            thrs = list(cfg.selection_thresholds)
        elif cfg.uses_icp and coarse:
            thrs = [coarse[-1], *fine]
        else:
            thrs = [last]
        transform, up_best = max(cands, key=lambda c: sum(two_sided_fitness(source, target, tree, c[0], h) for h in thrs))
        if cfg.uses_icp and fine:
            transform = icp(source, tree, target, transform, fine, cfg, upright=up_best)
        return transform, up_best
    # chamfer: refine each start fully, keep the lowest truncated two-sided Chamfer distance
    # (continuous: it still ranks poses of small objects every inlier count calls perfect)
    if cfg.uses_icp:
        cands = [(icp(source, tree, target, t, cfg.icp_thresholds, cfg, upright=up), up) for t, up in cands]
    return min(cands, key=lambda c: truncated_chamfer(source, target, tree, c[0], 2.0 * last))


def scale_search(source: np.ndarray, tree: cKDTree, target: np.ndarray, transform: np.ndarray, threshold: float,
                 cfg: RegistrationConfig, *, upright: bool, scorer: Scorer | None = None) -> np.ndarray:
    """Uniform rescalings of the registered source about its centroid (factors on ``1 +- scale_span``,
    then ``scale_refine`` bisection rounds about the best), each re-fitted by the last two ICP
    stages; keeps the best by ``scorer`` (or, without one, the lowest truncated two-sided Chamfer
    distance): corrects the bias of PCA scaling on incomplete structures."""
    centre = source.mean(axis=0)
    w = cfg.scale_source_weight
    cap = 2.0 * threshold

    def cost(t):
        return -float(scorer(t)) if scorer is not None else truncated_chamfer(source, target, tree, t, cap, w)

    best = [transform, cost(transform), 1.0]
    fine = cfg.icp_thresholds[-2:]

    def trial(m: float) -> None:
        s = scale_about(m, centre)
        t = icp(transform_points(source, s), tree, target, transform, fine, cfg, upright=upright,
                max_iteration=cfg.refine_max_iteration) @ s
        f = cost(t)
        if f < best[1] - 1e-12:
            best[:] = [t, f, m]

    grid = np.linspace(1.0 - cfg.scale_span, 1.0 + cfg.scale_span, cfg.scale_search)
    for m in grid:
        if abs(m - 1.0) > 1e-9:
            trial(float(m))
    # bisection rounds about the best factor so far (half the spacing each round)
    step = float(grid[1] - grid[0]) if len(grid) > 1 else 0.0
    for _ in range(cfg.scale_refine):
        step /= 2.0
        centre_m = best[2]
        for m in (centre_m - step, centre_m + step):
            trial(m)
    return best[0]


# --------------------------------------------------------------------------- registration
class Registration:
    """The registration chain of one :class:`RegistrationConfig` (see the module docstring).

    ``Registration(config)``; ``Registration(method, **changes)`` and ``Registration(**changes)``
    build the config from the defaults (the setting names of :class:`RegistrationConfig`).
    Settings read through as attributes (``registration.method``).
    """

    def __init__(self, config: RegistrationConfig | str | None = None, **changes) -> None:
        if isinstance(config, str):
            changes = {"method": config, **changes}
            config = None
        base = config if config is not None else RegistrationConfig()
        if not isinstance(base, RegistrationConfig):
            raise TypeError(f"Registration takes a RegistrationConfig, got {type(base).__name__}")
        self.config = base.replace(**changes) if changes else base
        self._feature_cache: dict = {}
        self._cache_lock = threading.Lock()

    def __getattr__(self, name: str):
        if name.startswith("_") or name == "config":
            raise AttributeError(name)
        return getattr(self.config, name)

    def __getstate__(self) -> dict:  # the lock does not pickle (spawned match workers)
        return {"config": self.config, "_feature_cache": {}}

    def __setstate__(self, state: dict) -> None:
        self.config = state["config"]
        self._feature_cache = {}
        self._cache_lock = threading.Lock()

    def __repr__(self) -> str:
        return f"Registration(method={self.config.method!r}, upright={self.config.upright})"

    def coarse_voxel(self, n_source: int, n_target: int) -> float:
        return coarse_voxel(self.config, n_source, n_target)

    def _hypotheses(self, source: np.ndarray, starts: list[np.ndarray]) -> list[tuple[np.ndarray, bool]]:
        return pose_hypotheses(source, starts, self.config)

    def _fpfh_cached(self, points: np.ndarray, v: float = 1.0) -> np.ndarray:
        """:func:`fpfh_features` memoised on the cloud's bytes (the incomplete structure is the target
        of every library object of one match: its features are computed once)."""
        key = (hashlib.sha1(np.ascontiguousarray(points).tobytes()).hexdigest(), float(v))
        with self._cache_lock:
            hit = self._feature_cache.get(key)
        if hit is not None:
            return hit
        feats = fpfh_features(points, self.config, v)
        with self._cache_lock:
            if len(self._feature_cache) >= 8:
                self._feature_cache.pop(next(iter(self._feature_cache)))
            self._feature_cache[key] = feats
        return feats

    def __call__(self, source: np.ndarray, target: np.ndarray, *, seed: int | None = None,
                 scorer: Scorer | None = None) -> RegistrationResult:
        """Register ``source`` onto ``target``. ``scorer``: a callable mapping a candidate 4x4 to a
        score, higher is better (the :class:`~.alignment.Aligner` passes the ``S_com`` of the
        resulting target grid), used by ``restart_selection: score`` and the scale search."""
        cfg = self.config
        source = np.asarray(source, dtype=np.float64).reshape(-1, 3)
        target = np.asarray(target, dtype=np.float64).reshape(-1, 3)
        for name, pts in (("reference", source), ("incomplete structure", target)):
            if len(pts) < cfg.min_points:
                raise InferenceError(f"the {name} has {len(pts)} voxel(s); registration needs at least {cfg.min_points}")
            if not np.isfinite(pts).all():
                raise InferenceError(f"the {name} point cloud has non-finite coordinates")
        seed = cfg.seed if seed is None else int(seed)
        seconds: dict[str, float] = {}
        tree = cKDTree(target)
        fallback = None

        if cfg.uses_ransac:
            t0 = time.perf_counter()
            v = coarse_voxel(cfg, len(source), len(target))
            src_c, tgt_c = (source, target) if v <= 1.0 else (downsample(source, v), downsample(target, v))
            fs, ft = fpfh_features(src_c, cfg, v), self._fpfh_cached(tgt_c, v)
            seconds["fpfh"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            starts = [t for r in range(cfg.ransac_restarts)
                      if (t := ransac_pose(src_c, tgt_c, fs, ft, cfg, seed * cfg.ransac_restarts + r, v)) is not None]
            seconds["ransac"] = time.perf_counter() - t0
            if not starts:
                starts, fallback = [centroid_alignment(source, target)], "centroid"
        elif cfg.uses_icp and cfg.icp_init == "centroid":
            starts = [centroid_alignment(source, target)]
        else:
            starts = [np.eye(4)]

        cands = pose_hypotheses(source, starts, cfg) if (cfg.uses_ransac and fallback is None) else \
            [(t, cfg.upright) for t in starts]
        t0 = time.perf_counter()
        transform, up_best = select_pose(source, target, tree, cands, cfg, scorer)
        if cfg.uses_icp:
            seconds["icp"] = time.perf_counter() - t0

        last = cfg.icp_thresholds[-1] if cfg.uses_icp else cfg.ransac_distance
        if cfg.uses_icp and cfg.scale_search > 1 and cfg.scale_span > 0:
            t0 = time.perf_counter()
            transform = scale_search(source, tree, target, transform, last, cfg, upright=up_best,
                                     scorer=scorer if cfg.scale_selection == "score" else None)
            seconds["scale_search"] = time.perf_counter() - t0

        fitness, rmse = evaluate(source, tree, transform, last)
        return RegistrationResult(transform, fitness, rmse, cfg.method, seconds, fallback)
