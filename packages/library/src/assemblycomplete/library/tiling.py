"""One layer's tiling for :func:`.legolize.legolize`: the brick score, the greedy, the scan orders.

:func:`best_tiling` tiles one part's cells of one layer with catalogue bricks: the hard cells
first (no grounded brick below, one within reach), then a greedy in a scan order, each brick the
best-scoring one (:func:`_score`); of all 8 scan orders and the seeded randomised ones it keeps
the tiling of the lowest cost. :class:`Layer` is what the layer below offers, :class:`Forest`
the union-find over the bricks placed so far (which groups reach the baseplate). The weights
and costs are in docs/library.md ("Legolization").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from assemblycomplete.geometry.bricks import CATALOGUE

# (type name, ori, extent along x, extent along y), largest first
_CANDIDATES: list[tuple[str, int, int, int]] = sorted(
    (
        (bt.name, ori, *bt.footprint(ori))
        for bt in CATALOGUE
        for ori in ((0,) if bt.square else (0, 1))
    ),
    key=lambda c: (-(c[2] * c[3]), c[0], c[1]),
)

W_AREA = 1.0
W_BRIDGE = 1.2
W_STRAIGHT = 0.8
W_IDENTICAL = 6.0
W_SUPPORTED = 3.0
W_GROUNDED = 14.0
W_RESCUE = 8.0
NOISE = 0.6

C_BRICK = 3.0
C_BRIDGE = 1.0
C_STRAIGHT = 0.6
C_IDENTICAL = 4.0
C_FLOATING = 12.0
EXTRA_TRIALS = 16
EXTRA_MAX_CELLS = 160


class Forest:
    """Union-find over the bricks placed so far, tracking which groups reach the baseplate."""

    def __init__(self) -> None:
        self.parent: list[int] = []
        self.size: dict[int, int] = {}
        self.ground: dict[int, bool] = {}
        self.floating = 0  # bricks in groups without a path to the baseplate

    def find(self, i: int) -> int:
        p = self.parent
        while p[i] != i:
            p[i] = p[p[i]]
            i = p[i]
        return i

    def add(self, grounded: bool) -> int:
        i = len(self.parent)
        self.parent.append(i)
        self.size[i] = 1
        self.ground[i] = grounded
        if not grounded:
            self.floating += 1
        return i

    def union(self, a: int, b: int) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return
        ga, gb = self.ground[ra], self.ground[rb]
        if ga != gb:
            self.floating -= self.size[rb] if ga else self.size[ra]
        if self.size[ra] < self.size[rb]:
            ra, rb = rb, ra
        self.parent[rb] = ra
        self.size[ra] += self.size.pop(rb)
        self.ground[ra] = ga or gb
        del self.ground[rb]


@dataclass
class Layer:
    """What the layer below offers: brick ids, the seams between them, grounded bricks."""

    ids: np.ndarray  # (X, Y) int, -1 empty
    rects: dict[int, tuple[int, int, int, int]]  # brick id -> (x0, y0, sx, sy)
    seam_x: np.ndarray  # (X-1, Y) bool: cells (i, j), (i+1, j) in different bricks
    seam_y: np.ndarray  # (X, Y-1) bool
    sat_x: np.ndarray  # summed-area tables of the seams (padded by one)
    sat_y: np.ndarray
    grounded: np.ndarray  # (X, Y) bool: the brick below this cell reaches the baseplate
    roots: np.ndarray  # (X, Y) int: union-find root of the brick below, -1 empty

    @classmethod
    def of(cls, ids: np.ndarray, rects: dict[int, tuple[int, int, int, int]], forest: Forest) -> "Layer":
        seam_x = (ids[1:, :] != ids[:-1, :]) & (ids[1:, :] >= 0) & (ids[:-1, :] >= 0)
        seam_y = (ids[:, 1:] != ids[:, :-1]) & (ids[:, 1:] >= 0) & (ids[:, :-1] >= 0)
        roots = np.full(ids.shape, -1, dtype=np.int64)
        grounded = np.zeros(ids.shape, dtype=bool)
        for i, (x0, y0, sx, sy) in rects.items():
            r = forest.find(i)
            roots[x0 : x0 + sx, y0 : y0 + sy] = r
            grounded[x0 : x0 + sx, y0 : y0 + sy] = forest.ground[r]
        return cls(ids, rects, seam_x, seam_y, _sat(seam_x), _sat(seam_y), grounded, roots)


def _sat(a: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0] + 1, a.shape[1] + 1), dtype=np.int32)
    out[1:, 1:] = a.astype(np.int32).cumsum(0).cumsum(1)
    return out


def _rect_sum(sat: np.ndarray, x0: int, x1: int, y0: int, y1: int) -> int:
    if x1 <= x0 or y1 <= y0:
        return 0
    return int(sat[x1, y1] - sat[x0, y1] - sat[x1, y0] + sat[x0, y0])


def _scan_orders() -> list[tuple[int, int, int]]:
    """(major axis, x direction, y direction) for the eight scan orders."""
    return [(major, dx, dy) for major in (0, 1) for dx in (1, -1) for dy in (1, -1)]


Tiling = list[tuple[str, int, int, int, int, int]]


class _Pre:
    """Summed tables for scoring bricks over one region on one layer below (exact integer
    counts in O(1) per brick)."""

    def __init__(self, region: np.ndarray, below: Layer) -> None:
        nx, ny = region.shape
        self.region, self.below, self.shape = region, below, (nx, ny)
        # straight joints: a seam below right at the brick's edge, with the region beyond
        right = np.zeros((nx + 1, ny), dtype=np.int32)
        right[1:nx] = below.seam_x & region[1:, :]  # edge at x1 (cells x1-1 | x1)
        left = np.zeros((nx + 1, ny), dtype=np.int32)
        left[1:nx] = below.seam_x & region[:-1, :]  # edge at x0 (cells x0-1 | x0)
        top = np.zeros((nx, ny + 1), dtype=np.int32)
        top[:, 1:ny] = below.seam_y & region[:, 1:]
        bottom = np.zeros((nx, ny + 1), dtype=np.int32)
        bottom[:, 1:ny] = below.seam_y & region[:, :-1]
        self.c_right = np.pad(right.cumsum(1), ((0, 0), (1, 0)))
        self.c_left = np.pad(left.cumsum(1), ((0, 0), (1, 0)))
        self.c_top = np.pad(top.cumsum(0), ((1, 0), (0, 0)))
        self.c_bottom = np.pad(bottom.cumsum(0), ((1, 0), (0, 0)))
        filled = below.ids >= 0
        self.sat_filled = _sat(filled)
        self.sat_ground = _sat(below.grounded)
        self.sat_loose = _sat(filled & ~below.grounded)


def _score(x0: int, y0: int, fx: int, fy: int, pre: _Pre | None) -> tuple[float, tuple[int, int, int], bool]:
    """Score of a brick at ``(x0, y0)`` with extent ``(fx, fy)``; its (bridged, straight,
    identical) counts; and whether it rests on a grounded brick."""
    if pre is None:
        return W_AREA * fx * fy + W_SUPPORTED + W_GROUNDED, (0, 0, 0), True
    below = pre.below
    x1, y1 = x0 + fx, y0 + fy
    bridged = _rect_sum(below.sat_x, x0, x1 - 1, y0, y1) + _rect_sum(below.sat_y, x0, x1, y0, y1 - 1)
    straight = int(
        pre.c_right[x1, y1] - pre.c_right[x1, y0]
        + pre.c_left[x0, y1] - pre.c_left[x0, y0]
        + pre.c_top[x1, y1] - pre.c_top[x0, y1]
        + pre.c_bottom[x1, y0] - pre.c_bottom[x0, y0]
    )
    identical = 0
    first = int(below.ids[x0, y0])
    if first >= 0 and below.rects.get(first) == (x0, y0, fx, fy):
        identical = 1
    support = 0.0
    on_ground = False
    if _rect_sum(pre.sat_filled, x0, x1, y0, y1):
        support = W_SUPPORTED
        if _rect_sum(pre.sat_ground, x0, x1, y0, y1):
            on_ground = True
            support += W_GROUNDED
            if _rect_sum(pre.sat_loose, x0, x1, y0, y1):
                roots = below.roots[x0:x1, y0:y1]
                loose = np.unique(roots[(roots >= 0) & ~below.grounded[x0:x1, y0:y1]])
                support += W_RESCUE * len(loose)
    score = W_AREA * fx * fy + W_BRIDGE * bridged - W_STRAIGHT * straight - W_IDENTICAL * identical + support
    return score, (bridged, straight, identical), on_ground


def _reach(region: np.ndarray, grounded: np.ndarray, limit: int = 7) -> np.ndarray:
    """Per cell of ``region``: cells to walk along its row or column (inside the region)
    to a cell over a grounded brick; 0 on such cells, ``limit + 1`` beyond ``limit``."""
    nx, ny = region.shape
    far = limit + 1
    dist = np.where(region & grounded, 0, far).astype(np.int64)
    for _ in range(2):
        for axis in (0, 1):
            d = dist if axis == 0 else dist.T
            r = region if axis == 0 else region.T
            for i in range(1, d.shape[0]):
                step = np.where(r[i] & r[i - 1], d[i - 1] + 1, far)
                d[i] = np.minimum(d[i], step)
            for i in range(d.shape[0] - 2, -1, -1):
                step = np.where(r[i] & r[i + 1], d[i + 1] + 1, far)
                d[i] = np.minimum(d[i], step)
    return np.minimum(dist, far)


def _can_hold(cx: int, cy: int, free: np.ndarray, pre: _Pre) -> bool:
    """True if some brick fitting ``free`` covers ``(cx, cy)`` and rests on a grounded brick."""
    nx, ny = free.shape
    for _, _, fx, fy in _CANDIDATES:
        for x0 in range(max(0, cx - fx + 1), min(cx, nx - fx) + 1):
            for y0 in range(max(0, cy - fy + 1), min(cy, ny - fy) + 1):
                if _rect_sum(pre.sat_ground, x0, x0 + fx, y0, y0 + fy) and free[x0 : x0 + fx, y0 : y0 + fy].all():
                    return True
    return False


def _leaves_holdable(brick, free: np.ndarray, is_hard: np.ndarray, pre: _Pre) -> bool:
    """Lookahead: placing ``brick`` leaves every free hard cell next to it holdable."""
    _, _, x0, y0, fx, fy = brick
    nx, ny = free.shape
    trial = free.copy()
    trial[x0 : x0 + fx, y0 : y0 + fy] = False
    a0, a1, b0, b1 = max(0, x0 - 1), min(nx, x0 + fx + 1), max(0, y0 - 1), min(ny, y0 + fy + 1)
    for cx, cy in np.argwhere(is_hard[a0:a1, b0:b1] & trial[a0:a1, b0:b1]):
        if not _can_hold(int(cx) + a0, int(cy) + b0, trial, pre):
            return False
    return True


class _Tiler:
    """A tiling in progress: the cells still free, the bricks placed, their cost so far."""

    def __init__(self, region: np.ndarray) -> None:
        self.free = region.copy()
        self.out: Tiling = []
        self.cost = 0.0

    def place(self, best, terms) -> None:
        _, _, x0, y0, fx, fy = best
        self.free[x0 : x0 + fx, y0 : y0 + fy] = False
        self.out.append(best)
        bridged, straight, identical = terms
        self.cost += C_BRICK - C_BRIDGE * bridged + C_STRAIGHT * straight + C_IDENTICAL * identical


def _hard_options(cx: int, cy: int, free: np.ndarray, pre: _Pre, rng: np.random.Generator | None, noise: float):
    """Every brick fitting ``free`` that covers ``(cx, cy)`` and rests on a grounded brick:
    ``(score, brick, terms)``, best first."""
    nx, ny = free.shape
    options = []
    for name, ori, fx, fy in _CANDIDATES:
        for x0 in range(max(0, cx - fx + 1), min(cx, nx - fx) + 1):
            for y0 in range(max(0, cy - fy + 1), min(cy, ny - fy) + 1):
                if not free[x0 : x0 + fx, y0 : y0 + fy].all():
                    continue
                score, terms, on_ground = _score(x0, y0, fx, fy, pre)
                if not on_ground:
                    continue
                if rng is not None:
                    score += noise * rng.random()
                options.append((score, (name, ori, x0, y0, fx, fy), terms))
    options.sort(key=lambda o: -o[0])
    return options


def _cover_hard(tiler: _Tiler, region: np.ndarray, pre: _Pre, rng: np.random.Generator | None, noise: float,
                reach: np.ndarray) -> None:
    """The cells that are hard to hold (no grounded brick below, but one within reach of a
    brick), farthest first, each by the best brick that covers it and rests on a grounded brick
    (the first, in score order, that leaves the hard cells next to it holdable)."""
    hard = np.argwhere(region & (reach > 0) & (reach <= 7))
    if not len(hard):
        return
    d = reach[hard[:, 0], hard[:, 1]]
    tie = rng.random(len(hard)) if rng is not None else np.zeros(len(hard))
    is_hard = np.zeros_like(region)
    is_hard[hard[:, 0], hard[:, 1]] = True
    for cx, cy in hard[np.lexsort((tie, -d))]:
        if not tiler.free[cx, cy]:
            continue
        options = _hard_options(cx, cy, tiler.free, pre, rng, noise)
        if not options:
            continue
        chosen = options[0]
        for opt in options:
            if _leaves_holdable(opt[1], tiler.free, is_hard, pre):
                chosen = opt
                break
        tiler.place(chosen[1], chosen[2])


def _fill_in_order(tiler: _Tiler, order: tuple[int, int, int], pre: _Pre | None, rng: np.random.Generator | None,
                   noise: float) -> None:
    """The free cells in scan order ``order``, each by the best brick with a corner on it."""
    free = tiler.free
    nx, ny = free.shape
    major, dx, dy = order
    cells = np.argwhere(free)
    kx = cells[:, 0] * dx
    ky = cells[:, 1] * dy
    idx = np.lexsort((ky, kx)) if major == 0 else np.lexsort((kx, ky))
    for cx, cy in cells[idx]:
        if not free[cx, cy]:
            continue
        best, best_score, best_terms = None, -np.inf, (0, 0, 0)
        for name, ori, fx, fy in _CANDIDATES:
            x0 = cx if dx > 0 else cx - fx + 1
            y0 = cy if dy > 0 else cy - fy + 1
            if x0 < 0 or y0 < 0 or x0 + fx > nx or y0 + fy > ny:
                continue
            if not free[x0 : x0 + fx, y0 : y0 + fy].all():
                continue
            score, terms, _ = _score(x0, y0, fx, fy, pre)
            if rng is not None:
                score += noise * rng.random()
            if score > best_score:
                best, best_score, best_terms = (name, ori, x0, y0, fx, fy), score, terms
        assert best is not None  # a 1x1 always fits a free cell
        tiler.place(best, best_terms)


def _tile(
    region: np.ndarray,
    below: Layer | None,
    order: tuple[int, int, int],
    rng: np.random.Generator | None,
    noise: float = NOISE,
    reach: np.ndarray | None = None,
) -> tuple[Tiling, float]:
    """One greedy tiling of ``region``; returns ``[(type, ori, x0, y0, sx, sy)]`` and its cost
    (without the floating-brick term, which :func:`_floating_after` adds).

    First the cells that are hard to hold (no grounded brick below, but one within
    reach of a brick) are covered, farthest first, each by the best brick that covers it
    and rests on a grounded brick (:func:`_cover_hard`); then the rest is tiled in scan order
    ``order``, each free cell by the best brick with a corner on it (:func:`_fill_in_order`).
    """
    tiler = _Tiler(region)
    pre = _Pre(region, below) if below is not None else None
    if below is not None:
        if reach is None:
            reach = _reach(region, below.grounded)
        _cover_hard(tiler, region, pre, rng, noise, reach)
    _fill_in_order(tiler, order, pre, rng, noise)
    return tiler.out, tiler.cost


def _floating_after(tiling: Tiling, below: Layer | None, forest: Forest, placed: list[Tiling]) -> int:
    """How many bricks (old and new) lack a path to the baseplate once ``tiling`` is added
    to the layer (``placed``: tilings of other parts already added to this layer)."""
    new = [t for p in placed for t in p] + list(tiling)
    if below is None:
        return forest.floating
    # local union-find over the roots below and the new bricks
    parent: dict = {}

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for k, (_, _, x0, y0, fx, fy) in enumerate(new):
        parent[("n", k)] = ("n", k)
        roots = below.roots[x0 : x0 + fx, y0 : y0 + fy]
        for r in np.unique(roots[roots >= 0]):
            key = ("r", int(r))
            parent.setdefault(key, key)
            ra, rb = find(("n", k)), find(key)
            if ra != rb:
                parent[ra] = rb
    groups: dict = {}
    for key in parent:
        groups.setdefault(find(key), []).append(key)
    floating = forest.floating
    for members in groups.values():
        roots = [int(m[1]) for m in members if m[0] == "r"]
        grounded = any(forest.ground[r] for r in roots)
        if grounded:
            floating -= sum(forest.size[r] for r in roots if not forest.ground[r])
        else:
            floating += sum(1 for m in members if m[0] == "n")
    return floating


def best_tiling(
    region: np.ndarray,
    below: Layer | None,
    forest: Forest,
    placed: list[Tiling],
    rng: np.random.Generator,
    trials: int,
) -> Tiling:
    """The tiling of ``region`` (one part's cells of one layer) of the lowest cost over the 8
    scan orders and the seeded randomised ones (more while a small region leaves a brick
    floating); ``placed``: the tilings of this layer's other parts so far."""
    best = None
    best_cost = np.inf
    t = 0
    reach = _reach(region, below.grounded) if below is not None else None
    while True:
        order = _scan_orders()[t % 8]
        noise = 0.0 if t < 8 else NOISE * (1 + 2 * ((t - 8) // 8))
        tiling, cost = _tile(region, below, order, rng if t >= 8 else None, noise, reach)
        cost += C_FLOATING * _floating_after(tiling, below, forest, placed)
        if cost < best_cost - 1e-9:
            best, best_cost = tiling, cost
        t += 1
        if t >= trials:
            floating = _floating_after(best, below, forest, placed) > forest.floating if below is not None else False
            if not floating or t >= trials + EXTRA_TRIALS or region.sum() > EXTRA_MAX_CELLS:
                break
    assert best is not None
    return best
