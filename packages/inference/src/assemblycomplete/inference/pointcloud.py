"""Point clouds from assemblies and voxel grids.

A voxel ``(i, j, k)`` is the unit cube ``[i, i+1) x [j, j+1) x [k, k+1)``; its centre is
``(i + 0.5, j + 0.5, k + 0.5)``. All coordinates are in voxel units (one stud pitch along
x and y, one brick height along z), the units of the similarity metrics.

``voxel_centres`` gives one point per occupied voxel (all of them, not only the surface:
the same point set the Chamfer term of ``S_com`` uses). ``sample_voxels`` fills every
occupied voxel with a regular ``k x k x k`` lattice of points, used where a shape must stay
hole free after it is scaled up (:mod:`.target`) or where a denser cloud helps FPFH.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.geometry.similarity import as_grid

__all__ = ["InferenceError", "as_grid", "cell_groups", "points_to_grid", "sample_voxels", "to_o3d",
           "transform_points", "voxel_centres"]


class InferenceError(AssemblyError):
    """An input the inference step cannot work with (too few voxels, empty library, ...)."""


def voxel_centres(obj: Any) -> np.ndarray:
    """``(n, 3)`` float64 centres of the occupied voxels, in C order of the grid."""
    return np.argwhere(as_grid(obj)).astype(np.float64) + 0.5


def sample_voxels(obj: Any, per_axis: int = 1) -> np.ndarray:
    """``(n * per_axis**3, 3)`` points on a regular lattice inside every occupied voxel.

    The points of one voxel sit at ``(i + (a + 0.5) / per_axis, ...)`` for
    ``a = 0 .. per_axis - 1``; ``per_axis = 1`` gives the voxel centres.
    """
    k = int(per_axis)
    if k < 1:
        raise ValueError(f"per_axis must be >= 1, got {per_axis!r}")
    cells = np.argwhere(as_grid(obj)).astype(np.float64)
    offs = (np.arange(k, dtype=np.float64) + 0.5) / k
    ox, oy, oz = np.meshgrid(offs, offs, offs, indexing="ij")
    sub = np.stack([ox.ravel(), oy.ravel(), oz.ravel()], axis=1)
    return (cells[:, None, :] + sub[None, :, :]).reshape(-1, 3)


def transform_points(points: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """Apply a 4x4 homogeneous transform to ``(n, 3)`` points."""
    t = np.asarray(transform, dtype=np.float64)
    return points @ t[:3, :3].T + t[:3, 3]


def to_o3d(points: np.ndarray):
    """An ``open3d.geometry.PointCloud`` of ``(n, 3)`` points (Open3D imported lazily)."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud()
    pcd.points = o3d.utility.Vector3dVector(np.ascontiguousarray(points, dtype=np.float64))
    return pcd


def cell_groups(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(inverse, counts)`` of the distinct rows of an ``(n, 3)`` int array, as
    ``np.unique(cells, axis=0, return_inverse=True, return_counts=True)`` gives them (the same
    lexicographic order), through one 1-D sort of linear keys (several times faster)."""
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    if len(cells) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    lo = cells.min(axis=0)
    ext = cells.max(axis=0) - lo + 1
    key = ((cells[:, 0] - lo[0]) * ext[1] + (cells[:, 1] - lo[1])) * ext[2] + (cells[:, 2] - lo[2])
    _, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    return inv.ravel(), counts


def points_to_grid(points: np.ndarray, grid_size: tuple[int, int, int]) -> tuple[np.ndarray, int]:
    """Voxelise points (voxel = floor of the coordinate) on ``grid_size``.

    Returns the bool grid and the number of distinct voxels that fell outside it.
    """
    grid = np.zeros(tuple(grid_size), dtype=bool)
    if len(points) == 0:
        return grid, 0
    idx = np.floor(points).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < np.asarray(grid_size)), axis=1)
    outside = idx[~inside]
    n_out = int(len(cell_groups(outside)[1])) if len(outside) else 0
    ins = idx[inside]
    grid[ins[:, 0], ins[:, 1], ins[:, 2]] = True
    return grid, n_out
