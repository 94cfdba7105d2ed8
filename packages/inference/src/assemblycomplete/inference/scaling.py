"""PCA scaling of a reference point cloud to an incomplete one (paper eq. 1).

The incomplete structure is already built, so it is never scaled; the reference is scaled
uniformly about its own centroid by

    s = max_i sqrt(sigma_query,i) / sqrt(sigma_ref,i)

where ``sigma_*,i`` is the explained variance (covariance eigenvalue) along the i-th
principal component, components sorted by decreasing variance. Taking the maximum makes
the factor follow the axis the missing features shrink least (a chair without its backrest
keeps its full width and depth but loses height).

Degenerate clouds (a flat layer has zero variance along one component): components whose
reference variance is below ``eps`` are left out of the maximum. If no component is left,
or the factor is not finite, :class:`~.pointcloud.InferenceError` says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .pointcloud import InferenceError


def explained_variance(points: np.ndarray) -> np.ndarray:
    """Covariance eigenvalues of ``(n, 3)`` points, largest first (the PCA explained variance)."""
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 2:
        return np.zeros(3)
    centred = pts - pts.mean(axis=0)
    cov = centred.T @ centred / (len(pts) - 1)
    return np.clip(np.linalg.eigvalsh(cov)[::-1], 0.0, None)


def pca_scale_factor(query: np.ndarray, reference: np.ndarray, *, eps: float = 1e-9) -> float:
    """Paper eq. 1: the factor that scales ``reference`` to the size of ``query``."""
    sq = explained_variance(query)
    sr = explained_variance(reference)
    ok = sr > eps
    if not ok.any():
        raise InferenceError(
            f"cannot PCA-scale a reference of {len(reference)} point(s) with no spread (all variances ~0)"
        )
    s = float(np.max(np.sqrt(sq[ok]) / np.sqrt(sr[ok])))
    if not np.isfinite(s) or s <= 0:
        raise InferenceError(
            f"PCA scaling gave no usable factor ({s}) for a query of {len(query)} point(s) "
            "(the query has no spread)"
        )
    return s


def scale_about(factor: float, centre: np.ndarray) -> np.ndarray:
    """The 4x4 transform scaling by ``factor`` about ``centre``."""
    t = np.eye(4)
    t[:3, :3] *= factor
    t[:3, 3] = (1.0 - factor) * np.asarray(centre, dtype=np.float64)
    return t


@dataclass(frozen=True)
class ScaleResult:
    factor: float
    transform: np.ndarray
    """4x4: uniform scale about the reference centroid."""


class PCAScaler:
    """Scales a reference cloud to the query (``enabled=False``: factor 1, the 'no scaling' ablation)."""

    def __init__(self, enabled: bool = True, eps: float = 1e-9) -> None:
        self.enabled = bool(enabled)
        self.eps = float(eps)

    def __call__(self, reference: np.ndarray, query: np.ndarray) -> ScaleResult:
        centre = np.asarray(reference, dtype=np.float64).mean(axis=0)
        factor = pca_scale_factor(query, reference, eps=self.eps) if self.enabled else 1.0
        return ScaleResult(factor, scale_about(factor, centre))

    def __repr__(self) -> str:
        return f"PCAScaler(enabled={self.enabled})"
