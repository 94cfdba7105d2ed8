"""Fixed parts: LDraw parts of an input model that are not catalogue bricks.

A :class:`FixedPart` occupies grid cells (by the voxelization rule of
:mod:`.parts.envelope`), has a mass, and keeps what is needed to write it back unchanged:
its LDraw file name, colour and transform. It is never in the inventory and never moved or
removed by the agent; the assembly's occupancy includes its cells, so matching, similarity,
the action masks and the outputs see them.

**Where its weight goes** (:func:`support_cells`, the conservative stability rule): straight
down each of the part's columns, through any fixed parts below, to the first cell that is a
brick or the ground (``z = -1``); the weight is split equally over the columns that reach
one. A column that ends in an empty cell carries nothing. A part with no such column hangs on
the bricks beside or above it (every brick cell next to one of its cells takes an equal
share); a part touching no brick at all, or filling no cell, carries no load. Fixed parts are never supports: a
brick resting only on fixed parts is not held by them (it floats, and collapses). The
supports are found once, on the model as it is read (:meth:`Assembly.settle_fixed`), and
stored with the part, so bricks added later never take a share.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

Cell = tuple[int, int, int]

LDU_STUD = 20
"""LDraw units per stud pitch (one grid cell along x or y)."""
LDU_BRICK = 24
"""LDraw units per brick height (one grid layer)."""


@dataclass(frozen=True)
class FixedPart:
    """One foreign LDraw part placed in an assembly."""

    part: str
    """The LDraw file name as the model names it (``"3023.dat"``, ``"s\\\\3039s01.dat"``)."""
    colour: str
    """The LDraw colour code as written (``"4"``, ``"0x2FF0000"``)."""
    position: tuple[float, float, float]
    """LDraw position in the assembly's frame: ``X = 20 x``, ``Y = -24 z``, ``Z = 20 y`` at grid
    ``(x, y, z)`` (the frame our own LDraw files are written in)."""
    rotation: tuple[float, ...]
    """The 3x3 LDraw matrix ``a b c d e f g h i``, row by row."""
    cells: tuple[Cell, ...]
    """The grid cells the part fills, sorted."""
    mass: float
    """kg."""
    rests_on: tuple[Cell, ...] = ()
    """Where its weight goes: brick cells, and ``(x, y, -1)`` for a column on the ground."""
    key: str | None = field(default=None, compare=False)
    """The source the part came from (e.g. ``"line 12"``), kept for reports."""

    def cells_array(self) -> np.ndarray:
        return np.array(self.cells, dtype=np.int64).reshape(-1, 3)

    def pose(self) -> tuple:
        """What two fixed parts must share to be the same placement."""
        return (self.part.lower(), self.colour, self.position, self.rotation, self.cells, self.mass, self.rests_on)

    def translated(self, dx: int, dy: int, dz: int) -> "FixedPart":
        X, Y, Z = self.position
        return replace(
            self,
            position=(X + LDU_STUD * dx, Y - LDU_BRICK * dz, Z + LDU_STUD * dy),
            cells=tuple((x + dx, y + dy, z + dz) for x, y, z in self.cells),
            rests_on=tuple((x + dx, y + dy, z + dz if z >= 0 else -1) for x, y, z in self.rests_on),
        )

    def describe(self) -> str:
        return f"fixed part {self.part}" + (f" ({self.key})" if self.key else "")


def cells_tuple(cells: np.ndarray) -> tuple[Cell, ...]:
    """Sorted, unique cells as a tuple of integer triples."""
    arr = np.unique(np.asarray(cells, dtype=np.int64).reshape(-1, 3), axis=0)
    return tuple((int(a), int(b), int(c)) for a, b, c in arr)


def support_cells(cells: np.ndarray, brick_index: np.ndarray, fixed: np.ndarray) -> tuple[Cell, ...]:
    """The supports of a fixed part filling ``cells`` (see the module docstring), given the
    grid of brick indices (-1 where no brick) and the grid of cells held by fixed parts."""
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    if not len(cells):
        return ()
    order = np.lexsort((cells[:, 2], cells[:, 1], cells[:, 0]))
    c = cells[order]
    first = np.ones(len(c), dtype=bool)
    first[1:] = (c[1:, 0] != c[:-1, 0]) | (c[1:, 1] != c[:-1, 1])
    out: list[Cell] = []
    for x, y, z in c[first]:  # the lowest cell of each column
        z = int(z) - 1
        while z >= 0 and brick_index[x, y, z] < 0 and fixed[x, y, z]:
            z -= 1
        if z < 0:
            out.append((int(x), int(y), -1))
        elif brick_index[x, y, z] >= 0:
            out.append((int(x), int(y), z))
    if out:
        return tuple(out)
    # no column reaches a support: hang on the bricks next to the part (sides, above, below)
    gx, gy, gz = brick_index.shape
    side: set[Cell] = set()
    for dx, dy, dz in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)):
        n = cells + (dx, dy, dz)
        ok = (n >= 0).all(axis=1) & (n[:, 0] < gx) & (n[:, 1] < gy) & (n[:, 2] < gz)
        n = n[ok]
        n = n[brick_index[n[:, 0], n[:, 1], n[:, 2]] >= 0]
        side.update((int(a), int(b), int(d)) for a, b, d in n)
    return tuple(sorted(side))
