"""Bricks placed on a voxel grid, in build order.

An :class:`Assembly` keeps its bricks in build order together with two grids that are
updated brick by brick: ``occupancy`` (bool, True where a cell is filled) and ``index``
(int32, the build-order index of the brick filling each cell, -1 where empty). Every
placement is validated; errors name the brick (index and, if given, the key the input
file used for it).

An assembly may also hold **fixed parts** (:class:`~.fixed.FixedPart`: LDraw parts of an
input model that are not catalogue bricks). They are not bricks: ``len``, iteration,
``bricks``, ``counts`` and ``index`` see bricks only. Their cells are in ``occupancy`` (so
anything that looks at the occupied cells sees them) and in ``fixed_occupancy``; no brick may
overlap them. Fixed parts may share cells with each other (two plates stacked in one layer).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace

import numpy as np
from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.core.limits import max_bricks, max_grid

from .bounds import check_fixed
from .bricks import BY_NAME, BrickType
from .fixed import FixedPart, support_cells

DEFAULT_GRID: tuple[int, int, int] = (48, 48, 48)


@dataclass(frozen=True)
class Brick:
    """One placed brick. ``(x, y, z)`` is its minimum corner; it fills one layer ``z``."""

    type: str
    """Catalogue name (see :mod:`.bricks`), e.g. ``"2x4"``."""
    x: int
    y: int
    z: int
    ori: int = 0
    """0: short side along x; 1: long side along x. Always 0 for square bricks."""
    part: str | None = field(default=None, compare=False)
    """Semantic part label (``"legs"``, ``"seat"``, ...), if known."""
    key: str | None = field(default=None, compare=False)
    """The id the input file gave this brick, if any (kept for reports)."""

    @property
    def brick_type(self) -> BrickType:
        return BY_NAME[self.type]

    @property
    def footprint(self) -> tuple[int, int]:
        """Extent ``(along x, along y)``."""
        return self.brick_type.footprint(self.ori)

    @property
    def slices(self) -> tuple[slice, slice, int]:
        sx, sy = self.footprint
        return (slice(self.x, self.x + sx), slice(self.y, self.y + sy), self.z)

    def cells(self) -> np.ndarray:
        """The ``(n, 3)`` integer coordinates of the cells this brick fills."""
        sx, sy = self.footprint
        gx, gy = np.meshgrid(np.arange(sx), np.arange(sy), indexing="ij")
        n = sx * sy
        return np.stack(
            [gx.ravel() + self.x, gy.ravel() + self.y, np.full(n, self.z)], axis=1
        ).astype(np.int64)

    def pose(self) -> tuple[str, int, int, int, int]:
        """What two bricks must share to be the same placement."""
        return (self.type, self.x, self.y, self.z, self.ori)


def check_grid_size(grid_size: Iterable[int], *, file: str | None = None) -> tuple[int, int, int]:
    """Validate a grid size against the configured limits, before anything is allocated."""
    try:
        gs = tuple(int(v) for v in grid_size)
    except (TypeError, ValueError):
        raise AssemblyError(f"grid size must be three integers, got {grid_size!r}", file=file) from None
    if len(gs) != 3 or any(v <= 0 for v in gs):
        raise AssemblyError(f"grid size must be three positive integers, got {list(gs)}", file=file)
    limit = max_grid()
    if max(gs) > limit:
        raise AssemblyError(
            f"grid size {list(gs)} exceeds the limit of {limit} cells per axis "
            "(set ASSEMBLYCOMPLETE_MAX_GRID to raise it)",
            file=file,
        )
    return gs  # type: ignore[return-value]


def check_brick_count(n: int, *, file: str | None = None) -> None:
    limit = max_bricks()
    if n > limit:
        raise AssemblyError(
            f"{n} bricks exceed the limit of {limit} (set ASSEMBLYCOMPLETE_MAX_BRICKS to raise it)",
            file=file,
        )


class Assembly:
    """Bricks in build order on a grid, with occupancy and per-cell brick index."""

    def __init__(
        self,
        grid_size: Iterable[int] = DEFAULT_GRID,
        bricks: Iterable[Brick] = (),
        *,
        name: str | None = None,
        category: str | None = None,
        metadata: dict | None = None,
        fixed: Iterable[FixedPart] = (),
    ) -> None:
        self.grid_size: tuple[int, int, int] = check_grid_size(grid_size)
        self.name = name
        self.category = category
        self.metadata: dict = dict(metadata or {})
        self._bricks: list[Brick] = []
        self._fixed: list[FixedPart] = []
        self._fixed_grid: np.ndarray | None = None
        self.occupancy = np.zeros(self.grid_size, dtype=bool)
        self.index = np.full(self.grid_size, -1, dtype=np.int32)
        for b in bricks:
            self.add(b)
        for f in fixed:
            self.add_fixed(f)

    # --- container protocol -------------------------------------------------
    @property
    def bricks(self) -> tuple[Brick, ...]:
        return tuple(self._bricks)

    def __len__(self) -> int:
        return len(self._bricks)

    def __iter__(self) -> Iterator[Brick]:
        return iter(self._bricks)

    def __getitem__(self, i: int) -> Brick:
        return self._bricks[i]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Assembly):
            return NotImplemented
        return (
            self.grid_size == other.grid_size
            and [b.pose() for b in self] == [b.pose() for b in other]
            and [f.pose() for f in self._fixed] == [f.pose() for f in other._fixed]
        )

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        fixed = f" and {len(self._fixed)} fixed parts" if self._fixed else ""
        return f"<Assembly{label} {len(self)} bricks{fixed} on {self.grid_size}>"

    # --- fixed parts ----------------------------------------------------------
    @property
    def fixed(self) -> tuple[FixedPart, ...]:
        """The fixed parts, in the order they were added."""
        return tuple(self._fixed)

    @property
    def fixed_occupancy(self) -> np.ndarray:
        """Bool grid of the cells held by fixed parts (all False without any)."""
        if self._fixed_grid is None:
            return np.zeros(self.grid_size, dtype=bool)
        return self._fixed_grid.copy()

    def add_fixed(self, part: FixedPart) -> int:
        """Add a fixed part (AssemblyError if a value breaks a bound of :mod:`.bounds`, e.g. a cell
        outside the grid, or a cell holds a brick);
        returns its index among the fixed parts."""
        j = len(self._fixed)
        check_fixed(part, self.grid_size)  # mass, position, rotation, cells: the stated bounds (.bounds)
        cells = part.cells_array()
        if len(cells):
            held = self.index[cells[:, 0], cells[:, 1], cells[:, 2]]
            if (held >= 0).any():
                i = int(held[held >= 0][0])
                raise AssemblyError(f"{part.describe()} overlaps brick {i}", brick=i, key=self._bricks[i].key)
        if self._fixed_grid is None:
            self._fixed_grid = np.zeros(self.grid_size, dtype=bool)
        if len(cells):
            self._fixed_grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
            self.occupancy[cells[:, 0], cells[:, 1], cells[:, 2]] = True
        self._fixed.append(part)
        return j

    def settle_fixed(self, which: Iterable[int] | None = None) -> None:
        """Find where the weight of fixed parts ``which`` (default: all) goes on this model (the
        rule in :mod:`.fixed`) and store it in the parts (``rests_on``)."""
        if not self._fixed:
            return
        grid = self._fixed_grid
        for j in range(len(self._fixed)) if which is None else which:
            f = self._fixed[j]
            self._fixed[j] = replace(f, rests_on=support_cells(f.cells_array(), self.index, grid))

    def without_fixed(self) -> "Assembly":
        """A copy with the bricks only."""
        return Assembly(self.grid_size, self._bricks, name=self.name, category=self.category, metadata=self.metadata)

    # --- editing --------------------------------------------------------------
    def _checked(self, brick: Brick, i: int) -> Brick:
        bt = BY_NAME.get(brick.type)
        if bt is None:
            raise AssemblyError(
                f"unknown brick type {brick.type!r} (known: {', '.join(BY_NAME)})",
                brick=i,
                key=brick.key,
            )
        if brick.ori not in (0, 1):
            raise AssemblyError(f"orientation must be 0 or 1, got {brick.ori!r}", brick=i, key=brick.key)
        for name in ("x", "y", "z"):
            v = getattr(brick, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise AssemblyError(f"{name} must be an integer, got {v!r}", brick=i, key=brick.key)
        if type(brick.x) is not int or type(brick.y) is not int or type(brick.z) is not int:
            brick = replace(brick, x=int(brick.x), y=int(brick.y), z=int(brick.z))  # numpy integers
        if bt.square and brick.ori != 0:
            brick = replace(brick, ori=0)
        sx, sy = bt.footprint(brick.ori)
        gx, gy, gz = self.grid_size
        if not (
            0 <= brick.x and brick.x + sx <= gx and 0 <= brick.y and brick.y + sy <= gy and 0 <= brick.z < gz
        ):
            raise AssemblyError(
                f"{brick.type} at ({brick.x}, {brick.y}, {brick.z}) ori {brick.ori} "
                f"lies outside the {gx}x{gy}x{gz} grid",
                brick=i,
                key=brick.key,
            )
        if self._fixed_grid is not None and self._fixed_grid[brick.slices].any():
            sl = brick.slices
            cells = {(int(x), int(y), sl[2]) for x, y in np.argwhere(self._fixed_grid[sl]) + (brick.x, brick.y)}
            j = next(j for j, f in enumerate(self._fixed) if cells.intersection(f.cells))
            raise AssemblyError(
                f"{brick.type} at ({brick.x}, {brick.y}, {brick.z}) overlaps fixed part {j} ({self._fixed[j].part})",
                brick=i,
                key=brick.key,
            )
        region = self.index[brick.slices]
        if (region >= 0).any():
            other = int(region[region >= 0].flat[0])
            ob = self._bricks[other]
            what = f"brick {other}" + (f" (key {ob.key!r})" if ob.key is not None else "")
            raise AssemblyError(
                f"{brick.type} at ({brick.x}, {brick.y}, {brick.z}) overlaps {what}",
                brick=i,
                key=brick.key,
            )
        return brick

    def can_add(self, brick: Brick) -> bool:
        """True if ``brick`` could be added (known, in grid, no overlap)."""
        try:
            self._checked(brick, len(self._bricks))
        except AssemblyError:
            return False
        return True

    def add(self, brick: Brick) -> int:
        """Place ``brick`` last in build order; returns its index. Raises AssemblyError."""
        i = len(self._bricks)
        check_brick_count(i + 1)
        brick = self._checked(brick, i)
        s = brick.slices
        self.occupancy[s] = True
        self.index[s] = i
        self._bricks.append(brick)
        return i

    def remove(self, i: int) -> Brick:
        """Take out brick ``i``; later bricks move one place up in build order."""
        n = len(self._bricks)
        if not -n <= i < n:
            raise IndexError(f"no brick {i} in an assembly of {n}")
        i %= n
        brick = self._bricks.pop(i)
        s = brick.slices
        self.occupancy[s] = False
        self.index[s] = -1
        if i < n - 1:
            later = self.index > i
            self.index[later] -= 1
        return brick

    def pop(self) -> Brick:
        """Take out the last brick placed."""
        return self.remove(len(self._bricks) - 1)

    def copy(self) -> "Assembly":
        new = Assembly.__new__(Assembly)
        new.grid_size = self.grid_size
        new.name = self.name
        new.category = self.category
        new.metadata = dict(self.metadata)
        new._bricks = list(self._bricks)
        new._fixed = list(self._fixed)
        new._fixed_grid = None if self._fixed_grid is None else self._fixed_grid.copy()
        new.occupancy = self.occupancy.copy()
        new.index = self.index.copy()
        return new

    # --- queries --------------------------------------------------------------
    def require_nonempty(self, *, file: str | None = None) -> None:
        """An error unless the model has a brick or a fixed part that fills a cell."""
        if not self._bricks and not (self._fixed_grid is not None and self._fixed_grid.any()):
            raise AssemblyError("the model has no bricks", file=file)

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Inclusive min and exclusive max cell corner of the filled cells."""
        self.require_nonempty()
        filled = np.argwhere(self.occupancy)
        return filled.min(axis=0), filled.max(axis=0) + 1

    def size(self) -> tuple[int, int, int]:
        """Extent of the bounding box ``(x, y, z)`` in cells."""
        lo, hi = self.bounding_box()
        return tuple(int(v) for v in hi - lo)  # type: ignore[return-value]

    def counts(self) -> Counter:
        """How many bricks of each catalogue type (load blocks included under their name)."""
        return Counter(b.type for b in self._bricks)

    def parts(self) -> list[str]:
        """Semantic part labels in order of first appearance."""
        seen: dict[str, None] = {}
        for b in self._bricks:
            if b.part is not None:
                seen.setdefault(b.part, None)
        return list(seen)

    def translated(self, dx: int, dy: int, dz: int, grid_size: Iterable[int] | None = None) -> "Assembly":
        """A copy moved by ``(dx, dy, dz)`` (on ``grid_size`` if given)."""
        moved = [replace(b, x=b.x + dx, y=b.y + dy, z=b.z + dz) for b in self._bricks]
        return Assembly(
            grid_size or self.grid_size,
            moved,
            name=self.name,
            category=self.category,
            metadata=self.metadata,
            fixed=[f.translated(dx, dy, dz) for f in self._fixed],
        )
