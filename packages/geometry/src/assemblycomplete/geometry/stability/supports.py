"""Propping up a structure that does not stand: short columns of 1x1 bricks under what collapses.

:func:`prop_up` answers, on the one-shot analysis (:func:`.solve.analyze`, one verdict rule):
which columns, added under the collapsing bricks, make the structure stand, taking nothing off.
A *column* is a stack of 1x1 bricks (:data:`PART`) filling the free cells right under one cell of
a brick, down to the ground or to the first brick below that does not collapse (a held brick);
it is built wherever there is room, inside the target or not (a repair that keeps every brick of
the input may still add bricks the original did not have: the IoU says what it costs).

The candidates: columns under the bricks of the collapse's region (the collapsing bricks and
those that hang on them, :func:`.removal.hanging_on`), then under the held bricks touching the
region from above or below (a collapsing brick may hang from the bricks over it: a column under
them takes the load off); the lowest brick first, then the one built last, and of each brick
first its best column (1x2 before 1x1, the shortest, then by cell) and only after every brick's
best one its others. Each column is added and the structure analysed: a column after which
fewer bricks collapse is kept, any other taken away again (it did not help), and the next
candidate is tried, until the structure stands. **The bound** (``max_columns``): at most as many columns as
bricks collapse in the input; at most ``max_checks`` analyses, none once ``deadline`` has passed.
When no set of columns is found the answer says why (:attr:`Props.reason`) and adds nothing.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from ..assembly import Assembly, Brick
from ..bricks import BY_NAME
from .removal import hanging_on
from .solve import analyze
from .verdicts import VerdictRule

__all__ = ["PARTS", "PROP_REASONS", "Props", "column_under", "prop_up"]

PARTS = ("1x2", "1x1")
"""The brick types of the columns, in the order tried (two studs hold a brick better than one)."""
PROP_REASONS = {
    "bound": "no {bound} columns under the collapsing bricks make it stand",
    "room": "no room for a column under the collapsing bricks",
    "helped": "no column under the collapsing bricks lowers the collapse ({tried} tried)",
    "checks": "no columns found in {checks} analyses (the search's limit)",
    "time": "no columns found before the search's time ran out",
}
"""Why :func:`prop_up` found no columns (:attr:`Props.reason`), in words."""


@dataclass(frozen=True)
class Props:
    """The answer of :func:`prop_up`."""

    columns: tuple[tuple[Brick, ...], ...]
    """The columns to add, each bottom brick first (() when none was found)."""
    checks: int
    """Stability analyses the search ran."""
    reason: str = ""
    """'' when the structure stands with ``columns``; else a key of :data:`PROP_REASONS`."""
    bound: int = 0
    """The most columns the search would add."""
    tried: int = 0
    """Columns tried (kept or not)."""

    @property
    def found(self) -> bool:
        return not self.reason

    @property
    def bricks(self) -> list[Brick]:
        """Every brick of the columns, column by column, bottom first."""
        return [b for col in self.columns for b in col]

    def why(self) -> str:
        return PROP_REASONS[self.reason].format(bound=self.bound, checks=self.checks,
                                                tried=self.tried) if self.reason else ""


def column_under(assembly: Assembly, top: Brick, held: Sequence[bool]) -> tuple[Brick, ...] | None:
    """The column of bricks like ``top`` (its part and orientation) under the cells of ``top``'s
    position one layer up: ``top`` and copies of it down the free cells, to the ground or to held
    bricks (``held[i]`` true; the layer where any of its cells is taken is the one it rests on).
    None when ``top``'s own cells are taken, or the column would rest on a brick that is not held
    (or on a fixed part), or leave the grid."""
    idx = assembly.index
    cells = [(int(x), int(y)) for x, y, _ in top.cells()]
    col: list[Brick] = []
    z = top.z
    while z >= 0 and all(idx[x, y, z] < 0 for x, y in cells):
        col.append(Brick(top.type, top.x, top.y, z, ori=top.ori))
        z -= 1
    if not col:  # (the top cells taken)
        return None
    if z >= 0 and any(idx[x, y, z] >= 0 and not held[int(idx[x, y, z])] for x, y in cells):
        return None
    col.reverse()
    if not all(assembly.can_add(b) for b in col):
        return None
    return tuple(col)


def _under(work: Assembly, i: int, held: Sequence[bool]) -> list[tuple[Brick, ...]]:
    """The columns under brick ``i``: of :data:`PARTS` in turn (each wholly under the brick), the
    shortest first, then by position."""
    b = work[i]
    if b.z == 0:
        return []
    foot = {(int(x), int(y)) for x, y, _ in b.cells()}
    out = []
    for part in PARTS:
        cols = []
        for x, y in sorted(foot):
            for ori in (0,) if BY_NAME[part].square else (0, 1):
                top = Brick(part, x, y, b.z - 1, ori=ori)
                if not {(int(u), int(v)) for u, v, _ in top.cells()} <= foot:
                    continue
                col = column_under(work, top, held)
                if col is not None:
                    cols.append(col)
        out += sorted(set(cols), key=lambda c: (len(c), c[-1].x, c[-1].y, c[-1].ori))
    return out


def _candidates(work: Assembly, collapsing: Sequence[int], tried: set) -> list[tuple[Brick, ...]]:
    """The columns under the region of the collapse and under the held bricks touching it (what the
    collapse may hang from), in the module docstring's order."""
    coll = set(collapsing)
    region = coll | set(hanging_on(work, coll))
    held = [i not in region for i in range(len(work))]
    idx = work.index
    touching = set()
    for i in region:
        xs, ys, z = work[i].slices
        for dz in (-1, 1):
            if 0 <= z + dz < idx.shape[2]:
                touching.update(int(j) for j in idx[xs, ys, z + dz].ravel() if j >= 0 and held[int(j)])
    first, rest = [], []
    for group in (region, touching):  # each brick's first column, the region's then the touching bricks'; then the others
        for i in sorted(group, key=lambda i: (work[i].z, -i)):
            cols = _under(work, i, held)
            first += cols[:1]
            rest += cols[1:]
    return [c for c in first + rest if c[-1].pose() not in tried]


