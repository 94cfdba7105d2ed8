"""Candidate shapes on the workspace, and the objective that scores them against the input.

:class:`Placer` puts a generator's shape where the matched object is: turned into the
reference's own frame (``frame`` quarter turns about z, as :func:`.objects.rotate` turns a
library object), centred on the reference's grid like every library object
(:func:`.objects.centre_offset`), then moved onto the workspace by the alignment's 4x4. The
result is the same cell set :func:`assemblycomplete.inference.target.target_grid` rasterises
from that grid; for a transform that is a quarter turn about z at scale 1 (after rounding to
:data:`TRANSFORM_DECIMALS` decimals) it is computed without the point samples (the fast path:
each axis of the workspace is one axis of the reference, so the sample coordinates are formed
per axis and combined).

:class:`Objective` scores a candidate's cells and picks the best small integer shift of them
in x and y::

    covered - lambda_under * under - lambda_in * changed_in - lambda_out * changed_out

``covered``: the input cells the target covers (the fixed parts' cells always count);
``under``: target cells on empty cells *under* an input cell of their column (the input shows
nothing there: a brick cannot go in under one already placed); ``changed_in`` /
``changed_out``: on every other cell, where the input says nothing, the cells where the target
differs from the matched instance as aligned (unshifted): cells it adds plus cells of the
matched instance it leaves out, inside the input's bounding box / outside it. So a part the
input does not show costs nothing while it stays as the matched object has it, and moving,
growing, shrinking or dropping it costs a little; the coverage of the input pays for it.
"""

from __future__ import annotations

import numpy as np
from assemblycomplete.inference.pointcloud import cell_groups
from assemblycomplete.inference.target import largest_scale, samples_per_axis, target_grid

from .objects import centre_offset

TRANSFORM_DECIMALS = 6
"""The transform is rounded to this many decimals before use (and in the cache key): transforms
that agree to 1e-6 give the same fit on every machine."""

COVERED, FIXED, UNDER, INSIDE, OUTSIDE, OFF_GRID, OWN_IN, OWN_OUT = range(8)
"""The cell classes of :class:`Objective`: an input cell, a fixed part's cell, an empty cell
under an input cell of its column, another empty cell inside the input's bounding box, one
outside it, a cell beyond the workspace, and an empty cell (not under the input) that the
matched instance itself fills, inside the box and outside it."""
CLASSES = 8


def canonical_transform(transform) -> np.ndarray:
    """``transform`` as a finite 4x4 float array rounded to :data:`TRANSFORM_DECIMALS` (no ``-0.0``)."""
    t = np.asarray(transform, dtype=np.float64)
    if t.shape != (4, 4) or not np.isfinite(t).all():
        raise ValueError(f"the transform must be a finite 4x4 matrix, got shape {t.shape}")
    return np.round(t, TRANSFORM_DECIMALS) + 0.0


def quarter_turn(transform: np.ndarray) -> bool:
    """Whether the 3x3 block is exactly a quarter turn about z at scale 1 (a signed permutation
    of x and y, z kept), as a rounded transform of such a pose is."""
    r = np.asarray(transform)[:3, :3]
    if not np.isin(r, (-1.0, 0.0, 1.0)).all() or r[2, 2] != 1.0 or r[2, :2].any() or r[:2, 2].any():
        return False
    return bool((np.abs(r[:2, :2]).sum(axis=0) == 1).all() and (np.abs(r[:2, :2]).sum(axis=1) == 1).all())


