"""Rigid registration of a (scaled) reference cloud onto the incomplete structure.

Stages (paper section IV-A-2), each switchable by ``method``:

* ``none``: the identity (the reference stays where it is);
* ``ransac``: FPFH features (``open3d.pipelines.registration.compute_fpfh_feature``) and
  RANSAC on feature correspondences
  (``registration_ransac_based_on_feature_matching``, seeded through
  ``open3d.utility.random.seed``) for a coarse pose;
* ``icp``: point-to-point ICP over several decreasing distance thresholds, started from
  the centroid alignment (``icp_init="centroid"``) or the identity (``"identity"``);
* ``ransac_icp``: RANSAC, then the ICP cascade started from the RANSAC pose (the paper).

With RANSAC, every RANSAC pose is projected onto the nearest yaw-only pose and turned by
multiples of 90 degrees (``project_upright``, ``yaw_flips``); the hypotheses are refined by
the coarse ICP stages and the one with the best two-sided inlier share is finished. The
scale search after ICP keeps the rescaling the caller's ``scorer`` (the ``S_com`` of the
target grid, from :class:`~.matching.Aligner`) rates best (``scale_selection``).

``upright=True`` (beyond the paper: objects stand on a baseplate) restricts the rotation
to a yaw about z. Open3D has no such estimator, so both stages are done here in numpy:
RANSAC draws pairs of FPFH correspondences, fits the yaw by a 2-D Kabsch on their xy
components and the translation from their centroids, scores each hypothesis by its inlier
correspondences and refits on the inliers of the best; ICP alternates nearest neighbours
(``scipy.spatial.cKDTree``) with the same yaw-only least-squares fit. Same seed, same pose.

All distances are in voxel units. Inputs with fewer than ``min_points`` points raise
:class:`~.pointcloud.InferenceError` before Open3D sees them; a RANSAC that finds no
consistent correspondence falls back to the centroid alignment (``result.fallback``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from .pointcloud import InferenceError, cell_groups, to_o3d, transform_points

METHODS = ("none", "ransac", "icp", "ransac_icp")
SELECTIONS = ("fitness", "chamfer", "score")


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


# --------------------------------------------------------------------------- registration
class Registration:
    """Configurable FPFH + RANSAC + ICP registration (see the module docstring)."""

    def __init__(
        self,
        method: str = "ransac_icp",
        *,
        upright: bool = False,
        normal_radius: float = 2.5,
        normal_max_nn: int = 30,
        fpfh_radius: float = 5.0,
        fpfh_max_nn: int = 100,
        ransac_distance: float = 1.5,
        ransac_n: int = 3,
        ransac_edge_length: float = 0.9,
        ransac_max_iteration: int = 20_000,
        ransac_confidence: float = 0.999,
        mutual_filter: bool = False,
        icp_thresholds: Sequence[float] = (4.0, 2.0, 1.0, 0.6),
        icp_max_iteration: int = 30,
        icp_init: str = "centroid",
        icp_scaling: bool = False,
        ransac_restarts: int = 2,
        ransac_max_points: int = 800,
        restart_selection: str = "fitness",
        ransac_threads: int = 1,
        scale_search: int = 5,
        scale_span: float = 0.15,
        scale_source_weight: float = 0.5,
        upright_hypotheses: int = 5000,
        upright_score_subset: int = 1000,
        yaw_flips: int = 4,
        project_upright: bool = True,
        keep_full: bool = False,
        scale_selection: str = "score",
        refine_max_iteration: int = 10,
        scale_refine: int = 2,
        selection_thresholds: Sequence[float] | None = None,
        min_points: int = 10,
        seed: int = 0,
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"registration method must be one of {', '.join(METHODS)}, got {method!r}")
        if icp_init not in ("centroid", "identity"):
            raise ValueError(f"icp_init must be 'centroid' or 'identity', got {icp_init!r}")
        thresholds = [float(t) for t in icp_thresholds]
        if not thresholds or any(t <= 0 for t in thresholds):
            raise ValueError(f"icp_thresholds must be positive, got {list(icp_thresholds)}")
        self.method = method
        self.upright = bool(upright)
        self.normal_radius = float(normal_radius)
        self.normal_max_nn = int(normal_max_nn)
        self.fpfh_radius = float(fpfh_radius)
        self.fpfh_max_nn = int(fpfh_max_nn)
        self.ransac_distance = float(ransac_distance)
        self.ransac_n = int(ransac_n)
        self.ransac_edge_length = float(ransac_edge_length)
        self.ransac_max_iteration = int(ransac_max_iteration)
        self.ransac_confidence = float(ransac_confidence)
        self.mutual_filter = bool(mutual_filter)
        self.icp_thresholds = sorted(thresholds, reverse=True)
        self.icp_max_iteration = int(icp_max_iteration)
        self.icp_init = icp_init
        self.icp_scaling = bool(icp_scaling)
        self.ransac_restarts = max(1, int(ransac_restarts))
        self.ransac_max_points = int(ransac_max_points)
        if restart_selection not in SELECTIONS:
            raise ValueError(f"restart_selection must be one of {', '.join(SELECTIONS)}, got {restart_selection!r}")
        self.restart_selection = restart_selection
        self.ransac_threads = int(ransac_threads)
        self.scale_search = int(scale_search)
        self.scale_span = float(scale_span)
        self.scale_source_weight = float(scale_source_weight)
        self.upright_hypotheses = int(upright_hypotheses)
        self.upright_score_subset = int(upright_score_subset)
        self.yaw_flips = max(1, int(yaw_flips))
        self.project_upright = bool(project_upright)
        self.keep_full = bool(keep_full)
        if scale_selection not in ("score", "chamfer"):
            raise ValueError(f"scale_selection must be 'score' or 'chamfer', got {scale_selection!r}")
        self.scale_selection = scale_selection
        self.refine_max_iteration = max(1, int(refine_max_iteration))
        self.scale_refine = max(0, int(scale_refine))
        if selection_thresholds is not None:
            selection_thresholds = [float(v) for v in selection_thresholds]
            if not selection_thresholds or any(not v > 0 for v in selection_thresholds):
                raise ValueError(f"selection_thresholds must be positive distances, got {selection_thresholds}")
        self.selection_thresholds = selection_thresholds
        self._feature_cache: dict = {}
        self.min_points = int(min_points)
        self.seed = int(seed)

    def __repr__(self) -> str:
        return f"Registration(method={self.method!r}, upright={self.upright})"

    @property
    def uses_ransac(self) -> bool:
        return self.method in ("ransac", "ransac_icp")

    @property
    def uses_icp(self) -> bool:
        return self.method in ("icp", "ransac_icp")

    # ---------------------------------------------------------------- public entry
    def __call__(self, source: np.ndarray, target: np.ndarray, *, seed: int | None = None,
                 scorer=None) -> RegistrationResult:
        """Register ``source`` onto ``target``. ``scorer`` (``restart_selection: score``): a callable
        mapping a candidate 4x4 to a score, higher is better (the :class:`~.matching.Aligner`
        passes the ``S_com`` of the resulting target grid); without one, ``score`` selects by
        the two-sided fitness."""
        source = np.asarray(source, dtype=np.float64).reshape(-1, 3)
        target = np.asarray(target, dtype=np.float64).reshape(-1, 3)
        for name, pts in (("reference", source), ("incomplete structure", target)):
            if len(pts) < self.min_points:
                raise InferenceError(
                    f"the {name} has {len(pts)} voxel(s); registration needs at least {self.min_points}"
                )
            if not np.isfinite(pts).all():
                raise InferenceError(f"the {name} point cloud has non-finite coordinates")
        seed = self.seed if seed is None else int(seed)
        seconds: dict[str, float] = {}
        tree = cKDTree(target)
        transform = np.eye(4)
        fallback = None

        if self.uses_ransac:
            t0 = time.perf_counter()
            v = self.coarse_voxel(len(source), len(target))
            src_c, tgt_c = (source, target) if v <= 1.0 else (downsample(source, v), downsample(target, v))
            fs, ft = self._fpfh(src_c, v), self._fpfh_cached(tgt_c, v)
            seconds["fpfh"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            starts = []
            for r in range(self.ransac_restarts):
                s_r = seed * self.ransac_restarts + r
                if self.upright:
                    t = self._ransac_upright(src_c, tgt_c, fs, ft, s_r, v)
                else:
                    t = self._ransac_o3d(src_c, tgt_c, fs, ft, s_r, v)
                if t is not None:
                    starts.append(t)
            seconds["ransac"] = time.perf_counter() - t0
            if not starts:
                starts, fallback = [centroid_alignment(source, target)], "centroid"
        elif self.uses_icp and self.icp_init == "centroid":
            starts = [centroid_alignment(source, target)]
        else:
            starts = [np.eye(4)]

        last = self.icp_thresholds[-1] if self.uses_icp else self.ransac_distance
        # hypotheses: each RANSAC pose (3-D, or yaw-only when ``upright``), its yaw-only projection
        # (``project_upright``) and ``yaw_flips`` - 1 turns about the vertical through its centroid
        cands = self._hypotheses(source, starts) if (self.uses_ransac and fallback is None) else \
            [(t, self.upright) for t in starts]
        t0 = time.perf_counter()
        selection = self.restart_selection
        if selection == "score" and scorer is None:
            selection = "fitness"
        if selection == "score":
            # refine every hypothesis fully, keep the one the caller's score (S_com) likes best
            if self.uses_icp:
                cands = [(self._icp(source, tree, target, t, self.icp_thresholds, up), up) for t, up in cands]
            scores = [float(scorer(t)) for t, _ in cands]
            transform, up_best = cands[int(np.argmax(scores))]
        elif selection == "fitness":
            # refine each start with the coarse ICP stages, keep the pose whose inliers explain
            # both clouds best, finish that one with the fine stages
            coarse, fine = (self.icp_thresholds[:2], self.icp_thresholds[2:]) if len(cands) > 1 else ([], self.icp_thresholds)
            if self.uses_icp and coarse:
                it = self.refine_max_iteration
                cands = [(self._icp(source, tree, target, t, coarse, up, it), up) for t, up in cands]
            # the inlier share at one threshold saturates on small structures (every roughly overlapping
            # pose explains both clouds within 2 voxels): sum it over the remaining ICP thresholds
            if self.selection_thresholds is not None:
                thrs = self.selection_thresholds
            elif self.uses_icp and coarse:
                thrs = [coarse[-1], *fine]
            else:
                thrs = [last]
            transform, up_best = max(cands, key=lambda c: sum(two_sided_fitness(source, target, tree, c[0], h) for h in thrs))
            if self.uses_icp and fine:
                transform = self._icp(source, tree, target, transform, fine, up_best)
        else:
            # refine each start fully, keep the lowest truncated two-sided Chamfer distance
            # (continuous: it still ranks poses of small objects every inlier count calls perfect)
            if self.uses_icp:
                cands = [(self._icp(source, tree, target, t, self.icp_thresholds, up), up) for t, up in cands]
            transform, up_best = min(cands, key=lambda c: truncated_chamfer(source, target, tree, c[0], 2.0 * last))
        if self.uses_icp:
            seconds["icp"] = time.perf_counter() - t0

        if self.uses_icp and self.scale_search > 1 and self.scale_span > 0:
            t0 = time.perf_counter()
            transform = self._refine_scale(source, tree, target, transform, last, up_best,
                                           scorer if self.scale_selection == "score" else None)
            seconds["scale_search"] = time.perf_counter() - t0

        fitness, rmse = evaluate(source, tree, transform, last)
        return RegistrationResult(transform, fitness, rmse, self.method, seconds, fallback)

    def _hypotheses(self, source: np.ndarray, starts: list[np.ndarray]) -> list[tuple[np.ndarray, bool]]:
        """``(transform, upright)`` candidates from the RANSAC poses (see :meth:`__call__`)."""
        centre = source.mean(axis=0)
        out: list[tuple[np.ndarray, bool]] = []
        for t in starts:
            bases = [(t, self.upright)]
            if self.project_upright and not self.upright:
                up = (upright_projection(t, centre), True)
                bases = [bases[0], up] if self.keep_full else [up]
            for base, up in bases:
                out.append((base, up))
                if self.yaw_flips > 1 and up:
                    m = transform_points(centre[None], base)[0]
                    for k in range(1, self.yaw_flips):
                        out.append((about(m, yaw_matrix(2.0 * np.pi * k / self.yaw_flips)) @ base, True))
        return out

    def _icp(self, source, tree, target, init, thresholds, upright: bool | None = None,
             max_iteration: int | None = None) -> np.ndarray:
        it = self.icp_max_iteration if max_iteration is None else int(max_iteration)
        if self.upright if upright is None else upright:
            return self._icp_upright(source, tree, target, init, thresholds, it)
        return self._icp_o3d(source, target, init, thresholds, it)

    def _refine_scale(self, source, tree, target, transform, thr, upright: bool | None = None,
                      scorer=None) -> np.ndarray:
        """Try uniform rescalings of the registered source about its centroid (factors in
        ``1 +- scale_span``), re-run the last ICP stages from each and keep the lowest
        truncated two-sided Chamfer distance: corrects the bias of PCA scaling on incomplete
        structures."""
        centre = source.mean(axis=0)
        w = self.scale_source_weight
        cap = 2.0 * thr
        def cost(t):
            return -float(scorer(t)) if scorer is not None else truncated_chamfer(source, target, tree, t, cap, w)

        best = [transform, cost(transform), 1.0]
        fine = self.icp_thresholds[-2:]

        def trial(m: float) -> None:
            s = np.eye(4)
            s[:3, :3] *= m
            s[:3, 3] = (1.0 - m) * centre
            cand_src = transform_points(source, s)
            t = self._icp(cand_src, tree, target, transform, fine, upright, self.refine_max_iteration) @ s
            f = cost(t)
            if f < best[1] - 1e-12:
                best[:] = [t, f, m]

        grid = np.linspace(1.0 - self.scale_span, 1.0 + self.scale_span, self.scale_search)
        for m in grid:
            if abs(m - 1.0) > 1e-9:
                trial(float(m))
        # bisection rounds about the best factor so far (half the spacing each round)
        step = float(grid[1] - grid[0]) if len(grid) > 1 else 0.0
        for _ in range(self.scale_refine):
            step /= 2.0
            centre_m = best[2]
            for m in (centre_m - step, centre_m + step):
                trial(m)
        return best[0]

    # ---------------------------------------------------------------- stages
    def coarse_voxel(self, n_source: int, n_target: int) -> float:
        """Cell size of the clouds FPFH + RANSAC see: 1 (every voxel) unless a cloud has more than
        ``ransac_max_points`` points, then ``sqrt(n / ransac_max_points)`` (rounded up to 0.25):
        the structures are mostly thin, so their point count grows with area."""
        n = max(n_source, n_target)
        if self.ransac_max_points <= 0 or n <= self.ransac_max_points:
            return 1.0
        return float(np.ceil(4.0 * np.sqrt(n / self.ransac_max_points)) / 4.0)

    def _fpfh(self, points: np.ndarray, v: float = 1.0) -> np.ndarray:
        """``(n, 33)`` FPFH descriptors (Open3D); radii in voxels, times the coarse cell size ``v``."""
        import open3d as o3d

        pcd = to_o3d(points)
        pcd.estimate_normals(
            o3d.geometry.KDTreeSearchParamHybrid(radius=self.normal_radius * v, max_nn=self.normal_max_nn)
        )
        feat = o3d.pipelines.registration.compute_fpfh_feature(
            pcd, o3d.geometry.KDTreeSearchParamHybrid(radius=self.fpfh_radius * v, max_nn=self.fpfh_max_nn)
        )
        return np.asarray(feat.data).T.copy()

    def _fpfh_cached(self, points: np.ndarray, v: float = 1.0) -> np.ndarray:
        """:meth:`_fpfh` memoised on the cloud's bytes (the incomplete structure is the target
        of every library object of one match: its features are computed once)."""
        import hashlib

        key = (hashlib.sha1(np.ascontiguousarray(points).tobytes()).hexdigest(), float(v))
        if key not in self._feature_cache:
            if len(self._feature_cache) >= 8:
                self._feature_cache.pop(next(iter(self._feature_cache)))
            self._feature_cache[key] = self._fpfh(points, v)
        return self._feature_cache[key]

    def _ransac_o3d(self, source, target, fs, ft, seed, v: float = 1.0) -> np.ndarray | None:
        import open3d as o3d

        reg = o3d.pipelines.registration
        fsrc, ftgt = reg.Feature(), reg.Feature()
        fsrc.data = np.ascontiguousarray(fs.T)
        ftgt.data = np.ascontiguousarray(ft.T)
        # Open3D's RANSAC is parallel (TBB) and then not reproducible even with a fixed seed:
        # run it on ``ransac_threads`` threads (1: same seed, same pose), then restore the limit.
        previous = o3d.utility.get_max_threads() if self.ransac_threads else None
        if self.ransac_threads:
            o3d.utility.set_max_threads(self.ransac_threads)
        try:
            o3d.utility.random.seed(seed)
            result = self._o3d_ransac_call(reg, source, target, fsrc, ftgt, v)
        finally:
            if previous is not None:
                o3d.utility.set_max_threads(previous)
        if len(result.correspondence_set) == 0 or not np.isfinite(result.transformation).all():
            return None
        return np.asarray(result.transformation).copy()

    def _o3d_ransac_call(self, reg, source, target, fsrc, ftgt, v):
        return reg.registration_ransac_based_on_feature_matching(
            to_o3d(source),
            to_o3d(target),
            fsrc,
            ftgt,
            self.mutual_filter,
            self.ransac_distance * v,
            reg.TransformationEstimationPointToPoint(False),
            self.ransac_n,
            [
                reg.CorrespondenceCheckerBasedOnEdgeLength(self.ransac_edge_length),
                reg.CorrespondenceCheckerBasedOnDistance(self.ransac_distance * v),
            ],
            reg.RANSACConvergenceCriteria(self.ransac_max_iteration, self.ransac_confidence),
        )

    def _icp_o3d(self, source, target, init, thresholds, max_iteration: int | None = None) -> np.ndarray:
        import open3d as o3d

        reg = o3d.pipelines.registration
        src, tgt = to_o3d(source), to_o3d(target)
        transform = np.asarray(init, dtype=np.float64)
        for thr in thresholds:
            res = reg.registration_icp(
                src,
                tgt,
                thr,
                transform,
                reg.TransformationEstimationPointToPoint(self.icp_scaling),
                reg.ICPConvergenceCriteria(max_iteration=max_iteration or self.icp_max_iteration),
            )
            if len(res.correspondence_set) >= 3 and np.isfinite(res.transformation).all():
                transform = np.asarray(res.transformation).copy()
        return transform

    # ---------------------------------------------------------------- upright (yaw-only) variants
    def _correspondences(self, fs: np.ndarray, ft: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        _, j = cKDTree(ft).query(fs, k=1)
        i = np.arange(len(fs))
        if self.mutual_filter:
            _, back = cKDTree(fs).query(ft, k=1)
            keep = back[j] == i
            if keep.sum() >= 2:
                i, j = i[keep], j[keep]
        return i, j

    def _ransac_upright(self, source, target, fs, ft, seed, v: float = 1.0) -> np.ndarray | None:
        rng = np.random.default_rng(seed)
        ci, cj = self._correspondences(fs, ft)
        cs, ct = source[ci], target[cj]
        n = len(ci)
        if n < 2:
            return None
        best_t, best_score = None, -1
        dist = self.ransac_distance * v
        d2 = dist**2
        # hypotheses are scored on a fixed random subset of the correspondences (memory: batch x subset)
        sub = rng.permutation(n)[: self.upright_score_subset]
        ss, st = cs[sub], ct[sub]
        batch = 256
        tries = max(1, min(self.ransac_max_iteration, self.upright_hypotheses))
        for start in range(0, tries, batch):
            m = min(batch, tries - start)
            a = rng.integers(0, n, size=m)
            b = rng.integers(0, n, size=m)
            ps, pt = cs[b] - cs[a], ct[b] - ct[a]
            ls, lt = np.linalg.norm(ps[:, :2], axis=1), np.linalg.norm(pt[:, :2], axis=1)
            good = (np.minimum(ls, lt) > 1e-6) & (np.minimum(ls, lt) >= self.ransac_edge_length * np.maximum(ls, lt))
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

    def _icp_upright(self, source, tree: cKDTree, target, init, thresholds, max_iteration: int | None = None) -> np.ndarray:
        transform = np.asarray(init, dtype=np.float64).copy()
        for thr in thresholds:
            prev = None
            for _ in range(max_iteration or self.icp_max_iteration):
                moved = transform_points(source, transform)
                d, j = tree.query(moved, distance_upper_bound=thr)
                ok = np.isfinite(d)
                if ok.sum() < 3:
                    break
                transform = fit_yaw(source[ok], target[j[ok]], scaling=self.icp_scaling)
                rmse = float(np.sqrt(np.mean(d[ok] ** 2)))
                if prev is not None and abs(prev - rmse) < 1e-6:
                    break
                prev = rmse
        return transform
