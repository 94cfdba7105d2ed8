"""Buildings and structures: house, temple, tower, arch bridge.

Axes: ``x`` width, ``y`` depth (front ``y = 0``), ``z`` up; sizes in cells before ``scale``.
"""

from __future__ import annotations

from ..shape import Shape
from .common import sc, spaced


def _ring(shape: Shape, part: str, x: tuple[int, int], y: tuple[int, int], z: tuple[int, int], t: int = 1,
          feature: str | None = None) -> None:
    (x0, x1), (y0, y1) = x, y
    shape.box(part, (x0, x1), (y0, y0 + t), z, feature=feature)
    shape.box(part, (x0, x1), (y1 - t, y1), z, feature=feature)
    shape.box(part, (x0, x0 + t), (y0, y1), z, feature=feature)
    shape.box(part, (x1 - t, x1), (y0, y1), z, feature=feature)


def house(
    scale: float = 1.0,
    *,
    width: int = 12,
    depth: int = 10,
    wall_height: int = 6,
    door_width: int = 2,
    door_height: int = 4,
    window: int = 2,
    chimney: bool = True,
) -> Shape:
    """Walls with a door and windows, and a hollow stepped gable roof (eaves ring, then
    slopes two cells thick stepping in one cell a layer, ridge along y) with a chimney."""
    w, d, wh = sc(width, scale, 6), sc(depth, scale, 5), sc(wall_height, scale, 4)
    dw, dh = sc(door_width, scale), min(sc(door_height, scale), wh - 2)
    win = max(1, min(sc(window, scale), (d - 4) // 2))
    # roof: a ceiling with one cell of eaves all round, then layers stepping in by one
    rw = w + 2
    layers = (rw + 1) // 2
    shape = Shape((rw, d + 2, wh + layers))
    xw, yw = (1, w + 1), (1, d + 1)
    _ring(shape, "walls", xw, yw, (0, wh))
    mid = 1 + (w - dw) // 2
    shape.carve((mid, mid + dw), (1, 2), (0, dh))
    wz = (max(1, dh - 2), min(wh - 1, max(1, dh - 2) + win))
    # windows: front on both sides of the door, and on the side walls
    for wx in (2 + max(0, (mid - 2 - win) // 2), mid + dw + max(1, (w + 1 - mid - dw - win) // 2)):
        if wx >= 2 and wx + win <= w:
            if wx + win <= mid - 1 or wx >= mid + dw + 1:
                shape.carve((wx, wx + win), (1, 2), wz)
    for wy in spaced(3, d - 1, max(1, (d - 2) // (2 * win + 2)), win):
        shape.carve((1, 2), (wy, wy + win), wz)
        shape.carve((w, w + 1), (wy, wy + win), wz)
    ybox = (0, d + 2)
    # eaves: a ring over the wall top reaching one cell out
    _ring(shape, "roof", (0, rw), ybox, (wh, wh + 1), t=2)
    for k in range(1, layers):
        a, b = k, rw - k
        z = (wh + k, wh + k + 1)
        if b - a <= 4:
            shape.box("roof", (a, b), ybox, z)
        else:
            shape.box("roof", (a, a + 2), ybox, z)
            shape.box("roof", (b - 2, b), ybox, z)
            shape.box("roof", (a + 2, b - 2), (1, 2), z)
            shape.box("roof", (a + 2, b - 2), (d, d + 1), z)
    if chimney and layers >= 4:
        cx = rw - 4
        cy = d + 2 - 4
        top = min(wh + layers, wh + layers - 1)
        zc0 = wh + max(1, rw - 2 - cx)  # the roof layer whose slope reaches the chimney
        shape.box("chimney", (cx, cx + 2), (cy, cy + 2), (zc0, top))
    return shape


def temple(
    scale: float = 1.0,
    *,
    width: int = 12,
    depth: int = 8,
    steps: int = 2,
    column_height: int = 3,
    column: int = 1,
    columns_x: int = 4,
    columns_y: int = 3,
    roof: int = 2,
) -> Shape:
    """A stepped base (stylobate), a colonnade, an architrave and a stepped pediment roof
    with its ridge along x."""
    w, d, st = sc(width, scale, 6), sc(depth, scale, 4), sc(steps, scale)
    ch, col, rf = sc(column_height, scale, 2), sc(column, scale), sc(roof, scale)
    nx, ny = max(2, sc(columns_x, scale, 2)), max(2, sc(columns_y, scale, 2))
    h = st + ch + 1 + rf
    shape = Shape((w, d, h))
    for i in range(st):
        shape.box("base", (i, w - i), (i, d - i), (i, i + 1))
    ix, iy = (st - 1, w - st + 1), (st - 1, d - st + 1)
    zc = (st, st + ch)
    for x0 in spaced(*ix, nx, col):
        for y0 in (iy[0], iy[1] - col):
            shape.box("columns", (x0, x0 + col), (y0, y0 + col), zc)
    for y0 in spaced(*iy, ny, col)[1:-1]:
        for x0 in (ix[0], ix[1] - col):
            shape.box("columns", (x0, x0 + col), (y0, y0 + col), zc)
    za = st + ch
    shape.box("architrave", ix, iy, (za, za + 1))
    for k in range(rf):
        shape.box("roof", ix, (iy[0] + k, iy[1] - k), (za + 1 + k, za + 2 + k))
    return shape


def tower(
    scale: float = 1.0,
    *,
    width: int = 8,
    depth: int = 8,
    height: int = 14,
    door_width: int = 2,
    door_height: int = 4,
) -> Shape:
    """A hollow square tower: walls with a door and arrow slits, a floor at the top,
    a parapet overhanging by one cell and crenellations (merlons) on it."""
    w, d, h = sc(width, scale, 5), sc(depth, scale, 5), sc(height, scale, 6)
    dw, dh = sc(door_width, scale), min(sc(door_height, scale), h - 3)
    shape = Shape((w + 2, d + 2, h + 2))
    xw, yw = (1, w + 1), (1, d + 1)
    _ring(shape, "walls", xw, yw, (0, h - 1))
    mid = 1 + (w - dw) // 2
    shape.carve((mid, mid + dw), (1, 2), (0, dh))
    for z0 in range(dh + 2, h - 3, 4):
        shape.carve((w // 2, w // 2 + 1), (1, 2), (z0, z0 + 2))
        shape.carve((w // 2 + 1, w // 2 + 2), (d, d + 1), (z0, z0 + 2))
        shape.carve((1, 2), (d // 2 + 1, d // 2 + 2), (z0, z0 + 2))
        shape.carve((w, w + 1), (d // 2, d // 2 + 1), (z0, z0 + 2))
    if min(w, d) > 8:  # a wide top floor is a ring round a hatch, every brick reaching a wall
        _ring(shape, "floor", xw, yw, (h - 1, h), t=3)
    else:
        shape.box("floor", xw, yw, (h - 1, h))
    _ring(shape, "parapet", (0, w + 2), (0, d + 2), (h, h + 1), t=2)
    merlon = (h + 1, h + 2)
    for x0 in range(0, w + 2, 2):
        shape.box("battlements", (x0, x0 + 1), (0, 1), merlon)
        shape.box("battlements", (x0, x0 + 1), (d + 1, d + 2), merlon)
    for y0 in range(0, d + 2, 2):
        shape.box("battlements", (0, 1), (y0, y0 + 1), merlon)
        shape.box("battlements", (w + 1, w + 2), (y0, y0 + 1), merlon)
    return shape


def bridge(
    scale: float = 1.0,
    *,
    length: int = 22,
    width: int = 4,
    pier: int = 3,
    spring: int = 2,
    deck: int = 2,
    gap: int = 4,
) -> Shape:
    """Two piers, a corbelled (stepped) arch springing from them, a deck and railings."""
    ln, wd, p = sc(length, scale, 10), sc(width, scale, 2), sc(pier, scale, 2)
    sp, dk, gp = sc(spring, scale), sc(deck, scale), max(2, sc(gap, scale, 2))
    span = ln - 2 * p
    rise = max(1, (span - gp + 1) // 2)
    zd = sp + rise
    shape = Shape((ln, wd, zd + dk + 1))
    shape.box("piers", (0, p), (0, wd), (0, sp), feature="pier_left")
    shape.box("piers", (ln - p, ln), (0, wd), (0, sp), feature="pier_right")
    for k in range(rise):
        z = (sp + k, sp + k + 1)
        shape.box("arch", (0, p + k + 1), (0, wd), z, feature="arch_left")
        shape.box("arch", (ln - p - k - 1, ln), (0, wd), z, feature="arch_right")
    shape.box("deck", (0, ln), (0, wd), (zd, zd + dk))
    zr = (zd + dk, zd + dk + 1)
    shape.box("railings", (0, ln), (0, 1), zr, feature="railing_front")
    shape.box("railings", (0, ln), (wd - 1, wd), zr, feature="railing_back")
    return shape