class Placer:
    """Shapes (bool occupancy in the generator's frame) placed on the workspace."""

    def __init__(self, ref_size, transform: np.ndarray, work_size, *, ground: int | None, frame: int = 0) -> None:
        self.ref_size = tuple(int(v) for v in ref_size)
        self.work_size = tuple(int(v) for v in work_size)
        self.transform = canonical_transform(transform)
        self.ground = None if ground is None else int(ground)
        self.frame = int(frame) % 4
        self.fast = quarter_turn(self.transform)
        k = samples_per_axis(largest_scale(self.transform))
        self.offsets = (np.arange(k, dtype=np.float64) + 0.5) / k

    def reference_cells(self, occupancy: np.ndarray) -> np.ndarray | None:
        """The occupied cells in the reference's frame (lexicographic order), or None when the
        shape does not fit the reference's grid."""
        occ = np.rot90(np.asarray(occupancy, dtype=bool), self.frame, axes=(0, 1))
        try:
            off = centre_offset(occ.shape, self.ref_size)
        except ValueError:
            return None
        return np.argwhere(occ) + np.asarray(off, dtype=np.int64)

    def reference_grid(self, occupancy: np.ndarray) -> np.ndarray | None:
        """The shape as a bool grid on the reference's grid (None when it does not fit)."""
        cells = self.reference_cells(occupancy)
        if cells is None:
            return None
        grid = np.zeros(self.ref_size, dtype=bool)
        grid[tuple(cells.T)] = True
        return grid

    def place(self, occupancy: np.ndarray) -> tuple[np.ndarray, int] | None:
        """``(flat indices of the workspace cells, cells cut off beyond the workspace)`` of the
        shape, or None when it does not fit the reference's grid."""
        cells = self.reference_cells(occupancy)
        if cells is None or len(cells) == 0:
            return None
        if self.fast:
            return self._place_fast(cells)
        grid = np.zeros(self.ref_size, dtype=bool)
        grid[tuple(cells.T)] = True
        tg = target_grid(grid, self.transform, self.work_size, ground=self.ground, warn=False)
        return np.flatnonzero(tg.grid), int(tg.clipped)

    def _axis_values(self, cells: np.ndarray) -> list[list[np.ndarray]]:
        """Per workspace axis, the distinct per-sample cell coordinates (one array per sample
        offset that gives a different one), as ``target_grid`` computes them."""
        r, t = self.transform[:3, :3], self.transform[:3, 3]
        out = []
        for a in range(3):
            b = int(np.flatnonzero(r[a])[0])
            src = cells[:, b].astype(np.float64)
            vals: list[np.ndarray] = []
            for o in self.offsets:
                v = np.floor(r[a, b] * (src + o) + t[a]).astype(np.int64)
                if not any(np.array_equal(v, w) for w in vals):
                    vals.append(v)
            out.append(vals)
        if self.ground is not None:
            dz = self.ground - int(min(v.min() for v in out[2]))
            out[2] = [v + dz for v in out[2]]
        return out

    def _place_fast(self, cells: np.ndarray) -> tuple[np.ndarray, int]:
        xs, ys, zs = self._axis_values(cells)
        nx, ny, nz = self.work_size
        flat = np.zeros(nx * ny * nz, dtype=bool)
        cut: list[np.ndarray] = []
        for x in xs:
            for y in ys:
                for z in zs:
                    ok = (x >= 0) & (x < nx) & (y >= 0) & (y < ny) & (z >= 0) & (z < nz)
                    flat[(x[ok] * ny + y[ok]) * nz + z[ok]] = True
                    if not ok.all():
                        cut.append(np.stack([x[~ok], y[~ok], z[~ok]], axis=1))
        clipped = len(cell_groups(np.concatenate(cut))[1]) if cut else 0
        return np.flatnonzero(flat), clipped


def _shift_order(radius: int) -> list[tuple[int, int]]:
    """Every shift within ``radius`` in x and y, nearest first (ties: by x, then y)."""
    r = range(-radius, radius + 1)
    return sorted(((dx, dy) for dx in r for dy in r), key=lambda s: (abs(s[0]) + abs(s[1]), max(map(abs, s)), s))


