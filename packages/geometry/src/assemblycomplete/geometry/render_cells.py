"""Drawing grids of cells at a bounded cost: the outer surface only, coarsened to a face budget.

Matplotlib's 3-D drawing costs grow with the number of polygons (``ax.voxels`` even more: it
builds faces cell by cell in Python, minutes for a few thousand scattered cells). A figure of
a large model must not take longer than the run that made it, so:

* :func:`draw_cells` draws only the exposed faces of filled cells (vectorised), and when there
  are more than ``budget`` of them it merges the grid into blocks of ``k x k x k`` cells (a
  block is filled when any of its cells is, coloured as its highest label), with the smallest
  ``k`` whose surface fits the budget: the cost is bounded by the budget whatever the size;
* :func:`~assemblycomplete.geometry.render.draw_assembly` switches to it above
  :data:`MAX_FACES` brick faces, and says so in the panel's title.
"""

from __future__ import annotations

import numpy as np

MAX_FACES = 6000
"""Faces drawn per 3-D panel at most (about half a second with matplotlib's Agg backend)."""

FACES = {
    (0, 0): [(0, 0, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1)],
    (0, 1): [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)],
    (1, 0): [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)],
    (1, 1): [(0, 1, 0), (1, 1, 0), (1, 1, 1), (0, 1, 1)],
    (2, 0): [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)],
    (2, 1): [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)],
}
"""The six faces of a unit box: ``(normal axis, side 0/1) -> corner offsets``."""
SHADE = {(0, 0): 0.72, (0, 1): 0.80, (1, 0): 0.88, (1, 1): 0.66, (2, 0): 0.55, (2, 1): 1.0}
"""The brightness factor of each face direction (``(normal axis, side)``), the same in both renderers."""

_DIRS = ((0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1))


def coarsen(labels: np.ndarray, k: int) -> np.ndarray:
    """``labels`` (-1 empty, else a label >= 0) in blocks of ``k`` cells per axis: the highest label."""
    if k == 1:
        return labels
    pad = [(0, (-n) % k) for n in labels.shape]
    g = np.pad(labels, pad, constant_values=-1)
    x, y, z = (n // k for n in g.shape)
    return g.reshape(x, k, y, k, z, k).max(axis=(1, 3, 5))


def _exposed(filled: np.ndarray) -> list[np.ndarray]:
    """Per direction of ``_DIRS``: the filled cells whose neighbour that way is empty (the
    bottom faces of the lowest layer stand on the baseplate and are left out)."""
    p = np.pad(filled, 1)
    inner = p[1:-1, 1:-1, 1:-1]
    out = []
    for axis, side in _DIRS:
        sl = [slice(1, -1)] * 3
        sl[axis] = slice(0, -2) if side == 0 else slice(2, None)
        face = inner & ~p[tuple(sl)]
        if axis == 2 and side == 0:
            face[:, :, 0] = False
        out.append(face)
    return out


def face_count(filled: np.ndarray) -> int:
    return int(sum(int(f.sum()) for f in _exposed(filled)))


def block_size(filled: np.ndarray, budget: int = MAX_FACES) -> int:
    """The smallest block size whose coarsened surface has at most ``budget`` faces."""
    k = 1
    while True:
        coarse = coarsen(np.where(filled, 0, -1), k) >= 0
        if face_count(coarse) <= budget or max(coarse.shape) <= 1:
            return k
        k += 1


def cell_faces(labels: np.ndarray, k: int = 1, height: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The exposed faces of ``labels`` in blocks of ``k``: ``(polygons (n, 4, 3), label (n,),
    direction index into the shading (n,))``, in the fine grid's coordinates (z times ``height``)."""
    coarse = coarsen(labels, k)
    polys, labs, dirs = [], [], []
    for d, face in enumerate(_exposed(coarse >= 0)):
        cells = np.argwhere(face)
        if not len(cells):
            continue
        corners = np.asarray(FACES[_DIRS[d]], dtype=float)
        pts = (cells[:, None, :] + corners[None, :, :]) * k
        pts[:, :, 2] *= height
        polys.append(pts)
        labs.append(coarse[tuple(cells.T)])
        dirs.append(np.full(len(cells), d))
    if not polys:
        return np.zeros((0, 4, 3)), np.zeros(0, int), np.zeros(0, int)
    return np.concatenate(polys), np.concatenate(labs), np.concatenate(dirs)


def draw_cells(ax, labels: np.ndarray, colours, *, budget: int = MAX_FACES, height: float = 1.0,
               edge="#1b1b1b", linewidth: float = 0.2, alpha: float | None = None) -> int:
    """Draw the outer surface of ``labels`` (-1 empty; label ``i`` in ``colours[i]``, any
    matplotlib colour) into the 3-D axes ``ax`` with at most ``budget`` faces; returns the block
    size used (1: every cell)."""
    from matplotlib.colors import to_rgba
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    k = block_size(labels >= 0, budget)
    polys, labs, dirs = cell_faces(labels, k, height)
    if len(polys):
        rgba = np.array([to_rgba(c) for c in colours], dtype=float)[labs]
        shade = np.array([SHADE[_DIRS[d]] for d in range(len(FACES))])[dirs]
        rgba[:, :3] *= shade[:, None]
        if alpha is not None:
            rgba[:, 3] = alpha
        ax.add_collection3d(Poly3DCollection(list(polys), facecolors=rgba, edgecolors=edge, linewidths=linewidth))
    return k
