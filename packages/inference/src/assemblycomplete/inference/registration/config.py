"""The settings of the registration chain (:class:`RegistrationConfig`) and the two chains Table 2
compares (:data:`PRESETS`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..choices import CHAINS, METHODS

SELECTIONS = ("fitness", "chamfer", "score")


@dataclass(frozen=True)
class RegistrationConfig:
    """Every setting of the registration chain, one line each (distances in voxels).

    The defaults are our chain (:data:`PRESETS` ``"ours"``) and the one place they are written:
    the Hydra group ``registration`` is built from :data:`PRESETS` (:mod:`..configs`), its YAML
    files hold only what differs. Fields in the order of the composed config.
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
    restart_selection: str = "fitness"
    """How one hypothesis is chosen: ``fitness`` (coarse ICP each, best two-sided inlier share), ``chamfer`` (full ICP each, lowest truncated Chamfer) or ``score`` (full ICP each, best ``scorer``)."""
    selection_thresholds: tuple[float, ...] | None = None
    """``fitness``: the inlier shares summed over these distances; ``None``: the ICP thresholds from the last coarse stage on."""
    ransac_max_points: int = 800
    """Clouds above this many points are downsampled for FPFH and RANSAC only."""
    ransac_threads: int = 1
    """Open3D threads during RANSAC: 1 makes it reproducible (its TBB threads race otherwise); 0 leaves Open3D's default."""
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
    scale_refine: int = 2
    """Bisection rounds about the best rescaling (half the spacing each)."""
    scale_selection: str = "score"
    """Which rescaling is kept: ``score`` (the ``scorer``, else Chamfer) or ``chamfer`` (truncated two-sided Chamfer)."""
    scale_span: float = 0.15
    """Half-width of the scale search."""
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


PRESETS: dict[str, RegistrationConfig] = dict(zip(CHAINS, (
    RegistrationConfig(),  # ours
    RegistrationConfig(  # the paper's
        ransac_restarts=1, yaw_flips=1, project_upright=False, keep_full=False, scale_search=0, icp_init="identity",
    ),
), strict=True))
"""The two chains Table 2 compares. ``ours``: the defaults (the RANSAC poses projected to upright
ones and turned four ways, the inlier-share selection over several thresholds, the scale search).
``paper``: the paper's literal chain: one RANSAC pose (Open3D FPFH + RANSAC, full 3-D), Open3D's
point-to-point ICP from it over the decreasing thresholds, no scale search; ICP alone starts from
the scaled reference where it is (``icp_init: identity``). The one source of both: the Hydra
options ``registration=ours`` and ``registration=paper`` are built from them (:mod:`..configs`)."""
