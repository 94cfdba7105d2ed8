"""The registration chain of one :class:`~.config.RegistrationConfig` (:class:`Registration`) and
its result."""

from __future__ import annotations

import hashlib
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ..pointcloud import InferenceError
from .config import RegistrationConfig
from .poses import centroid_alignment, pose_hypotheses
from .ransac import coarse_voxel, downsample, fpfh_features, ransac_pose
from .scores import Scorer, evaluate
from .selection import scale_search, select_pose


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
