"""Vertical mirror planes of a structure, found from the structure alone (docs/evidence.md).

A candidate plane is vertical (it keeps z) and one of four directions: ``x`` (the plane
``x = position``), ``y`` (``y = position``), ``diagonal`` (``x - y = position``) and
``antidiagonal`` (``x + y = position``), in workspace coordinates where cell ``i`` spans
``[i, i + 1)``. The ``x`` and ``y`` planes lie at every half cell (between two cells, or
through a cell's centre); the diagonal ones wherever they map cells onto cells.

The score of a plane, for its reflection ``f`` and the structure ``G`` with bounding box ``B``:

* ``overlap``: the share of ``B``'s footprint that ``f`` maps into ``B`` (for an ``x`` plane: the
  width of the slab about the plane that lies inside ``B``, over ``B``'s width);
* ``agreement``: of the mirror images of ``G``'s cells that land inside ``B``, the share that land
  on a cell of ``G`` (``|G & f(G)| / |G & f(B)|``).

A side cut of a symmetric model is not symmetric about its true plane as a whole (one side is
gone), but inside its own extent the mirror image of what remains agrees with what remains. The
overlap keeps a plane near the edge (whose slab is a column or two wide, always in agreement with
itself) from counting. A plane is accepted when its agreement, its overlap and its matched cells
reach the configured minima; of the accepted planes of one direction only the one with the
largest ``support = matched - min_agreement * looked`` is kept (the matched cells beyond what
the minimum agreement asks for; a finite structure has at most one mirror plane per direction,
two parallel ones would make it periodic).

All candidate planes of a direction are scored at once: the matched counts are the
self-convolution of the occupancy along the plane's normal, summed over the lines of cells that
the reflection keeps (a product of 0/1 matrices: integers, exact in floating point), and the
cells looked at are sums over prefix-summed column counts. Every decision compares integers or
ratios of integers, so it does not depend on the CPU.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

AXES = ("x", "y", "diagonal", "antidiagonal")
"""The directions of the candidate planes (the plane is ``x``, ``y``, ``x - y`` or ``x + y`` = position)."""


@dataclass(frozen=True)
class MirrorConfig:
    """When a candidate mirror plane counts (docs/evidence.md, "The plane search")."""

    min_agreement: float = 0.8
    """Of the mirror images that land inside the structure's extent, the share at least on occupied cells."""
    min_overlap: float = 0.9
    """The share of the extent's footprint at least that the mirror maps into the extent."""
    min_matched: int = 16
    """Cells at least that the mirror image puts onto occupied cells (tiny structures have no plane)."""
    diagonals: bool = False
    """Also search the planes ``x - y`` and ``x + y`` = constant."""

    def __post_init__(self) -> None:
        for name in ("min_agreement", "min_overlap"):
            value = getattr(self, name)
            if not _real(value) or not 0.0 < float(value) <= 1.0:
                raise ValueError(f"MirrorConfig.{name} must be a number in (0, 1], got {value!r}")
            object.__setattr__(self, name, float(value))
        if isinstance(self.min_matched, bool) or not isinstance(self.min_matched, (int, np.integer)) \
                or self.min_matched < 1:
            raise ValueError(f"MirrorConfig.min_matched must be an integer >= 1, got {self.min_matched!r}")
        object.__setattr__(self, "min_matched", int(self.min_matched))
        if not isinstance(self.diagonals, (bool, np.bool_)):
            raise ValueError(f"MirrorConfig.diagonals must be true or false, got {self.diagonals!r}")
        object.__setattr__(self, "diagonals", bool(self.diagonals))

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def occupancy_grid(value, what: str = "the grid", shape=None) -> np.ndarray:
    """``value`` (a 3-D bool or numeric array, non-zero = filled, or anything with an ``occupancy``
    grid) as a bool grid; anything else, or a shape other than ``shape``, is a ``ValueError`` naming
    ``what``."""
    arr = np.asarray(getattr(value, "occupancy", value))
    if arr.ndim != 3 or arr.dtype.kind not in "biuf":
        raise ValueError(f"{what} must be a 3-D occupancy grid, got an array of shape {arr.shape} "
                         f"and dtype {arr.dtype}")
    if shape is not None and arr.shape != tuple(shape):
        raise ValueError(f"{what} has shape {arr.shape}, the query {tuple(shape)}")
    return arr if arr.dtype == bool else arr != 0


