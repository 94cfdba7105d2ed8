"""Voxel sets as grids: the input handling shared by the one-shot metrics and the incremental engine.

A voxel set is a boolean occupancy grid, any 3-D numeric array (non-zero = filled), an
``(n, 3)`` array of non-negative integer cells, or anything with an ``occupancy`` grid (an
:class:`~assemblycomplete.geometry.assembly.Assembly`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import ndimage

__all__ = ["SIX", "as_cells", "as_grid", "bbox", "coerce", "is_grid", "pad_to_common", "pair_grids"]

SIX = ndimage.generate_binary_structure(3, 1)
"""6-connectivity structuring element."""


def is_grid(v: np.ndarray) -> bool:
    """True for a boolean 3-D array (after :func:`coerce`)."""
    return v.ndim == 3 and v.dtype == bool


def coerce(v) -> np.ndarray:
    """A 3-D array becomes a boolean grid (non-zero = filled); anything else stays as it is."""
    arr = np.asarray(v)
    if arr.ndim == 3 and arr.dtype != bool:
        if arr.dtype.kind not in "biuf":
            raise ValueError(f"a voxel grid must be numeric or boolean, got dtype {arr.dtype}")
        return arr != 0
    return arr


def as_grid(v, shape: Sequence[int] | None = None) -> np.ndarray:
    """A boolean occupancy grid from a grid, an ``(n, 3)`` array of integer cells, or anything
    with an ``occupancy`` grid (an :class:`~assemblycomplete.geometry.assembly.Assembly`).

    Cells must be non-negative integers. ``shape`` defaults to the smallest grid
    holding every cell (a grid passes through unchanged when ``shape`` is None).
    """
    occupancy = getattr(v, "occupancy", None)
    arr = coerce(v if occupancy is None else occupancy)
    if is_grid(arr):
        if shape is not None and tuple(arr.shape) != tuple(shape):
            raise ValueError(f"grid of shape {arr.shape} where {tuple(shape)} was expected")
        return arr
    cells = as_cells(arr)
    if shape is None:
        shape = tuple(int(m) + 1 for m in cells.max(axis=0)) if len(cells) else (1, 1, 1)
    shape = tuple(int(s) for s in shape)
    if len(cells) and ((cells < 0).any() or (cells >= np.array(shape)).any()):
        raise ValueError(f"cells outside a grid of shape {shape}")
    grid = np.zeros(shape, dtype=bool)
    if len(cells):
        grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    return grid


def as_cells(arr: np.ndarray) -> np.ndarray:
    """An ``(n, 3)`` array of non-negative integer cells as int64 (a ``ValueError`` otherwise)."""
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


def pair_grids(a, b) -> tuple[np.ndarray, np.ndarray]:
    """Two grids of one shape from grids or integer cell arrays."""
    a = coerce(a)
    b = coerce(b)
    if is_grid(a) and is_grid(b):
        if a.shape != b.shape:
            raise ValueError(
                f"grids of different shapes {a.shape} and {b.shape} (pad them with pad_to_common)"
            )
        return a, b
    if is_grid(a):
        return a, as_grid(b, a.shape)
    if is_grid(b):
        return as_grid(a, b.shape), b
    ca, cb = as_cells(a), as_cells(b)
    both = np.concatenate([ca, cb]) if len(ca) + len(cb) else np.zeros((0, 3), np.int64)
    shape = tuple(int(m) + 1 for m in both.max(axis=0)) if len(both) else (1, 1, 1)
    return as_grid(ca, shape), as_grid(cb, shape)


def pad_to_common(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pad two grids with empty cells at their high ends to their common (largest) shape.

    Coordinates keep their origin, so no metric of this subpackage changes by padding.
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


def bbox(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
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
