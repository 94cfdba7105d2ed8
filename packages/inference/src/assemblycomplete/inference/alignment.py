"""One reference aligned onto an incomplete structure: the paper's inference chain.

:class:`Aligner` runs it for one reference: (optional initial pose) -> PCA scaling about the
reference centroid -> registration (:mod:`.registration`: RANSAC / ICP / both / none) ->
target grid on the workspace, standing on the incomplete structure's ground -> ``S_com``
between the incomplete structure and the target grid (and, with ``partial=True``, the
partial ``S_com`` of :mod:`.partial`). :class:`~.matching.Matcher` runs it over a library.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from assemblycomplete.geometry.similarity import s_com as _plain_s_com

from .partial import ReferenceFeatures, score_placed
from .pointcloud import InferenceError, as_grid, cell_groups, sample_voxels, transform_points, voxel_centres
from .registration import Registration, RegistrationConfig, RegistrationResult
from .scaling import PCAScaler
from .target import ground_layer, target_grid, uniform_scale

STAGES = ("scaling", "fpfh", "ransac", "icp", "target", "similarity")
"""The stages whose seconds an :class:`Alignment` records (``scale_search`` and ``partial`` too when they ran)."""


def _s_com(a: np.ndarray, b: np.ndarray, alpha: float, beta: float) -> float:
    return float(_plain_s_com(a, b, alpha=alpha, beta=beta))


def resample_unit(points: np.ndarray) -> np.ndarray:
    """One point per unit cell (the mean of the points in it): the density of a voxel-centre
    cloud (scale the points by ``d`` first, and the result by ``1 / d``, for cells of ``1 / d``)."""
    cells = np.floor(points).astype(np.int64)
    inv, counts = cell_groups(cells)
    out = np.zeros((len(counts), 3))
    for d in range(3):
        out[:, d] = np.bincount(inv, weights=points[:, d], minlength=len(counts))
    return out / counts[:, None]


@dataclass
class Alignment:
    """One reference aligned onto one incomplete structure."""

    name: str | None
    category: str | None
    s_com: float
    scale: float
    """Overall uniform scale of ``transform`` (the PCA factor, times ICP's if it scales)."""
    transform: np.ndarray
    """4x4 from the reference's own voxel coordinates to the workspace (initial pose included)."""
    target: np.ndarray
    """The aligned reference as a bool grid on the workspace."""
    registration: RegistrationResult
    clipped: int
    seconds: dict[str, float] = field(default_factory=dict)
    s_com_partial: float | None = None
    """``S_com`` with the reference's closest partial build (:mod:`.partial`), when computed."""
    kept: list[str] | None = None
    """The features of that partial build."""

    def score(self, ranking: str) -> float:
        """The value ``ranking`` sorts by: ``"s_com"``, ``"partial"`` or ``"blend"`` (the geometric
        mean of the two; both are the plain ``S_com`` when no partial score was computed)."""
        partial = self.s_com if self.s_com_partial is None else self.s_com_partial
        if ranking == "partial":
            return partial
        if ranking == "blend":
            return float(np.sqrt(max(self.s_com, 0.0) * max(partial, 0.0)))
        if ranking == "s_com":
            return self.s_com
        raise ValueError(f"unknown ranking {ranking!r} (known: s_com, partial, blend)")

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "category": self.category, "s_com": self.s_com}
        if self.s_com_partial is not None:
            out["s_com_partial"] = self.s_com_partial
            out["kept"] = list(self.kept or [])
        return out


