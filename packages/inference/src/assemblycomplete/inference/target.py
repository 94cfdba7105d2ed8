"""The aligned reference as a binary target grid on the workspace.

Every occupied reference voxel is filled with a regular ``k x k x k`` lattice of points
(:func:`~.pointcloud.sample_voxels`), the points are moved by the 4x4 transform (scale,
rotation, translation) and a workspace voxel is set when a point falls into it.

No holes: after a uniform scale ``s`` the lattice spacing is ``h = s / k`` and every point
of the transformed solid lies within ``sqrt(3) / 2 * h`` of a sample. With
``k = ceil(sqrt(3) * s)`` that radius is at most 0.5, so every workspace voxel whose
inscribed ball lies inside the transformed reference receives a sample: a scaled-up
reference is as solid as the original (``s`` is the largest factor the transform stretches
any direction by, so this holds for the coarse pass's poses with their own height scale too).

Ground: the grid is moved by a whole number of layers so that its lowest layer is the
lowest layer of the incomplete structure (``ground``), i.e. both stand on the same
baseplate. Cells outside the workspace are cut, with a :class:`TargetClippedWarning`
that says how many.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .pointcloud import InferenceError, as_grid, points_to_grid, sample_voxels, transform_points


class TargetClippedWarning(UserWarning):
    """Part of the aligned reference fell outside the workspace and was cut."""


@dataclass
class TargetGrid:
    grid: np.ndarray
    """Bool occupancy on the workspace."""
    transform: np.ndarray
    """4x4 from reference voxel coordinates to workspace coordinates, ground shift included."""
    clipped: int
    """Number of distinct voxels cut because they fell outside the workspace."""
    per_axis: int
    """Samples per voxel edge used."""


def uniform_scale(transform: np.ndarray) -> float:
    """The uniform scale of a similarity transform (cube root of |det| of its 3x3 block)."""
    return float(abs(np.linalg.det(np.asarray(transform, dtype=np.float64)[:3, :3])) ** (1.0 / 3.0))


def largest_scale(transform: np.ndarray) -> float:
    """The largest factor by which the 3x3 block of ``transform`` stretches a direction (its largest
    singular value; the uniform scale for a similarity transform)."""
    return float(np.linalg.svd(np.asarray(transform, dtype=np.float64)[:3, :3], compute_uv=False).max())


def samples_per_axis(scale: float) -> int:
    """``ceil(sqrt(3) * scale)``, at least 1: the hole-free sampling density for ``scale``."""
    return max(1, math.ceil(math.sqrt(3.0) * scale - 1e-9))


def placed_samples(reference, transform: np.ndarray, *, ground: int | None = 0,
                   per_axis: int | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """The dense samples of :func:`target_grid` (``per_axis**3`` per reference voxel, voxels in
    ``np.argwhere`` order), moved by ``transform`` and the ground shift: ``(points, transform
    with the ground shift, per_axis)``."""
    ref = as_grid(reference)
    if not ref.any():
        raise InferenceError("the reference is empty: no target grid can be made from it")
    transform = np.asarray(transform, dtype=np.float64)
    if transform.shape != (4, 4) or not np.isfinite(transform).all():
        raise InferenceError(f"target transform must be a finite 4x4 matrix, got shape {transform.shape}")
    k = samples_per_axis(largest_scale(transform)) if per_axis is None else int(per_axis)
    if k > 64:
        raise InferenceError(f"the transform scales the reference by {largest_scale(transform):.3g}: too large")
    pts = transform_points(sample_voxels(ref, k), transform)
    transform = transform.copy()
    if ground is not None:
        dz = int(ground) - int(np.floor(pts[:, 2]).min())
        pts[:, 2] += dz
        transform[2, 3] += dz
    return pts, transform, k


def target_grid(
    reference,
    transform: np.ndarray,
    grid_size: tuple[int, int, int] = (48, 48, 48),
    *,
    ground: int | None = 0,
    per_axis: int | None = None,
    warn: bool = True,
) -> TargetGrid:
    """Voxelise ``reference`` (Assembly or bool grid) moved by ``transform`` onto ``grid_size``.

    ``ground``: the layer the result's lowest voxel is moved to (``None``: no ground shift).
    ``per_axis``: samples per voxel edge (default: hole free for the transform's scale).
    """
    grid_size = tuple(int(v) for v in grid_size)
    pts, transform, k = placed_samples(reference, transform, ground=ground, per_axis=per_axis)
    grid, clipped = points_to_grid(pts, grid_size)
    if clipped and warn:
        warnings.warn(
            f"the aligned reference does not fit the {'x'.join(map(str, grid_size))} workspace: "
            f"{clipped} voxel(s) cut",
            TargetClippedWarning,
            stacklevel=2,
        )
    return TargetGrid(grid, transform, clipped, k)


def ground_layer(grid) -> int:
    """Lowest occupied layer of a grid (0 for an empty one)."""
    g = as_grid(grid)
    zs = np.flatnonzero(g.any(axis=(0, 1)))
    return int(zs[0]) if len(zs) else 0