class Objective:
    """Scores candidate cells against the input (see the module docstring)."""

    def __init__(self, query: np.ndarray, fixed: np.ndarray | None, own: np.ndarray, *, lambda_under: float,
                 lambda_in: float, lambda_out: float, radius: int) -> None:
        q = np.asarray(query, dtype=bool)
        f = np.zeros_like(q) if fixed is None else np.asarray(fixed, dtype=bool)
        q = q | f
        self.shape = q.shape
        self.radius = int(radius)
        self.lambdas = (float(lambda_under), float(lambda_in), float(lambda_out))
        self.n_fixed = int(np.count_nonzero(f))
        self.n_input = int(np.count_nonzero(q))
        cells = np.argwhere(q)
        lo, hi = cells.min(axis=0), cells.max(axis=0) + 1
        box = np.zeros(q.shape, dtype=bool)
        box[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = True
        top = q.shape[2] - 1 - np.argmax(q[:, :, ::-1], axis=2)
        under = q.any(axis=2)[:, :, None] & (np.arange(q.shape[2])[None, None, :] < top[:, :, None])
        own = np.asarray(own, dtype=bool) & ~under & ~q
        code = np.where(box, INSIDE, OUTSIDE)
        code[own] = np.where(box[own], OWN_IN, OWN_OUT)
        code[under & ~q] = UNDER
        code[q] = COVERED
        code[f] = FIXED
        self.own = (int(np.count_nonzero(own & box)), int(np.count_nonzero(own & ~box)))
        r = self.radius
        self.codes = np.pad(code, ((r, r), (r, r), (0, 0)), constant_values=OFF_GRID).ravel()
        self.shifts = _shift_order(r)
        py, nz = q.shape[1] + 2 * r, q.shape[2]
        self._steps = np.array([dx * py * nz + dy * nz for dx, dy in self.shifts], dtype=np.int64)

    def _padded(self, flat: np.ndarray) -> np.ndarray:
        nx, ny, nz = self.shape
        r = self.radius
        x, rest = np.divmod(flat, ny * nz)
        y, z = np.divmod(rest, nz)
        return ((x + r) * (ny + 2 * r) + (y + r)) * nz + z

    def _table(self, flat: np.ndarray, clipped: int) -> tuple[np.ndarray, np.ndarray]:
        """Per shift (in :attr:`shifts` order): the scores and the target's cell counts per class
        (``clipped`` cells already cut off count as beyond the workspace)."""
        base = self._padded(np.asarray(flat, dtype=np.int64))
        n = len(self.shifts)
        codes = self.codes[base[None, :] + self._steps[:, None]]
        table = np.bincount((codes + CLASSES * np.arange(n)[:, None]).ravel(), minlength=CLASSES * n)
        table = table.reshape(n, CLASSES)
        table[:, FIXED] = self.n_fixed
        table[:, OFF_GRID] += int(clipped)
        # element-wise operations in a fixed order: the same floats on every machine
        lu, li, lo = self.lambdas
        new_in, new_out = table[:, INSIDE], table[:, OUTSIDE] + table[:, OFF_GRID]
        lost_in, lost_out = self.own[0] - table[:, OWN_IN], self.own[1] - table[:, OWN_OUT]
        scores = (table[:, COVERED] + table[:, FIXED]).astype(np.float64) - lu * table[:, UNDER]
        scores = scores - li * (new_in + lost_in) - lo * (new_out + lost_out)
        return scores, table

    def best(self, flat: np.ndarray, clipped: int) -> tuple[float, tuple[int, int], tuple[int, ...]]:
        """``(score, shift, counts)`` of the best shift of the cells ``flat`` (flat workspace
        indices; ties: the nearest shift); ``counts``: :meth:`counts`'s tuple."""
        scores, table = self._table(flat, clipped)
        i = int(np.argmax(scores))
        return float(scores[i]), self.shifts[i], self._counts(table[i])

    def at(self, flat: np.ndarray, clipped: int, shift: tuple[int, int]) -> tuple[float, tuple[int, int], tuple]:
        """Like :meth:`best`, at the given ``shift``."""
        scores, table = self._table(flat, clipped)
        i = self.shifts.index(tuple(shift))
        return float(scores[i]), self.shifts[i], self._counts(table[i])

    def _counts(self, row: np.ndarray) -> tuple[int, ...]:
        return (int(row[COVERED] + row[FIXED]), int(row[UNDER]), int(row[INSIDE]), int(row[OUTSIDE] + row[OFF_GRID]),
                int(self.own[0] - row[OWN_IN] + self.own[1] - row[OWN_OUT]))

    def counts(self, counts: tuple[int, ...]) -> dict[str, int]:
        """The counts of :meth:`best` by name: ``input`` cells (fixed ones included), ``covered``
        (the fixed cells included), target cells ``under`` input cells, on new cells ``inside`` the
        input's bounding box and ``outside`` it (beyond the workspace included), and the matched
        instance's free cells the target leaves empty (``dropped``)."""
        return {"input": self.n_input, **dict(zip(("covered", "under", "inside", "outside", "dropped"), counts))}

    def grid(self, flat: np.ndarray, shift: tuple[int, int], fixed: np.ndarray | None) -> np.ndarray:
        """The workspace grid of the cells ``flat`` moved by ``shift`` (cut at the workspace's
        edge), with the fixed cells."""
        g = np.zeros(self.shape, dtype=bool)
        nx, ny, nz = self.shape
        x, rest = np.divmod(np.asarray(flat, dtype=np.int64), ny * nz)
        y, z = np.divmod(rest, nz)
        x, y = x + shift[0], y + shift[1]
        ok = (x >= 0) & (x < nx) & (y >= 0) & (y < ny)
        g[x[ok], y[ok], z[ok]] = True
        if fixed is not None:
            g |= np.asarray(fixed, dtype=bool)
        return g