class Aligner:
    """Scale, register and voxelise one reference onto an incomplete structure."""

    def __init__(
        self,
        scaling: PCAScaler | None = None,
        registration: Registration | RegistrationConfig | None = None,
        *,
        resample: bool = True,
        ground: bool = True,
        alpha: float = 0.5,
        beta: float = 0.5,
        dense_below: int = 0,
        dense_per_axis: int = 2,
        coverage_floor: float = 0.9,
        standing: bool = True,
    ) -> None:
        self.coverage_floor = float(coverage_floor)
        self.standing = bool(standing)
        """Partial S_com: only partial builds that stand (every piece reaching the query's lowest
        layer, :meth:`~.partial.PartialScorer.stands`) are searched."""
        self.dense_below = int(dense_below)
        self.dense_per_axis = max(1, int(dense_per_axis))
        self.scaling = scaling if scaling is not None else PCAScaler()
        if isinstance(registration, RegistrationConfig):
            registration = Registration(registration)
        self.registration = registration if registration is not None else Registration()
        self.resample = bool(resample)
        self.ground = bool(ground)
        self.alpha = float(alpha)
        self.beta = float(beta)

    def __repr__(self) -> str:
        return f"Aligner({self.scaling!r}, {self.registration!r}, resample={self.resample}, ground={self.ground})"

    def _clouds(self, ref_grid: np.ndarray, q_grid: np.ndarray, q_pts: np.ndarray, t_init: np.ndarray,
                prescaled: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(source, target, t_pre)``: the reference's cloud moved by ``t_init`` and PCA-scaled
        (resampled to one point per unit cell), the query's cloud, and the pose ``t_pre`` applied
        to the reference before registration."""
        ref_pts = transform_points(voxel_centres(ref_grid), t_init)
        scaled = PCAScaler(enabled=False)(ref_pts, q_pts) if prescaled else self.scaling(ref_pts, q_pts)
        t_pre = scaled.transform @ t_init
        # small structures: register denser clouds (dense_per_axis^3 points per voxel)
        d = self.dense_per_axis if len(q_pts) < self.dense_below else 1
        tgt = sample_voxels(q_grid, d) if d > 1 else q_pts
        if (self.resample and abs(scaled.factor - 1.0) > 1e-9) or d > 1:
            k = max(1, int(np.ceil(scaled.factor * d)))
            src = resample_unit(transform_points(sample_voxels(ref_grid, k), t_pre) * d) / d
        else:
            src = transform_points(ref_pts, scaled.transform)
        return src, tgt, t_pre

    def _scorer(self, ref_grid: np.ndarray, q_grid: np.ndarray, t_pre: np.ndarray, ground,
                feats: ReferenceFeatures | None):
        """The registration's scorer: a candidate 4x4 -> the ``S_com`` (partial with ``feats``) of the
        target grid it gives (how the library is ranked), less 1 below the coverage floor."""

        def scorer(t: np.ndarray) -> float:
            if feats is None:
                g = target_grid(ref_grid, t @ t_pre, q_grid.shape, ground=ground, warn=False).grid
                sc = _s_com(q_grid, g, self.alpha, self.beta)
            else:
                grids, placed = feats.place(t @ t_pre, q_grid.shape, ground=ground)
                g = placed.grid
                sc = score_placed(q_grid, grids, alpha=self.alpha, beta=self.beta, standing=self.standing).s_com
            if self.coverage_floor > 0:
                cov = np.count_nonzero(g & q_grid) / max(1, np.count_nonzero(q_grid))
                if cov < self.coverage_floor:
                    sc -= 1.0
            return sc

        return scorer

    def align(
        self,
        reference,
        query,
        *,
        initial: np.ndarray | None = None,
        seed: int | None = None,
        similarity: bool = True,
        name: str | None = None,
        category: str | None = None,
        partial: bool = False,
        prescaled: bool = False,
    ) -> Alignment:
        """Align ``reference`` (Assembly or bool grid) onto ``query`` (Assembly or bool grid).

        ``initial``: a 4x4 pose applied to the reference first (the Table 2 trials start the
        reference from a random yaw and offset; the matcher starts it from the coarse pass's pose).
        ``prescaled``: ``initial`` already sizes the reference, so the PCA scaling is skipped. ``partial``: the scale search maximises the
        partial ``S_com`` (:mod:`.partial`) instead of the plain one, and the result carries it
        (``s_com_partial``, ``kept``): the alignment serves the criterion the library is ranked by.
        """
        name = name if name is not None else getattr(reference, "name", None)
        category = category if category is not None else getattr(reference, "category", None)
        ref_grid, q_grid = as_grid(reference), as_grid(query)
        seconds = dict.fromkeys(STAGES, 0.0)
        q_pts = voxel_centres(q_grid)
        if len(q_pts) == 0:
            raise InferenceError("the incomplete structure is empty")
        if not ref_grid.any():
            raise InferenceError(f"reference {name!r} is empty")
        t_init = np.eye(4) if initial is None else np.asarray(initial, dtype=np.float64)

        t0 = time.perf_counter()
        src, tgt, t_pre = self._clouds(ref_grid, q_grid, q_pts, t_init, prescaled)
        seconds["scaling"] = time.perf_counter() - t0

        ground = ground_layer(q_grid) if self.ground else None

        feats = ReferenceFeatures.of(reference) if partial else None
        scorer = self._scorer(ref_grid, q_grid, t_pre, ground, feats)
        reg = self.registration(src, tgt, seed=seed, scorer=scorer)
        for stage, sec in reg.seconds.items():
            seconds[stage] = seconds.get(stage, 0.0) + sec

        t0 = time.perf_counter()
        full = reg.transform @ t_pre
        if feats is None:
            tg = target_grid(ref_grid, full, q_grid.shape, ground=ground, warn=False)
        else:  # the same target grid, and the placed features beside it
            grids, tg = feats.place(full, q_grid.shape, ground=ground)
        seconds["target"] = time.perf_counter() - t0

        s = 0.0
        if similarity:
            t0 = time.perf_counter()
            s = _s_com(q_grid, tg.grid, self.alpha, self.beta)
            seconds["similarity"] = time.perf_counter() - t0
        out = Alignment(name, category, s, uniform_scale(tg.transform), tg.transform, tg.grid, reg, tg.clipped, seconds)
        if feats is not None and similarity:
            t0 = time.perf_counter()
            p = score_placed(q_grid, grids, alpha=self.alpha, beta=self.beta, standing=self.standing)
            out.s_com_partial, out.kept = p.s_com, p.kept
            seconds["partial"] = time.perf_counter() - t0
        return out