def _real(value) -> bool:
    return (isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
            and math.isfinite(float(value)))


@dataclass(frozen=True)
class MirrorPlane:
    """One vertical mirror plane and how well the structure it was found in agrees with it."""

    axis: str
    """One of :data:`AXES`."""
    position: float
    """The plane ``axis = position`` (``x - y`` / ``x + y`` for the diagonals), a multiple of 0.5."""
    agreement: float
    """Of the mirror images inside the structure's extent, the share on occupied cells."""
    overlap: float
    """The share of the structure's extent (its bounding box's footprint) that the mirror maps into the extent."""
    matched: int
    """Cells whose mirror image is an occupied cell."""
    looked: int
    """Cells whose mirror image lands inside the structure's extent (``agreement = matched / looked``)."""
    predicted: int
    """Cells the mirror image adds to the structure inside the workspace."""
    clipped: int
    """Cells of the mirror image that fall outside the workspace."""
    support: float
    """``matched - min_agreement * looked``: how the best plane of a direction is chosen."""

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Reflection:
    """A structure's mirror image on the workspace."""

    grid: np.ndarray
    """Bool occupancy, the structure's shape."""
    clipped: int
    """Cells of the mirror image outside the workspace (not in ``grid``)."""


def _reflect_xy(axis: str, total: int, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cell indices mirrored by the plane whose index sum is ``total`` (cell ``i`` <-> ``total - i``
    along the plane's normal coordinate: ``x``, ``y``, ``x - y`` or ``x + y``)."""
    if axis == "x":
        return total - x, y
    if axis == "y":
        return x, total - y
    if axis == "diagonal":  # x - y = c  <->  (x, y) -> (y + c, x - c), total = 2c
        c = total // 2
        return y + c, x - c
    c = total // 2  # antidiagonal: x + y = c  <->  (x, y) -> (c - y, c - x)
    return c - y, c - x


def _total(axis: str, position: float) -> int:
    """The index sum of a plane from its position (inverse of :func:`_position`)."""
    if axis in ("x", "y"):
        return int(round(2.0 * position)) - 1
    if axis == "diagonal":
        return int(round(2.0 * position))
    return int(round(2.0 * position)) - 2


def _position(axis: str, total: int) -> float:
    """Where the plane of index sum ``total`` lies, in workspace coordinates (cell centres at ``i + 0.5``)."""
    if axis in ("x", "y"):
        return (total + 1) / 2.0
    if axis == "diagonal":
        return total / 2.0
    return total / 2.0 + 1.0


def _check_axis(axis: str, position: float) -> None:
    if axis not in AXES:
        raise ValueError(f"mirror plane axis must be one of {', '.join(AXES)}, got {axis!r}")
    if not _real(position) or 2.0 * float(position) != round(2.0 * float(position)):
        raise ValueError(f"mirror plane position must be a finite multiple of 0.5, got {position!r}")
    if axis in ("diagonal", "antidiagonal") and _total(axis, float(position)) % 2:
        raise ValueError(f"a {axis} mirror plane lies at whole positions (it must map cells onto cells), "
                         f"got {position!r}")


def reflect(grid, axis: str, position: float) -> Reflection:
    """The mirror image of ``grid`` in the plane ``axis = position``, clipped to the grid's shape."""
    _check_axis(axis, position)
    g = occupancy_grid(grid)
    x, y, z = np.nonzero(g)
    rx, ry = _reflect_xy(axis, _total(axis, float(position)), x, y)
    inside = (rx >= 0) & (rx < g.shape[0]) & (ry >= 0) & (ry < g.shape[1])
    out = np.zeros(g.shape, dtype=bool)
    out[rx[inside], ry[inside], z[inside]] = True
    return Reflection(out, int((~inside).sum()))


def mirrored(grid, plane: MirrorPlane) -> Reflection:
    """The mirror image of ``grid`` in ``plane`` (clipped to the workspace; ``clipped`` says how much)."""
    return reflect(grid, plane.axis, plane.position)


def _coordinates(axis: str, x: np.ndarray, y: np.ndarray, z: np.ndarray, shape) -> tuple[np.ndarray, np.ndarray, int]:
    """``(p, line, lines)``: the coordinate the plane's reflection negates (from 0), the line of cells
    it keeps (from 0) and the number of lines, for cells of a grid of ``shape``."""
    nx, ny, nz = shape
    if axis == "x":
        return x, y * nz + z, ny * nz
    if axis == "y":
        return y, x * nz + z, nx * nz
    if axis == "diagonal":
        return x - y + (ny - 1), (x + y) * nz + z, (nx + ny - 1) * nz
    return x + y, (x - y + ny - 1) * nz + z, (nx + ny - 1) * nz


def _pair_counts(p: np.ndarray, line: np.ndarray, lines: int) -> np.ndarray:
    """``counts[t]``: ordered pairs of cells on one line with ``p1 + p2 = t``."""
    used = np.zeros(lines, dtype=bool)
    used[line] = True
    a = np.zeros((int(p.max()) + 1, int(used.sum())), dtype=np.float32)
    a[p, (np.cumsum(used) - 1)[line]] = 1.0
    # m[i, j] = lines holding a cell at both i and j: integers below 2**24, exact in float32. einsum's own
    # loops, not BLAS: a multi-threaded BLAS on a busy machine takes 50 times longer for this small product
    m = np.einsum("ik,jk->ij", a, a, optimize=False).astype(np.float64)
    i, j = np.indices(m.shape)
    return np.rint(np.bincount((i + j).ravel(), weights=m.ravel(), minlength=2 * len(m) - 1)).astype(np.int64)


def _matched(axis: str, p: np.ndarray, line: np.ndarray, lines: int) -> np.ndarray:
    """``counts[t]``: ordered pairs of cells on one line with ``p1 + p2 = t`` (the cells that the plane of
    index sum ``t`` maps onto occupied cells). On a diagonal line every ``p`` has the same parity, so
    the two parities are counted apart (a quarter of the work; their sums are the even ``t``)."""
    n = int(p.max()) + 1
    if axis in ("x", "y"):
        return _pair_counts(p, line, lines)
    counts = np.zeros(2 * n - 1, dtype=np.int64)
    for parity in (0, 1):
        sel = p % 2 == parity
        if sel.any():
            c = _pair_counts(p[sel] // 2, line[sel], lines)
            counts[2 * np.arange(len(c)) + 2 * parity] += c
    return counts


def _looked_at(axis: str, x: np.ndarray, y: np.ndarray, shape, totals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each index sum: the cells whose mirror image lands inside the grid of ``shape`` (the
    structure's bounding box: the grid is cropped to it), and the share of the box's footprint
    that the mirror maps into the box."""
    nx, ny = shape[0], shape[1]
    if axis in ("x", "y"):
        n = nx if axis == "x" else ny
        cum = np.concatenate([[0], np.cumsum(np.bincount(x if axis == "x" else y, minlength=n))])
        a = np.clip(totals - (n - 1), 0, n)  # p in [t - (n - 1), t]
        b = np.clip(totals + 1, 0, n)
        return cum[b] - cum[a], (b - a) / n
    pre = np.zeros((nx + 1, ny + 1), dtype=np.int64)
    pre[1:, 1:] = np.bincount(x * ny + y, minlength=nx * ny).reshape(nx, ny).cumsum(0).cumsum(1)
    c = totals // 2
    if axis == "diagonal":  # (x, y) -> (y + c, x - c) inside the box: x in [c, ny - 1 + c], y in [-c, nx - 1 - c]
        xa, xb, ya, yb = c, ny - 1 + c, -c, nx - 1 - c
    else:  # (x, y) -> (c - y, c - x): x in [c - ny + 1, c], y in [c - nx + 1, c]
        xa, xb, ya, yb = c - ny + 1, c, c - nx + 1, c
    xb, yb = np.clip(xb + 1, 0, nx), np.clip(yb + 1, 0, ny)
    xa, ya = np.minimum(np.clip(xa, 0, nx), xb), np.minimum(np.clip(ya, 0, ny), yb)
    return pre[xb, yb] - pre[xa, yb] - pre[xb, ya] + pre[xa, ya], (xb - xa) * (yb - ya) / (nx * ny)


def _shift(axis: str, x0: int, y0: int) -> int:
    """What the index sum of a plane found in the grid cropped at ``(x0, y0)`` gains on the workspace."""
    return {"x": 2 * x0, "y": 2 * y0, "diagonal": 2 * (x0 - y0), "antidiagonal": 2 * (x0 + y0)}[axis]


def candidate_planes(grid, *, config: MirrorConfig = MirrorConfig()) -> list[MirrorPlane]:
    """Every candidate plane of every searched direction with its score (accepted or not), without
    ``predicted`` and ``clipped`` (0: they need the mirror image itself)."""
    g = occupancy_grid(grid)
    if not g.any():
        return []
    filled = [np.flatnonzero(g.any(axis=ax)) for ax in ((1, 2), (0, 2), (0, 1))]
    lo, hi = [int(f[0]) for f in filled], [int(f[-1]) for f in filled]
    box = g[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1, lo[2]:hi[2] + 1]
    x, y, z = np.nonzero(box)
    out = []
    for axis in AXES if config.diagonals else AXES[:2]:
        p, line, lines = _coordinates(axis, x, y, z, box.shape)
        counts = _matched(axis, p, line, lines)
        totals = np.arange(len(counts)) - (2 * (box.shape[1] - 1) if axis == "diagonal" else 0)
        if axis in ("diagonal", "antidiagonal"):
            keep = totals % 2 == 0
            counts, totals = counts[keep], totals[keep]
        looked, share = _looked_at(axis, x, y, box.shape, totals)
        shift = _shift(axis, lo[0], lo[1])
        for t, m, n, o in zip(totals.tolist(), counts.tolist(), looked.tolist(), share.tolist()):
            if m:
                out.append(MirrorPlane(axis, _position(axis, t + shift), m / n, o, int(m), int(n), 0, 0,
                                       float(m - config.min_agreement * n)))
    return out


def accepted(plane: MirrorPlane, config: MirrorConfig) -> bool:
    """Whether a scored plane passes the configured minima."""
    return (plane.agreement >= config.min_agreement and plane.overlap >= config.min_overlap
            and plane.matched >= config.min_matched)


def mirror_planes(grid, *, config: MirrorConfig = MirrorConfig()) -> list[MirrorPlane]:
    """The accepted vertical mirror planes of ``grid``: at most one per direction, the largest
    ``support`` first (ties: the direction order of :data:`AXES`)."""
    if not isinstance(config, MirrorConfig):
        raise TypeError(f"config must be a MirrorConfig, got {type(config).__name__}")
    g = occupancy_grid(grid)
    best: dict[str, MirrorPlane] = {}
    for plane in candidate_planes(g, config=config):
        if accepted(plane, config):
            old = best.get(plane.axis)
            if old is None or (plane.support, plane.overlap) > (old.support, old.overlap):
                best[plane.axis] = plane
    out = []
    for axis in AXES:
        if axis in best:
            plane = best[axis]
            image = mirrored(g, plane)
            out.append(replace(plane, predicted=int((image.grid & ~g).sum()), clipped=image.clipped))
    return sorted(out, key=lambda pl: -pl.support)
