"""Shape similarity of voxel sets (paper eq. 2-3), made exact.

A voxel set V is a boolean occupancy grid (or, where natural, an ``(n, 3)`` array of
integer cell coordinates). Its point cloud is the set of the centres of **all** its
occupied voxels, not only the surface ones: this keeps every metric exactly updatable
brick by brick (see :class:`IncrementalSimilarity`).

- ``D_CD(V1, V2) = 0.5 * (mean_{p in V1} min_{q in V2} |p-q| + mean_{q in V2} min_{p in V1} |p-q|)``
  (Euclidean, voxel units).
- ``CC(V)``: number of 6-connected components; ``rho(V) = |V| / volume(bbox(V))``.
- ``S_comp = 1 - |CC1-CC2| / max(CC1, CC2)``, ``S_dens = 1 - |rho1-rho2| / max(rho1, rho2)``,
  ``S_feat = (S_comp + S_dens) / 2``, ``S_com = alpha * exp(-D_CD) + beta * S_feat``.
- Beyond the paper: voxel IoU, and coverage (share of the reference covered).

This module holds the one-shot metrics; :mod:`.incremental` keeps ``S_com`` up to date brick
by brick (:class:`~.incremental.IncrementalSimilarity`), :mod:`.grids` reads the inputs, and
:mod:`.oracle` holds the plain oracles the tests check these metrics against.

Empty sets (documented in ``docs/similarity.md``; never NaN, never an exception):
``D_CD = inf`` if either set is empty; ``CC = 0`` and ``rho = 0`` for the empty set;
``S_comp``, ``S_dens``, ``S_feat``, ``S_com``, IoU are 0 if either set is empty;
coverage is 0 if the reference is empty. The formulas give these values anyway
wherever they are defined (e.g. ``S_comp(empty, V) = 1 - CC/CC = 0``); only the 0/0
cases are fixed by convention.

Everything is vectorized: Euclidean distance transforms (``scipy.ndimage``) on the
joint bounding box for grids, KD-trees for float point clouds, ``scipy.ndimage.label``
for components; no Python loop runs over voxels.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from .grids import SIX, as_grid, bbox, is_grid, pair_grids

REPORT_KEYS: tuple[str, ...] = (
    "d_cd",
    "cc_a",
    "cc_b",
    "density_a",
    "density_b",
    "s_comp",
    "s_dens",
    "s_feat",
    "s_com",
    "iou",
    "coverage",
)
"""The keys of :func:`similarity_report`, in order."""


def _sum_nearest_grid(src: np.ndarray, dst: np.ndarray) -> float:
    """Sum over the cells of ``src`` of the distance to the nearest cell of ``dst`` (both non-empty)."""
    box = bbox(src | dst)
    assert box is not None
    sl = tuple(slice(int(lo), int(hi)) for lo, hi in zip(*box))
    field = ndimage.distance_transform_edt(~dst[sl])
    return float(field[src[sl]].sum())


def chamfer_distance(a, b) -> float:
    """``D_CD(a, b)`` in voxel units; ``inf`` if either set is empty.

    ``a`` and ``b``: boolean grids of one shape (exact distance transforms), or
    ``(n, 3)`` point arrays (float allowed; KD-trees), or one of each.
    """
    a = np.asarray(a)
    b = np.asarray(b)
    if is_grid(a) and is_grid(b):
        if a.shape != b.shape:
            raise ValueError(
                f"grids of different shapes {a.shape} and {b.shape} (pad them with pad_to_common)"
            )
        na, nb = int(a.sum()), int(b.sum())
        if na == 0 or nb == 0:
            return math.inf
        return 0.5 * (_sum_nearest_grid(a, b) / na + _sum_nearest_grid(b, a) / nb)
    pa = np.argwhere(a).astype(np.float64) if is_grid(a) else _as_points(a)
    pb = np.argwhere(b).astype(np.float64) if is_grid(b) else _as_points(b)
    if len(pa) == 0 or len(pb) == 0:
        return math.inf
    dab, _ = cKDTree(pb).query(pa)
    dba, _ = cKDTree(pa).query(pb)
    return 0.5 * (float(dab.sum()) / len(pa) + float(dba.sum()) / len(pb))


def _as_points(arr: np.ndarray) -> np.ndarray:
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"expected a boolean 3-D grid or an (n, 3) point array, got shape {arr.shape}")
    pts = arr.astype(np.float64)
    if not np.all(np.isfinite(pts)):
        raise ValueError("point coordinates must be finite")
    return pts


def connected_components(v) -> int:
    """``CC(V)``: the number of 6-connected components (0 for the empty set)."""
    grid = as_grid(v)
    _, n = ndimage.label(grid, structure=SIX)
    return int(n)


def density(v) -> float:
    """``rho(V) = |V| / volume(bounding box of V)``, in (0, 1]; 0 for the empty set."""
    grid = as_grid(v)
    box = bbox(grid)
    if box is None:
        return 0.0
    return density_of(int(grid.sum()), box[1] - box[0])


def density_of(count: int, extent: np.ndarray) -> float:
    """``count / volume`` of a bounding box of ``extent`` cells (the one place ``rho`` is divided)."""
    return count / float(int(extent[0]) * int(extent[1]) * int(extent[2]))


def ratio_similarity(x: float, y: float) -> float:
    """``1 - |x - y| / max(x, y)`` for non-negative x, y; 0 if either is 0."""
    if x <= 0 or y <= 0:
        return 0.0
    return 1.0 - abs(x - y) / max(x, y)


def s_comp(a, b) -> float:
    """``S_comp = 1 - |CC_a - CC_b| / max(CC_a, CC_b)``; 0 if either set is empty."""
    a, b = pair_grids(a, b)
    return ratio_similarity(connected_components(a), connected_components(b))


def s_dens(a, b) -> float:
    """``S_dens = 1 - |rho_a - rho_b| / max(rho_a, rho_b)``; 0 if either set is empty."""
    a, b = pair_grids(a, b)
    return ratio_similarity(density(a), density(b))


def s_feat_from(comp, dens):
    """``S_feat = (S_comp + S_dens) / 2`` from its two terms (numbers or arrays): the one place the
    formula is written."""
    return 0.5 * (comp + dens)


def s_feat(a, b) -> float:
    """``S_feat = (S_comp + S_dens) / 2``."""
    a, b = pair_grids(a, b)
    return s_feat_from(s_comp(a, b), s_dens(a, b))


def _combine(d_cd: float, sfeat: float, alpha: float, beta: float) -> float:
    return alpha * math.exp(-d_cd) + beta * sfeat


def s_com_from_terms(d_cd: float, cc_a: int, cc_b: int, rho_a: float, rho_b: float,
                     alpha: float = 0.5, beta: float = 0.5) -> float:
    """``S_com`` from its terms (``D_CD``, both component counts, both densities), for callers
    that keep the terms themselves (:class:`~.incremental.IncrementalSimilarity`, the
    partial ``S_com`` of inference); both sets non-empty."""
    return _combine(d_cd, s_feat_from(ratio_similarity(cc_a, cc_b), ratio_similarity(rho_a, rho_b)), alpha, beta)


def s_com(a, b, alpha: float = 0.5, beta: float = 0.5) -> float:
    """``S_com = alpha * exp(-D_CD) + beta * S_feat``; 0 if either set is empty."""
    a, b = pair_grids(a, b)
    if not a.any() or not b.any():
        return 0.0
    return _combine(chamfer_distance(a, b), s_feat(a, b), alpha, beta)


def iou(a, b) -> float:
    """Voxel intersection over union; 0 if either set is empty."""
    a, b = pair_grids(a, b)
    inter = int(np.count_nonzero(a & b))
    na, nb = int(a.sum()), int(b.sum())
    if na == 0 or nb == 0:
        return 0.0
    return inter / (na + nb - inter)


def coverage(current, reference) -> float:
    """Share of the reference's voxels that ``current`` fills; 0 if the reference is empty."""
    current, reference = pair_grids(current, reference)
    nr = int(reference.sum())
    if nr == 0:
        return 0.0
    return int(np.count_nonzero(current & reference)) / nr


def similarity_report(a, b, alpha: float = 0.5, beta: float = 0.5) -> dict:
    """Every metric of ``a`` (current) against ``b`` (reference), under :data:`REPORT_KEYS`.

    ``d_cd`` is ``inf`` when either set is empty (``S_com`` is then 0).
    """
    a, b = pair_grids(a, b)
    cc_a, cc_b = connected_components(a), connected_components(b)
    rho_a, rho_b = density(a), density(b)
    comp = ratio_similarity(cc_a, cc_b)
    dens = ratio_similarity(rho_a, rho_b)
    feat = s_feat_from(comp, dens)
    d = chamfer_distance(a, b)
    empty = not a.any() or not b.any()
    return {
        "d_cd": d,
        "cc_a": cc_a,
        "cc_b": cc_b,
        "density_a": rho_a,
        "density_b": rho_b,
        "s_comp": comp,
        "s_dens": dens,
        "s_feat": feat,
        "s_com": 0.0 if empty else _combine(d, feat, alpha, beta),
        "iou": iou(a, b),
        "coverage": coverage(a, b),
    }
