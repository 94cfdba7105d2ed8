"""The recognizer's input: a structure's occupancy in a pose-normalised frame.

The frame undoes what says nothing about the category:

* **position**: x and y are centred on the voxels' centroid, z starts at the lowest voxel (the
  baseplate stays below: upright is known, a model stands on it);
* **size**: one uniform factor, the PCA scale (:func:`~..scaling.explained_variance`): the
  largest principal standard deviation ``sigma_1`` spans :data:`SPAN` of the grid's half width,
  so a model and the same model at another scale give about the same grid;
* **quarter turns and mirrors about z**: not removed here but by the network, which averages its
  features over the eight turns and mirrors of the grid (:data:`D4`,
  :meth:`~.network.RecognizerNet.embed`); the frame is symmetric under them (x and y are centred
  on the middle of the grid), so a turned or mirrored input gives the turned or mirrored grid.

The grid is ``resolution`` cells per axis, each cell occupied when any of its 2 x 2 x 2 sample
points falls in an occupied voxel of the input (thin walls one voxel wide survive a frame that
shrinks the model). :func:`shape_features` adds four numbers that the turns and mirrors leave
alone: the second and third principal spreads and the height relative to the first, and the
footprint's aspect.
"""

from __future__ import annotations

import numpy as np

from ..pointcloud import InferenceError
from ..scaling import explained_variance

RESOLUTION = 24
"""Grid cells per axis of the recognizer's frame (default)."""
SPAN = 2.4
"""``sigma_1`` times this is half the grid's width: a uniform bar (half length ``1.73 sigma``) fits."""
FEATURES = 4
"""Length of :func:`shape_features`."""

D4 = tuple((k, m) for m in (False, True) for k in range(4))
"""The eight turns and mirrors about z: ``k`` quarter turns after an optional mirror of x."""


def d4(grid: np.ndarray, k: int, mirror: bool) -> np.ndarray:
    """``grid`` (``(..., X, Y, Z)``) mirrored in x when ``mirror``, then turned ``k`` quarter turns about z."""
    g = np.flip(grid, axis=-3) if mirror else grid
    return np.rot90(g, k, axes=(-3, -2))


def voxels(query) -> np.ndarray:
    """The occupied cells of ``query`` (an Assembly, a boolean grid or ``(n, 3)`` cells) as ``(n, 3)`` ints."""
    occ = getattr(query, "occupancy", query)
    arr = np.asarray(occ)
    if arr.ndim == 3:
        return np.argwhere(arr).astype(np.int64)
    if arr.ndim == 2 and arr.shape[1] == 3:
        return arr.astype(np.int64)
    raise InferenceError(f"the recognizer takes an assembly, a 3-D occupancy grid or (n, 3) cells, got shape {arr.shape}")


def _spread(cells: np.ndarray) -> np.ndarray:
    if len(cells) < 2:
        raise InferenceError(f"the recognizer needs at least 2 voxels, got {len(cells)}")
    var = explained_variance(cells.astype(np.float64) + 0.5)
    if not var[0] > 1e-9:
        raise InferenceError("the recognizer cannot normalise a structure with no spread")
    return var


def shape_features(cells: np.ndarray) -> np.ndarray:
    """``[sigma_2/sigma_1, sigma_3/sigma_1, height/sigma_1 / 8, short/long side of the footprint]``
    of ``(n, 3)`` occupied cells (float32; the same for every turn, mirror and scale)."""
    var = _spread(cells)
    s = np.sqrt(var)
    lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
    ext = hi - lo
    foot = min(ext[0], ext[1]) / max(ext[0], ext[1])
    return np.array([s[1] / s[0], s[2] / s[0], ext[2] / s[0] / 8.0, foot], dtype=np.float32)


def normalised_grid(query, resolution: int = RESOLUTION, *, zoom: float = 1.0) -> np.ndarray:
    """``query``'s occupancy in the recognizer's frame: a ``(resolution,)*3`` float32 grid of 0 and 1.

    ``zoom`` multiplies the PCA scale (training draws it near 1 for scale jitter)."""
    cells = voxels(query)
    var = _spread(cells)
    r = int(resolution)
    if r < 4 or r % 2:
        raise ValueError(f"the recognizer's resolution must be an even number of at least 4, got {resolution}")
    pts = cells.astype(np.float64) + 0.5
    centre = pts.mean(axis=0)
    factor = zoom * (r / 2.0) / (SPAN * float(np.sqrt(var[0])))  # grid cells per voxel
    lo = cells.min(axis=0)
    # sample points: 2 per grid cell and axis, symmetric about the grid's middle in x and y
    sub = (np.arange(2 * r) + 0.5) / 2.0  # grid coordinates of the sample points
    sx = (sub - r / 2.0) / factor + centre[0]
    sy = (sub - r / 2.0) / factor + centre[1]
    sz = sub / factor + lo[2]
    ix, iy, iz = (np.floor(s).astype(np.int64) - o for s, o in zip((sx, sy, sz), lo))
    ext = cells.max(axis=0) - lo + 1
    box = np.zeros(tuple(int(e) for e in ext), dtype=bool)
    rel = cells - lo
    box[rel[:, 0], rel[:, 1], rel[:, 2]] = True
    ok = [(i >= 0) & (i < e) for i, e in zip((ix, iy, iz), ext)]
    sample = np.zeros((2 * r,) * 3, dtype=bool)
    xs, ys, zs = (np.flatnonzero(o) for o in ok)
    if len(xs) and len(ys) and len(zs):
        sample[np.ix_(xs, ys, zs)] = box[np.ix_(ix[xs], iy[ys], iz[zs])]
    grid = sample.reshape(r, 2, r, 2, r, 2).any(axis=(1, 3, 5))
    return grid.astype(np.float32)
