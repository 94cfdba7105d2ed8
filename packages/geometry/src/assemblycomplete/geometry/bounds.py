"""Stated bounds on the physical quantities and coordinates a model file may carry.

Bricks are catalogue types on whole grid cells, so their sizes and masses are the catalogue's
and their positions are checked against the grid (at most ``ASSEMBLYCOMPLETE_MAX_GRID`` cells
per axis). A fixed part (:mod:`.fixed`) carries numbers of its own, and every reader that makes
one (native v2 ``"fixed"``, our LDraw ``FIXED`` lines, a part resolved through a parts library)
goes through :meth:`Assembly.add_fixed <.assembly.Assembly.add_fixed>`, which refuses, naming
the part, a part whose

- ``mass`` is not a finite number from 0 to :data:`MAX_PART_MASS` kg (0: a part without solid);
- ``position`` is not three finite numbers within :func:`ldu_bound` LDU of the origin (twice
  the largest grid's height in LDraw units, 12 288 LDU for the default 256 cells);
- ``rotation`` is not nine finite numbers of at most :data:`MAX_ROTATION_ENTRY` in magnitude;
- ``cells`` are not inside the grid, or ``rests_on`` names a cell outside it (``z = -1``,
  the ground, allowed); the readers refuse a cell coordinate beyond :data:`CELL_BOUND` even
  before that.

So a file saying ``"mass": 1e+300`` is an error, not a model that is "stable" with every
score 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.core.limits import max_grid

if TYPE_CHECKING:
    from .fixed import FixedPart

CELL_BOUND = 2**31 - 1
"""Largest magnitude of a cell coordinate a reader turns into an array (the grid limit refuses
far less; this keeps a huge number from overflowing before that check)."""
MAX_PART_MASS = 10.0
"""Heaviest fixed part accepted, kg (the largest LEGO baseplates weigh about 0.3 kg)."""
MAX_ROTATION_ENTRY = 10.0
"""Largest magnitude of an entry of a fixed part's 3x3 LDraw matrix (1 for a rotation; a
part scaled more than tenfold is not a part of a model)."""


def ldu_bound() -> float:
    """Largest magnitude of a fixed part's LDraw coordinate: 2 x 24 LDU x the grid limit."""
    return 2.0 * 24 * max_grid()


def _finite(values: Sequence[object], bound: float) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and abs(v) <= bound
               for v in values)


def _inside(cell: Sequence[int], grid: Sequence[int], ground: bool = False) -> bool:
    return all(0 <= c < g for c, g in zip(cell[:2], grid[:2])) and (
        0 <= cell[2] < grid[2] or (ground and cell[2] == -1))


def check_fixed(part: FixedPart, grid: Sequence[int]) -> None:
    """Refuse ``part`` (an :class:`AssemblyError` naming it) when a value breaks a bound of the
    module docstring; ``grid`` is the assembly's grid size."""
    def bad(msg: str) -> AssemblyError:
        return AssemblyError(f"{part.describe()}: {msg}")

    m = part.mass
    if isinstance(m, bool) or not isinstance(m, (int, float)) or not (0 <= m <= MAX_PART_MASS):
        raise bad(f"mass {m!r} kg is outside the accepted 0 to {MAX_PART_MASS:g} kg for one part")
    bound = ldu_bound()
    if len(part.position) != 3 or not _finite(part.position, bound):
        raise bad(f"position {list(part.position)!r} must be three finite numbers within +-{bound:g} LDU")
    if len(part.rotation) != 9 or not _finite(part.rotation, MAX_ROTATION_ENTRY):
        raise bad(f"rotation must be nine finite numbers of magnitude at most {MAX_ROTATION_ENTRY:g}")
    gx, gy, gz = grid
    for c in part.cells:
        if not _inside(c, grid):
            raise bad(f"cell {tuple(c)} lies outside the {gx}x{gy}x{gz} grid")
    for c in part.rests_on:
        if not _inside(c, grid, ground=True):
            raise bad(f"rests_on cell {tuple(c)} lies outside the {gx}x{gy}x{gz} grid (z = -1 is the ground)")
