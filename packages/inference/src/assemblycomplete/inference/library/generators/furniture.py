"""Furniture: chair, stool, bench, table, bed, sofa, bookshelf.

Axes: ``x`` is the width (left to right), ``y`` the depth (front ``y = 0`` to back), ``z``
up. All sizes are in cells (studs across, brick heights up) before ``scale``.
"""

from __future__ import annotations

from ..shape import Shape
from .common import check_positive, sc, slab, spaced


def _corner_legs(shape: Shape, w: int, d: int, leg: int, z: tuple[int, int], part: str = "legs") -> None:
    for fx, xs in (("left", (0, leg)), ("right", (w - leg, w))):
        for fy, ys in (("front", (0, leg)), ("back", (d - leg, d))):
            shape.box(part, xs, ys, z, feature=f"leg_{fy}_{fx}")


def chair(
    scale: float = 1.0,
    *,
    width: int = 8,
    depth: int = 8,
    leg_height: int = 6,
    seat_thickness: int = 2,
    back_height: int = 7,
    leg: int = 2,
    back_thickness: int = 1,
    posts: bool = True,
) -> Shape:
    """Four legs, a seat and a backrest along the back edge. With ``posts`` the back
    legs rise above the seat as two posts framing the backrest panel (removing the
    backrest then leaves the posts standing, as in the paper's incomplete chair)."""
    w, d, lh = sc(width, scale, 3), sc(depth, scale, 3), sc(leg_height, scale)
    st, bh = sc(seat_thickness, scale), sc(back_height, scale)
    lg, bt = min(sc(leg, scale), w // 2 - 0), sc(back_thickness, scale)
    check_positive(width=w, depth=d, leg=lg)
    st = slab(st, w, d, lg)
    shape = Shape((w, d, lh + st + bh))
    _corner_legs(shape, w, d, lg, (0, lh))
    shape.box("seat", (0, w), (0, d), (lh, lh + st))
    zb = (lh + st, lh + st + bh)
    if posts and w >= 2 * lg + 2:
        shape.box("backrest", (lg, w - lg), (d - bt, d), zb)
        shape.box("posts", (0, lg), (d - bt, d), zb, feature="post_left")
        shape.box("posts", (w - lg, w), (d - bt, d), zb, feature="post_right")
    else:
        shape.box("backrest", (0, w), (d - bt, d), zb)
    return shape


def stool(
    scale: float = 1.0,
    *,
    width: int = 6,
    depth: int = 6,
    height: int = 8,
    leg: int = 1,
    seat_thickness: int = 1,
    rung_height: int = 3,
) -> Shape:
    """Four legs, the front pair and the back pair joined by a rung, under a seat."""
    w, d, h = sc(width, scale, 3), sc(depth, scale, 3), sc(height, scale, 4)
    lg, st, rh = sc(leg, scale), sc(seat_thickness, scale), sc(rung_height, scale)
    st = slab(st, w, d, lg)
    rh = min(rh, h - st - 2)
    shape = Shape((w, d, h))
    _corner_legs(shape, w, d, lg, (0, h - st))
    ring = (rh, rh + 1)
    shape.box("rungs", (0, w), (0, lg), ring, feature="rung_front")
    shape.box("rungs", (0, w), (d - lg, d), ring, feature="rung_back")
    shape.box("seat", (0, w), (0, d), (h - st, h))
    return shape


def bench(
    scale: float = 1.0,
    *,
    length: int = 24,
    depth: int = 6,
    leg_height: int = 4,
    seat_thickness: int = 2,
    back_height: int = 6,
    leg: int = 2,
    rail_height: int = 2,
    legs_per_side: int = 3,
) -> Shape:
    """A long seat on rows of legs, with a backrest of posts carrying top rails."""
    w, d, lh = sc(length, scale, 6), sc(depth, scale, 3), sc(leg_height, scale)
    st, bh, lg = sc(seat_thickness, scale), sc(back_height, scale, 2), sc(leg, scale)
    rh = min(sc(rail_height, scale), bh - 1)
    n = max(2, min(legs_per_side, w // (2 * lg + 1)))
    st = slab(st, min(w, 2 * lg + 6), d, lg)
    top = lh + st
    shape = Shape((w, d, top + bh))
    xs = spaced(0, w, n, lg)
    for i, x0 in enumerate(xs):
        shape.box("legs", (x0, x0 + lg), (0, lg), (0, lh), feature=f"leg_front_{i + 1}")
        shape.box("legs", (x0, x0 + lg), (d - lg, d), (0, lh), feature=f"leg_back_{i + 1}")
    shape.box("seat", (0, w), (0, d), (lh, top))
    for x0 in xs:
        shape.box("backrest", (x0, x0 + lg), (d - 1, d), (top, top + bh - rh))
    shape.box("backrest", (0, w), (d - 1, d), (top + bh - rh, top + bh))
    return shape


def table(
    scale: float = 1.0,
    *,
    width: int = 12,
    depth: int = 8,
    height: int = 8,
    top_thickness: int = 2,
    leg: int = 2,
) -> Shape:
    """Four corner legs under a tabletop."""
    w, d, h = sc(width, scale, 3), sc(depth, scale, 3), sc(height, scale, 2)
    tt, lg = sc(top_thickness, scale), sc(leg, scale)
    tt = slab(tt, w, d, lg)
    shape = Shape((w, d, h))
    _corner_legs(shape, w, d, lg, (0, h - tt))
    shape.box("tabletop", (0, w), (0, d), (h - tt, h))
    return shape


def bed(
    scale: float = 1.0,
    *,
    width: int = 8,
    length: int = 14,
    leg_height: int = 2,
    mattress: int = 1,
    headboard: int = 5,
    footboard: int = 2,
    leg: int = 2,
) -> Shape:
    """Legs, a frame, a mattress with a pillow, a tall headboard and a low footboard."""
    w, ln, lh = sc(width, scale, 4), sc(length, scale, 6), sc(leg_height, scale)
    mt, hb, fb, lg = sc(mattress, scale), sc(headboard, scale, 2), sc(footboard, scale), sc(leg, scale)
    frame = (lh, lh + 1)
    top = lh + 1 + mt
    shape = Shape((w, ln, lh + 1 + max(hb, mt + 1, fb)))
    _corner_legs(shape, w, ln, lg, (0, lh))
    shape.box("frame", (0, w), (0, ln), frame)
    shape.box("mattress", (0, w), (1, ln - 1), (frame[1], top))
    pw = max(1, w - 2 * max(1, w // 6))
    px = (w - pw) // 2
    shape.box("pillow", (px, px + pw), (ln - 1 - max(2, ln // 6), ln - 1), (top, top + 1))
    shape.box("headboard", (0, w), (ln - 1, ln), (frame[1], frame[1] + hb))
    shape.box("footboard", (0, w), (0, 1), (frame[1], frame[1] + fb))
    return shape


def sofa(
    scale: float = 1.0,
    *,
    width: int = 14,
    depth: int = 7,
    leg_height: int = 1,
    base: int = 2,
    arm_height: int = 3,
    back_height: int = 5,
    arm: int = 2,
    back: int = 2,
) -> Shape:
    """Short legs, a base, a seat cushion between two armrests, and a backrest."""
    w, d, lh = sc(width, scale, 6), sc(depth, scale, 4), sc(leg_height, scale)
    bs, ah, bh = sc(base, scale), sc(arm_height, scale, 2), sc(back_height, scale, 3)
    ar, bk = sc(arm, scale), sc(back, scale)
    bh = max(bh, ah + 1)
    top = lh + bs
    shape = Shape((w, d, top + bh))
    _corner_legs(shape, w, d, min(2, ar), (0, lh))
    shape.box("base", (0, w), (0, d), (lh, top))
    shape.box("seat", (ar, w - ar), (0, d - bk), (top, top + 1))
    shape.box("armrests", (0, ar), (0, d), (top, top + ah), feature="armrest_left")
    shape.box("armrests", (w - ar, w), (0, d), (top, top + ah), feature="armrest_right")
    shape.box("backrest", (0, w), (d - bk, d), (top, top + bh))
    return shape


def bookshelf(
    scale: float = 1.0,
    *,
    width: int = 8,
    depth: int = 3,
    height: int = 14,
    shelves: int = 4,
) -> Shape:
    """Shelf boards (the bottom one the base, the top one the top) joined by two sides and a back."""
    w, d, h = sc(width, scale, 4), sc(depth, scale, 2), sc(height, scale, 5)
    n = max(2, min(shelves, (h + 2) // 3))
    zs = spaced(0, h, n, 1)
    shape = Shape((w, d, h))
    for i, z0 in enumerate(zs):
        name = "shelf_bottom" if i == 0 else "shelf_top" if i == n - 1 else f"shelf_{i}"
        shape.box("shelves", (0, w), (0, d), (z0, z0 + 1), feature=name)
    for a, b in zip(zs[:-1], zs[1:]):
        shape.box("sides", (0, 1), (0, d), (a + 1, b), feature="side_left")
        shape.box("sides", (w - 1, w), (0, d), (a + 1, b), feature="side_right")
        shape.box("back", (1, w - 1), (d - 1, d), (a + 1, b))
    return shape
