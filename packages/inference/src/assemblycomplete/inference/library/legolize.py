"""Legolization: a labelled voxel shape to bricks of the 8-brick catalogue.

Layer by layer (``z`` up), each part's cells of the layer are tiled with catalogue
bricks by a greedy that starts at the first free cell of a scan order and places the
best-scoring brick covering it. The score prefers

* large bricks (fewer bricks, fewer joints),
* bricks that **bridge** seams of the layer below (two cells below that belong to two
  different bricks, both covered by this one brick): the running bond of a wall,
* and it penalises *straight joints* (a seam right above a seam below), bricks that
  repeat the footprint of the brick directly below (stacked columns), and bricks that
  rest on nothing (they must be held from above).

Every layer is tiled with several scan orders (both axes as the major axis, both
directions on each axis: this alternates orientation and offset from layer to layer)
and with seeded random tie-breaking; the tiling with the lowest cost is kept. A brick
never covers two parts, so each brick carries exactly one part label; its feature is
the majority feature of its cells. The result is deterministic for a given seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.bricks import CATALOGUE

from .shape import Shape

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


class _Forest:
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
class _Layer:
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
    def of(cls, ids: np.ndarray, rects: dict[int, tuple[int, int, int, int]], forest: _Forest) -> "_Layer":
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

    def __init__(self, region: np.ndarray, below: _Layer) -> None:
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


def _tile(
    region: np.ndarray,
    below: _Layer | None,
    order: tuple[int, int, int],
    rng: np.random.Generator | None,
    noise: float = NOISE,
    reach: np.ndarray | None = None,
) -> tuple[Tiling, float]:
    """One greedy tiling of ``region``; returns ``[(type, ori, x0, y0, sx, sy)]`` and its cost
    (without the floating-brick term, which :func:`_floating_after` adds).

    First the cells that are hard to hold (no grounded brick below, but one within
    reach of a brick) are covered, farthest first, each by the best brick that covers it
    and rests on a grounded brick; then the rest is tiled in scan order ``order``, each
    free cell by the best brick with a corner on it.
    """
    nx, ny = region.shape
    free = region.copy()
    out: Tiling = []
    cost = 0.0
    pre = _Pre(region, below) if below is not None else None

    def place(best, terms) -> None:
        nonlocal cost
        name, ori, x0, y0, fx, fy = best
        free[x0 : x0 + fx, y0 : y0 + fy] = False
        out.append(best)
        bridged, straight, identical = terms
        cost += C_BRICK - C_BRIDGE * bridged + C_STRAIGHT * straight + C_IDENTICAL * identical

    if below is not None:
        if reach is None:
            reach = _reach(region, below.grounded)
        hard = np.argwhere(region & (reach > 0) & (reach <= 7))
        if len(hard):
            d = reach[hard[:, 0], hard[:, 1]]
            tie = rng.random(len(hard)) if rng is not None else np.zeros(len(hard))
            is_hard = np.zeros_like(region)
            is_hard[hard[:, 0], hard[:, 1]] = True
            for cx, cy in hard[np.lexsort((tie, -d))]:
                if not free[cx, cy]:
                    continue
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
                if not options:
                    continue
                options.sort(key=lambda o: -o[0])
                chosen = options[0]
                for opt in options:
                    if _leaves_holdable(opt[1], free, is_hard, pre):
                        chosen = opt
                        break
                place(chosen[1], chosen[2])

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
        place(best, best_terms)
    return out, cost


def _floating_after(tiling: Tiling, below: _Layer | None, forest: _Forest, placed: list[Tiling]) -> int:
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


def _best_tiling(
    region: np.ndarray,
    below: _Layer | None,
    forest: _Forest,
    placed: list[Tiling],
    rng: np.random.Generator,
    trials: int,
) -> Tiling:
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


def legolize(
    shape: Shape,
    *,
    seed: int = 0,
    trials: int = 16,
    offset: tuple[int, int, int] = (0, 0, 0),
    grid_size: tuple[int, int, int] = (48, 48, 48),
    name: str | None = None,
    category: str | None = None,
) -> Assembly:
    """Bricks for ``shape``, placed at ``offset`` on a grid of ``grid_size``.

    Every brick gets its part label (``Brick.part``); ``metadata["features"]`` maps each
    feature to the build-order indices of its bricks and ``metadata["legolize"]`` holds
    the seam statistics of :func:`seam_stats` and the number of ``floating`` bricks (no
    stud path to the baseplate; 0 for every library object).
    """
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    nx, ny, nz = shape.size
    ox, oy, oz = offset
    bricks: list[Brick] = []
    features: dict[str, list[int]] = {}
    below: _Layer | None = None
    forest = _Forest()
    for z in range(nz):
        layer_ids = np.full((nx, ny), -1, dtype=np.int64)
        rects: dict[int, tuple[int, int, int, int]] = {}
        part_layer = shape.part[:, :, z]
        feat_layer = shape.feature[:, :, z]
        placed: list[Tiling] = []
        for pid in np.unique(part_layer[part_layer > 0]):
            region = part_layer == pid
            rng = np.random.default_rng([seed, z, int(pid)])
            tiling = _best_tiling(region, below, forest, placed, rng, trials)
            placed.append(tiling)
            for tname, ori, x0, y0, fx, fy in tiling:
                feats = feat_layer[x0 : x0 + fx, y0 : y0 + fy].ravel()
                fid = int(np.bincount(feats).argmax())
                i = len(bricks)
                bricks.append(
                    Brick(tname, x0 + ox, y0 + oy, z + oz, ori, part=shape.part_names[int(pid) - 1])
                )
                features.setdefault(shape.feature_names[fid - 1], []).append(i)
                layer_ids[x0 : x0 + fx, y0 : y0 + fy] = i
                rects[i] = (x0, y0, fx, fy)
        # connect the new layer to the forest (forest ids are brick indices)
        for _ in rects:
            forest.add(grounded=(z == 0))
        if below is not None:
            for i, (x0, y0, fx, fy) in rects.items():
                under = below.ids[x0 : x0 + fx, y0 : y0 + fy]
                for j in np.unique(under[under >= 0]):
                    forest.union(i, int(j))
        below = _Layer.of(layer_ids, rects, forest)
    asm = Assembly(grid_size, bricks, name=name, category=category)
    asm.metadata["features"] = {k: features[k] for k in sorted(features)}
    stats = seam_stats(asm)
    stats["floating"] = int(forest.floating)
    asm.metadata["legolize"] = stats
    return asm


def seam_stats(asm: Assembly) -> dict:
    """Joint statistics of an assembly.

    A *seam* is a pair of horizontally adjacent filled cells of one layer that belong to
    two different bricks. A seam is *bridgeable* when both of its cells are filled in the
    layer above, and *bridged* when one brick of the layer above covers both. Also counts
    bricks whose footprint repeats that of the brick directly below (``stacked``).
    """
    idx = asm.index
    lower, upper = idx[:, :, :-1], idx[:, :, 1:]
    bridgeable = bridged = seams = 0
    for axis in (0, 1):
        a = np.take(lower, range(0, idx.shape[axis] - 1), axis=axis)
        b = np.take(lower, range(1, idx.shape[axis]), axis=axis)
        ua = np.take(upper, range(0, idx.shape[axis] - 1), axis=axis)
        ub = np.take(upper, range(1, idx.shape[axis]), axis=axis)
        seam = (a != b) & (a >= 0) & (b >= 0)
        seams += int(seam.sum())
        # seams of the top layer too
        ta = np.take(idx[:, :, -1:], range(0, idx.shape[axis] - 1), axis=axis)
        tb = np.take(idx[:, :, -1:], range(1, idx.shape[axis]), axis=axis)
        seams += int(((ta != tb) & (ta >= 0) & (tb >= 0)).sum())
        can = seam & (ua >= 0) & (ub >= 0)
        bridgeable += int(can.sum())
        bridged += int((can & (ua == ub)).sum())
    stacked = 0
    for b in asm.bricks:
        if b.z == 0:
            continue
        sx, sy = b.footprint
        sub = idx[b.x : b.x + sx, b.y : b.y + sy, b.z - 1]
        j = int(sub.flat[0])
        if j >= 0 and (sub == j).all():
            other = asm.bricks[j]
            if (other.x, other.y) == (b.x, b.y) and other.footprint == (sx, sy):
                stacked += 1
    return {
        "bricks": len(asm),
        "seams": seams,
        "seams_bridgeable": bridgeable,
        "seams_bridged": bridged,
        "bridged_ratio": round(bridged / bridgeable, 4) if bridgeable else 1.0,
        "stacked": stacked,
    }


def grounded(asm: Assembly) -> np.ndarray:
    """Per brick, True if a chain of stud connections links it to the baseplate (z = 0)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(asm)
    if n == 0:
        return np.zeros(0, dtype=bool)
    idx = asm.index
    lo, hi = idx[:, :, :-1].ravel(), idx[:, :, 1:].ravel()
    keep = (lo >= 0) & (hi >= 0)
    pairs = np.unique(np.stack([lo[keep], hi[keep]], axis=1), axis=0) if keep.any() else np.zeros((0, 2), int)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, comp = connected_components(g, directed=False)
    on_ground = np.array([b.z == 0 for b in asm.bricks])
    good = np.zeros(comp.max() + 1, dtype=bool)
    good[np.unique(comp[on_ground])] = True
    return good[comp]