def prop_up(assembly: Assembly, rule: str | VerdictRule = "stablelego", *, collapsing: Sequence[int] | None = None,
            max_columns: int | None = None, max_checks: int = 32, deadline: float | None = None) -> Props:
    """The columns that make ``assembly`` stand (see the module docstring). ``collapsing``: its
    collapsing bricks when known (else analysed here); ``max_columns``: the most columns (None:
    as many as collapse); ``deadline``: a ``time.perf_counter()`` value after which no analysis
    starts."""
    checks = 0
    if collapsing is None:
        res = analyze(assembly, rule=rule)
        checks += 1
        collapsing = [] if res.stable else list(res.collapsing)
    collapsing = sorted(set(int(i) for i in collapsing))
    bound = len(collapsing) if max_columns is None else int(max_columns)
    work, kept, tried = assembly.copy(), [], set()
    while collapsing:
        if len(kept) >= bound:
            return Props((), checks, "bound", bound, len(tried))
        cands = _candidates(work, collapsing, tried)
        if not cands:
            return Props((), checks, "helped" if tried else "room", bound, len(tried))
        if checks >= max_checks or (deadline is not None and time.perf_counter() > deadline):
            return Props((), checks, "checks" if checks >= max_checks else "time", bound, len(tried))
        col = cands[0]
        tried.add(col[-1].pose())  # (the column's top brick names it)
        for b in col:
            work.add(b)
        res = analyze(work, rule=rule)
        checks += 1
        now = [] if res.stable else list(res.collapsing)
        if len(now) < len(collapsing):  # (it helped: kept)
            kept.append(col)
            collapsing = now
        else:
            for _ in col:
                work.pop()
    return Props(tuple(kept), checks, "", bound, len(tried))
