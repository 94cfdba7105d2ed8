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

This module holds the one-shot metrics; :mod:`.incremental_similarity` keeps ``S_com`` up to
date brick by brick (:class:`~.incremental_similarity.IncrementalSimilarity` and
``brick_cells``, also importable from here).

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
from collections.abc import Sequence

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

__all__ = [
    "REPORT_KEYS",
    "as_grid",
    "chamfer_distance",
    "connected_components",
    "coverage",
    "density",
    "iou",
    "pad_to_common",
    "s_com",
    "s_com_from_terms",
    "s_comp",
    "s_dens",
    "s_feat",
    "s_feat_from",
    "similarity_report",
]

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

_SIX = ndimage.generate_binary_structure(3, 1)
"""6-connectivity structuring element."""



# --------------------------------------------------------------------------------------
# input handling
# --------------------------------------------------------------------------------------
def _is_grid(v: np.ndarray) -> bool:
    return v.ndim == 3 and v.dtype == bool


def _coerce(v) -> np.ndarray:
    """A 3-D array becomes a boolean grid (non-zero = filled); anything else stays as it is."""
    arr = np.asarray(v)
    if arr.ndim == 3 and arr.dtype != bool:
        if arr.dtype.kind not in "biuf":
            raise ValueError(f"a voxel grid must be numeric or boolean, got dtype {arr.dtype}")
        return arr != 0
    return arr


def as_grid(v, shape: Sequence[int] | None = None) -> np.ndarray:
    """A boolean occupancy grid from a grid, an ``(n, 3)`` array of integer cells, or anything
    with an ``occupancy`` grid (an :class:`~.assembly.Assembly`).

    Cells must be non-negative integers. ``shape`` defaults to the smallest grid
    holding every cell (a grid passes through unchanged when ``shape`` is None).
    """
    occupancy = getattr(v, "occupancy", None)
    arr = _coerce(v if occupancy is None else occupancy)
    if _is_grid(arr):
        if shape is not None and tuple(arr.shape) != tuple(shape):
            raise ValueError(f"grid of shape {arr.shape} where {tuple(shape)} was expected")
        return arr
    cells = _as_cells(arr)
    if shape is None:
        shape = tuple(int(m) + 1 for m in cells.max(axis=0)) if len(cells) else (1, 1, 1)
    shape = tuple(int(s) for s in shape)
    if len(cells) and ((cells < 0).any() or (cells >= np.array(shape)).any()):
        raise ValueError(f"cells outside a grid of shape {shape}")
    grid = np.zeros(shape, dtype=bool)
    if len(cells):
        grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    return grid


def _as_cells(arr: np.ndarray) -> np.ndarray:
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(
            f"expected a boolean 3-D grid or an (n, 3) array of cells, got shape {arr.shape} "
            f"and dtype {arr.dtype}"
        )
    if arr.dtype.kind not in "iu":
        if arr.dtype.kind != "f" or not np.all(np.isfinite(arr)) or not np.array_equal(arr, np.round(arr)):
            raise ValueError("cell coordinates must be integers (use chamfer_distance for float points)")
    if arr.size and arr.min() < 0:
        raise ValueError("cell coordinates must be non-negative")
    return arr.astype(np.int64, copy=False)


def _pair_grids(a, b) -> tuple[np.ndarray, np.ndarray]:
    """Two grids of one shape from grids or integer cell arrays."""
    a = _coerce(a)
    b = _coerce(b)
    if _is_grid(a) and _is_grid(b):
        if a.shape != b.shape:
            raise ValueError(
                f"grids of different shapes {a.shape} and {b.shape} (pad them with pad_to_common)"
            )
        return a, b
    if _is_grid(a):
        return a, as_grid(b, a.shape)
    if _is_grid(b):
        return as_grid(a, b.shape), b
    ca, cb = _as_cells(a), _as_cells(b)
    both = np.concatenate([ca, cb]) if len(ca) + len(cb) else np.zeros((0, 3), np.int64)
    shape = tuple(int(m) + 1 for m in both.max(axis=0)) if len(both) else (1, 1, 1)
    return as_grid(ca, shape), as_grid(cb, shape)


