"""Random test structures for the stability property tests: walls, towers, stairs with load
blocks, bridges, overhangs, in random build orders."""

from __future__ import annotations

import numpy as np
from assemblycomplete.geometry.assembly import Brick

GRID = (24, 12, 12)


# --- a small generator of test structures ---------------------------------------------------
def wall(rng) -> list[Brick]:
    """Running-bond wall of 1xN or 2xN bricks along x."""
    wide = rng.random() < 0.5
    full, half = ("2x4", "2x2") if wide else ("1x4", "1x2")
    length = int(rng.integers(2, 4)) * 4
    layers = int(rng.integers(2, 5))
    out = []
    for z in range(layers):
        x = 0
        if z % 2:
            out.append(Brick(half, 0, 0, z, ori=1))
            x = 2
        while x + 4 <= length:
            out.append(Brick(full, x, 0, z, ori=1))
            x += 4
        if x < length:
            out.append(Brick(half, x, 0, z, ori=1))
    return out


def tower(rng) -> list[Brick]:
    """A stack of 2x2/2x4 bricks drifting sideways by up to one stud per layer."""
    out, x = [], 8
    for z in range(int(rng.integers(3, 9))):
        x = int(np.clip(x + rng.integers(-1, 2), 0, 18))
        out.append(Brick(str(rng.choice(["2x2", "2x4"])), x, 2, z, ori=int(rng.integers(0, 2))))
    return out


def cantilever(rng) -> list[Brick]:
    """A stair of 2x4 bricks stepping out by 2 studs (StableLego's stair), maybe with a load."""
    steps = int(rng.integers(4, 10))
    out = [Brick("2x4", 2 * z, 1, z, ori=1) for z in range(steps)]
    if rng.random() < 0.5:
        out.append(Brick("load2x2", 2 * steps, 1, steps))
    return out


def bridge(rng) -> list[Brick]:
    """Two pillars, a span of 1x8 beams, bricks (and sometimes a load block) piled on the span."""
    h = int(rng.integers(1, 4))
    gap = int(rng.integers(2, 5))
    out = []
    for z in range(h):
        out.append(Brick("2x2", 0, 0, z))
        out.append(Brick("2x2", 2 + gap, 0, z))
    out.append(Brick("1x8", 0, 0, h, ori=1))
    out.append(Brick("1x8", 0, 1, h, ori=1))
    out.append(Brick("2x4", int(rng.integers(0, 5)), 0, h + 1, ori=1))
    if rng.random() < 0.4:
        out.append(Brick("load2x2", int(rng.integers(0, 7)), 0, h + 2))
    out.append(Brick("1x6", int(rng.integers(0, 3)), 0, h + 2 + (out[-1].type == "load2x2"), ori=1))
    return out


def overhang_pair(rng) -> list[Brick]:
    """Bricks side by side and stacked with overhangs on both sides (side contacts, 1xN and 2xN)."""
    out = [Brick("2x4", 4, 0, 0, ori=1), Brick("2x4", 8, 0, 0, ori=1)]
    z = 1
    for _ in range(int(rng.integers(2, 5))):
        t = str(rng.choice(["1x6", "1x8", "2x6", "2x4"]))
        x = int(rng.integers(0, 8))
        out.append(Brick(t, x, int(rng.integers(0, 2)) if t.startswith("1") else 0, z, ori=1))
        z += 1
    return out


GENERATORS = (wall, tower, cantilever, bridge, overhang_pair)


def build_order(bricks: list[Brick], rng) -> list[Brick]:
    """Half the time a fully random order, else a random order that prefers supported bricks."""
    if rng.random() < 0.4:
        return [bricks[i] for i in rng.permutation(len(bricks))]
    left = list(range(len(bricks)))
    cells: set[tuple[int, int, int]] = set()
    order = []
    while left:
        supported = [
            i
            for i in left
            if bricks[i].z == 0 or any((int(x), int(y), int(z) - 1) in cells for x, y, z in bricks[i].cells())
        ]
        pool = supported if supported and rng.random() < 0.9 else left
        i = pool[int(rng.integers(len(pool)))]
        left.remove(i)
        order.append(bricks[i])
        cells.update((int(x), int(y), int(z)) for x, y, z in bricks[i].cells())
    return order


TWO_BEAMS = [
    Brick("2x2", 6, 0, 0),
    Brick("2x2", 0, 0, 0),
    Brick("1x6", 2, 0, 6, ori=1),
    Brick("2x2", 6, 0, 1),
    Brick("2x2", 0, 0, 2),
    Brick("1x8", 0, 0, 3, ori=1),
    Brick("2x2", 6, 0, 2),
    Brick("2x4", 2, 0, 4, ori=1),
    Brick("load2x2", 2, 0, 5),
    Brick("1x8", 0, 1, 3, ori=1),
]
"""Found by the slow property test: two 1x8 beams side by side share a 200 g load. The
objective weighs the sum of the beams' largest pulls, so one beam taking it all (over the
limit) and both sharing it (under) are both optimal; the second stage settles it."""
