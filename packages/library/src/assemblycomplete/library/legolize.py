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
the majority feature of its cells. The result is deterministic for a given seed. One layer's
tiling is :mod:`.tiling`; this module stacks the layers and measures the result
(:func:`seam_stats`, :func:`grounded`).
"""

from __future__ import annotations

import numpy as np
from assemblycomplete.geometry.assembly import Assembly, Brick

from .shape import Shape
from .tiling import Forest, Layer, Tiling, best_tiling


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
    below: Layer | None = None
    forest = Forest()
    for z in range(nz):
        layer_ids = np.full((nx, ny), -1, dtype=np.int64)
        rects: dict[int, tuple[int, int, int, int]] = {}
        part_layer = shape.part[:, :, z]
        feat_layer = shape.feature[:, :, z]
        placed: list[Tiling] = []
        for pid in np.unique(part_layer[part_layer > 0]):
            region = part_layer == pid
            rng = np.random.default_rng([seed, z, int(pid)])
            tiling = best_tiling(region, below, forest, placed, rng, trials)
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
        below = Layer.of(layer_ids, rects, forest)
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