def pad_to_common(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pad two grids with empty cells at their high ends to their common (largest) shape.

    Coordinates keep their origin, so no metric of this module changes by padding.
    """
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    if a.ndim != 3 or b.ndim != 3:
        raise ValueError(f"expected 3-D grids, got shapes {a.shape} and {b.shape}")
    shape = tuple(max(x, y) for x, y in zip(a.shape, b.shape))

    def pad(g: np.ndarray) -> np.ndarray:
        if g.shape == shape:
            return g
        return np.pad(g, [(0, s - n) for s, n in zip(shape, g.shape)])

    return pad(a), pad(b)


# --------------------------------------------------------------------------------------
# the metrics
# --------------------------------------------------------------------------------------
def _bbox(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Inclusive min and exclusive max corner of the filled cells, None if empty."""
    lo, hi = [], []
    for axis in range(3):
        other = tuple(i for i in range(3) if i != axis)
        filled = np.flatnonzero(grid.any(axis=other))
        if filled.size == 0:
            return None
        lo.append(filled[0])
        hi.append(filled[-1] + 1)
    return np.array(lo), np.array(hi)


def _sum_nearest_grid(src: np.ndarray, dst: np.ndarray) -> float:
    """Sum over the cells of ``src`` of the distance to the nearest cell of ``dst`` (both non-empty)."""
    box = _bbox(src | dst)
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
    if _is_grid(a) and _is_grid(b):
        if a.shape != b.shape:
            raise ValueError(
                f"grids of different shapes {a.shape} and {b.shape} (pad them with pad_to_common)"
            )
        na, nb = int(a.sum()), int(b.sum())
        if na == 0 or nb == 0:
            return math.inf
        return 0.5 * (_sum_nearest_grid(a, b) / na + _sum_nearest_grid(b, a) / nb)
    pa = np.argwhere(a).astype(np.float64) if _is_grid(a) else _as_points(a)
    pb = np.argwhere(b).astype(np.float64) if _is_grid(b) else _as_points(b)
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
    _, n = ndimage.label(grid, structure=_SIX)
    return int(n)


def density(v) -> float:
    """``rho(V) = |V| / volume(bounding box of V)``, in (0, 1]; 0 for the empty set."""
    grid = as_grid(v)
    box = _bbox(grid)
    if box is None:
        return 0.0
    return _density(int(grid.sum()), box[1] - box[0])


def _density(count: int, extent: np.ndarray) -> float:
    return count / float(int(extent[0]) * int(extent[1]) * int(extent[2]))


def _ratio_similarity(x: float, y: float) -> float:
    """``1 - |x - y| / max(x, y)`` for non-negative x, y; 0 if either is 0."""
    if x <= 0 or y <= 0:
        return 0.0
    return 1.0 - abs(x - y) / max(x, y)


def s_comp(a, b) -> float:
    """``S_comp = 1 - |CC_a - CC_b| / max(CC_a, CC_b)``; 0 if either set is empty."""
    a, b = _pair_grids(a, b)
    return _ratio_similarity(connected_components(a), connected_components(b))


def s_dens(a, b) -> float:
    """``S_dens = 1 - |rho_a - rho_b| / max(rho_a, rho_b)``; 0 if either set is empty."""
    a, b = _pair_grids(a, b)
    return _ratio_similarity(density(a), density(b))


def s_feat_from(comp, dens):
    """``S_feat = (S_comp + S_dens) / 2`` from its two terms (numbers or arrays): the one place the
    formula is written."""
    return 0.5 * (comp + dens)


def s_feat(a, b) -> float:
    """``S_feat = (S_comp + S_dens) / 2``."""
    a, b = _pair_grids(a, b)
    return s_feat_from(s_comp(a, b), s_dens(a, b))


def _combine(d_cd: float, sfeat: float, alpha: float, beta: float) -> float:
    return alpha * math.exp(-d_cd) + beta * sfeat


def s_com_from_terms(d_cd: float, cc_a: int, cc_b: int, rho_a: float, rho_b: float,
                     alpha: float = 0.5, beta: float = 0.5) -> float:
    """``S_com`` from its terms (``D_CD``, both component counts, both densities), for callers
    that keep the terms themselves (:class:`~.incremental_similarity.IncrementalSimilarity`, the
    partial ``S_com`` of inference); both sets non-empty."""
    return _combine(d_cd, s_feat_from(_ratio_similarity(cc_a, cc_b), _ratio_similarity(rho_a, rho_b)), alpha, beta)


def s_com(a, b, alpha: float = 0.5, beta: float = 0.5) -> float:
    """``S_com = alpha * exp(-D_CD) + beta * S_feat``; 0 if either set is empty."""
    a, b = _pair_grids(a, b)
    if not a.any() or not b.any():
        return 0.0
    return _combine(chamfer_distance(a, b), s_feat(a, b), alpha, beta)


def iou(a, b) -> float:
    """Voxel intersection over union; 0 if either set is empty."""
    a, b = _pair_grids(a, b)
    inter = int(np.count_nonzero(a & b))
    na, nb = int(a.sum()), int(b.sum())
    if na == 0 or nb == 0:
        return 0.0
    return inter / (na + nb - inter)


def coverage(current, reference) -> float:
    """Share of the reference's voxels that ``current`` fills; 0 if the reference is empty."""
    current, reference = _pair_grids(current, reference)
    nr = int(reference.sum())
    if nr == 0:
        return 0.0
    return int(np.count_nonzero(current & reference)) / nr


def similarity_report(a, b, alpha: float = 0.5, beta: float = 0.5) -> dict:
    """Every metric of ``a`` (current) against ``b`` (reference), under :data:`REPORT_KEYS`.

    ``d_cd`` is ``inf`` when either set is empty (``S_com`` is then 0).
    """
    a, b = _pair_grids(a, b)
    cc_a, cc_b = connected_components(a), connected_components(b)
    rho_a, rho_b = density(a), density(b)
    comp = _ratio_similarity(cc_a, cc_b)
    dens = _ratio_similarity(rho_a, rho_b)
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


def __getattr__(name: str):
    # the incremental engine lives in its own module; these names stay importable from here
    if name in ("IncrementalSimilarity", "brick_cells"):
        from . import incremental_similarity

        return getattr(incremental_similarity, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
