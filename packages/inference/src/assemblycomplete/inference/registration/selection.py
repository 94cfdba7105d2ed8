"""Choosing among the pose hypotheses (:func:`select_pose`) and the scale search after ICP
(:func:`scale_search`)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..pointcloud import transform_points
from ..scaling import scale_about
from .config import RegistrationConfig
from .icp import icp
from .scores import Scorer, truncated_chamfer, two_sided_fitness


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
