"""Label-free cuts: incomplete structures made from a complete model without its feature labels.

The library's own incomplete variants remove labelled features, exactly the units the partial
``S_com`` ranking searches over. A benchmark made only of those flatters that ranking, so the
matching benchmark also cuts models the ways a half-built or half-demolished model looks,
knowing nothing of their parts:

* ``top``: every brick above a horizontal plane is gone (a build stopped part way up);
* ``side``: every brick beyond a vertical plane across x or y is gone;
* ``oblique``: every brick beyond a random plane whose normal points upwards (tilted by up to
  about 70 degrees from the vertical) is gone;
* ``chunk``: a random connected chunk of bricks is gone (grown brick by brick from a random
  brick through the bricks it touches).

Each cut aims at a drawn share of the model's voxels (``fraction``, by default uniform on
[0.2, 0.4]; a brick goes when its centre lies beyond the plane, a chunk grows until it holds
that share), and every brick left without a stud path to the baseplate goes too (a physical
model has no floating bricks). Dropping those can take much more than the cut itself (a crown
held by the few bricks over its trunk), so a plane is moved back towards the model's edge, in
ten steps down to a twentieth of the voxels, until the total taken away is at most the drawn
share plus 0.15 (or as little as it gets). The result keeps the bricks' labels (they are never
read) and is turned by a random quarter turn about z, so the query's orientation tells nothing.

:func:`turned_like` gives the whole model turned and moved exactly as a cut's bricks were (the
withheld original in the cut's frame), :func:`centring` the move :func:`centred` makes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.library import rotate
from assemblycomplete.library.legolize import grounded

KINDS = ("top", "side", "oblique", "chunk")
"""The label-free cuts, in the order the benchmark cycles through them."""


@dataclass
class Cut:
    """One cut model and how it was made."""

    assembly: Assembly
    kind: str
    fraction: float
    """The share of voxels the cut aimed to take away."""
    removed: float
    """The share of voxels actually gone (floating bricks included)."""
    turn: int
    """Quarter turns about z applied after the cut."""
    kept: tuple[int, ...] = ()
    """The model's bricks the cut kept (indices into its bricks), in the order of the cut's bricks."""


def _voxel_weights(asm: Assembly) -> tuple[np.ndarray, np.ndarray]:
    """Brick centres ``(n, 3)`` (voxel units) and voxel counts ``(n,)``."""
    cells = [b.cells() for b in asm.bricks]
    return np.array([c.mean(axis=0) + 0.5 for c in cells]), np.array([len(c) for c in cells], dtype=np.float64)


def _plane_keep(centres: np.ndarray, weights: np.ndarray, normal: np.ndarray, fraction: float) -> np.ndarray:
    """Bricks kept by a plane with ``normal`` placed so that about ``fraction`` of the voxels lie beyond it."""
    h = centres @ normal
    order = np.argsort(-h, kind="stable")
    share = np.cumsum(weights[order]) / weights.sum()
    cut = int(np.searchsorted(share, fraction))  # bricks [0, cut] along the normal go
    keep = np.ones(len(h), dtype=bool)
    keep[order[: cut + 1]] = False
    return keep


def _touching(asm: Assembly) -> list[list[int]]:
    """For every brick, the bricks sharing a face with it (above, below or beside)."""
    owner = np.full(asm.grid_size, -1, dtype=np.int64)
    for i, b in enumerate(asm.bricks):
        c = b.cells()
        owner[c[:, 0], c[:, 1], c[:, 2]] = i
    near: list[set[int]] = [set() for _ in asm.bricks]
    for axis in range(3):
        a = np.moveaxis(owner, axis, 0)
        lo, hi = a[:-1], a[1:]
        pair = (lo >= 0) & (hi >= 0) & (lo != hi)
        for i, j in zip(lo[pair].tolist(), hi[pair].tolist()):
            near[i].add(j)
            near[j].add(i)
    return [sorted(s) for s in near]


def _chunk_keep(asm: Assembly, weights: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    near = _touching(asm)
    start = int(rng.integers(len(asm)))
    gone = np.zeros(len(asm), dtype=bool)
    frontier = [start]
    total = weights.sum()
    taken = 0.0
    while frontier and taken < fraction * total:
        i = frontier.pop(int(rng.integers(len(frontier))))  # random growth, not a breadth-first ball
        if gone[i]:
            continue
        gone[i] = True
        taken += weights[i]
        frontier.extend(j for j in near[i] if not gone[j])
    return ~gone


def cut(asm: Assembly, kind: str, rng: np.random.Generator, *, fraction: float | None = None,
        fraction_range: tuple[float, float] = (0.2, 0.4), turn: bool = True) -> Cut:
    """``asm`` cut the ``kind`` way (:data:`KINDS`), floating bricks dropped, turned and re-centred."""
    if kind not in KINDS:
        raise ValueError(f"cut kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if len(asm) < 2:
        raise ValueError(f"{asm.name or 'the model'} has {len(asm)} brick(s): nothing to cut")
    f = float(rng.uniform(*fraction_range)) if fraction is None else float(fraction)
    centres, weights = _voxel_weights(asm)
    normal = None
    if kind == "top":
        normal = np.array([0.0, 0.0, 1.0])
    elif kind == "side":
        axis = int(rng.integers(2))
        normal = np.zeros(3)
        normal[axis] = 1.0 if rng.random() < 0.5 else -1.0
    elif kind == "oblique":
        phi = float(rng.uniform(0.0, 2.0 * np.pi))
        tilt = float(rng.uniform(np.radians(20.0), np.radians(70.0)))
        normal = np.array([np.sin(tilt) * np.cos(phi), np.sin(tilt) * np.sin(phi), np.cos(tilt)])
    if normal is None:
        part, kept = _standing(asm, _chunk_keep(asm, weights, f, rng))
    else:
        best = None
        for share in np.linspace(f, 0.05, 10):
            candidate, kept = _standing(asm, _plane_keep(centres, weights, normal, float(share)))
            gone = 1.0 - _voxels(candidate) / weights.sum()
            if best is None or gone < best[0]:
                best = (gone, candidate, kept)
            if gone <= f + 0.15:
                break
        _, part, kept = best
    k = int(rng.integers(4)) if turn else 0
    if len(part):
        part = rotate(part, k)
    return Cut(part, kind, f, 1.0 - _voxels(part) / weights.sum(), k, kept)


def _voxels(asm: Assembly) -> float:
    return float(sum(len(b.cells()) for b in asm.bricks))


def _standing(asm: Assembly, keep: np.ndarray) -> tuple[Assembly, tuple[int, ...]]:
    """The kept bricks less those left without a stud path to the baseplate, and their indices in ``asm``."""
    idx = [i for i in range(len(asm)) if keep[i]]
    part = Assembly(asm.grid_size, [replace(asm.bricks[i]) for i in idx], name=asm.name, category=asm.category)
    if not len(part):
        return part, ()
    ok = grounded(part)
    kept = tuple(i for i, g in zip(idx, ok) if g)
    return Assembly(asm.grid_size, [b for b, g in zip(part.bricks, ok) if g], name=asm.name,
                    category=asm.category), kept


def turned_like(asm: Assembly, c: Cut) -> list[Brick]:
    """The bricks of ``asm`` (the model ``c`` was cut from) turned and moved exactly as the cut's
    bricks were: the cut's bricks are among them, at the same places. They may reach beyond the
    grid (a model cut near one side, then turned and re-centred), so they are bricks, not an
    :class:`Assembly`."""
    if not c.kept or len(c.kept) != len(c.assembly):
        raise ValueError(f"{asm.name or 'the model'}: the cut records no kept bricks to place the model by")
    full = rotate(asm, c.turn)  # the same turn, re-centred on the grid (brick order kept) ...
    first, placed = c.assembly.bricks[0], full.bricks[c.kept[0]]
    dx, dy = first.x - placed.x, first.y - placed.y  # ... then moved as the cut's bricks were
    return [replace(b, x=b.x + dx, y=b.y + dy) for b in full.bricks]


def centring(asm: Assembly, grid=(48, 48, 48)) -> tuple[int, int, int]:
    """The whole-cell move ``(dx, dy, dz)`` that :func:`centred` makes."""
    lo, hi = asm.bounding_box()
    gx, gy, _ = grid
    dx = (gx - int(hi[0] - lo[0])) // 2 - int(lo[0])
    dy = (gy - int(hi[1] - lo[1])) // 2 - int(lo[1])
    return dx, dy, -int(lo[2])


def centred(asm: Assembly, grid=(48, 48, 48)) -> Assembly:
    """``asm`` moved (whole cells) so that its bounding box is centred in x and y on ``grid`` and stands on z = 0."""
    return asm.translated(*centring(asm, grid), grid_size=grid)
