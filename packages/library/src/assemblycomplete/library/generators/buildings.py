"""Buildings and structures: house, temple, tower, arch bridge.

Axes: ``x`` width, ``y`` depth (front ``y = 0``), ``z`` up; sizes in cells before ``scale``.
"""

from __future__ import annotations

from ..draws import Draw
from ..shape import Shape
from .common import check_style, sc, spaced
from .common import ring as _ring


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
    roof: str = "gable",
    ridge: str = "y",
) -> Shape:
    """Walls with a door and windows, and a roof: ``gable`` (hollow and stepped: an eaves ring,
    then slopes two cells thick stepping in one cell a layer, the ridge along ``ridge``),
    ``hip`` (the same stepping in on all four sides) or ``flat`` (a ceiling slab with a
    parapet). ``chimney``: a chimney through the roof (gable and hip roofs)."""
    check_style("roof", roof, ("gable", "hip", "flat"))
    check_style("ridge", ridge, ("x", "y"))
    w, d, wh = sc(width, scale, 6), sc(depth, scale, 5), sc(wall_height, scale, 4)
    dw, dh = sc(door_width, scale), min(sc(door_height, scale), wh - 2)
    win = max(1, min(sc(window, scale), (d - 4) // 2))
    rw, rd = w + 2, d + 2
    if roof == "flat":
        layers = 3 if min(w, d) > 8 else 2
    elif roof == "hip":
        layers = (min(rw, rd) + 1) // 2
    else:
        layers = ((rw if ridge == "y" else rd) + 1) // 2
    shape = Shape((rw, rd, wh + layers))
    xw, yw = (1, w + 1), (1, d + 1)
    _ring(shape, "walls", xw, yw, (0, wh))
    _house_openings(shape, w, d, wh, dw, dh, win)
    if roof == "flat":
        # the ceiling rests on the walls (two layers over wide rooms, the upper tying the lower)
        shape.box("roof", xw, yw, (wh, wh + layers - 1), feature="ceiling")
        _ring(shape, "roof", xw, yw, (wh + layers - 1, wh + layers), feature="parapet")
        return shape
    _stepped_roof(shape, roof, ridge, w, d, wh, layers)
    if chimney and layers >= 4:
        _house_chimney(shape, roof, ridge, wh, layers)
    return shape


def _house_openings(shape: Shape, w: int, d: int, wh: int, dw: int, dh: int, win: int) -> None:
    """The door in the middle of the front wall, windows on both sides of it and on the side walls."""
    mid = 1 + (w - dw) // 2
    shape.carve((mid, mid + dw), (1, 2), (0, dh))
    wz = (max(1, dh - 2), min(wh - 1, max(1, dh - 2) + win))
    for wx in (2 + max(0, (mid - 2 - win) // 2), mid + dw + max(1, (w + 1 - mid - dw - win) // 2)):
        if wx >= 2 and wx + win <= w:
            if wx + win <= mid - 1 or wx >= mid + dw + 1:
                shape.carve((wx, wx + win), (1, 2), wz)
    for wy in spaced(3, d - 1, max(1, (d - 2) // (2 * win + 2)), win):
        shape.carve((1, 2), (wy, wy + win), wz)
        shape.carve((w, w + 1), (wy, wy + win), wz)


def _stepped_roof(shape: Shape, roof: str, ridge: str, w: int, d: int, wh: int, layers: int) -> None:
    """A gable or hip roof over walls ``wh`` high: the eaves ring, then slopes two cells thick
    stepping in one cell a layer (on two sides, the ridge along ``ridge``, or on all four)."""
    rw, rd = w + 2, d + 2
    # eaves: a ring over the wall top reaching one cell out
    _ring(shape, "roof", (0, rw), (0, rd), (wh, wh + 1), t=2)
    for k in range(1, layers):
        z = (wh + k, wh + k + 1)
        if roof == "hip":
            x, y = (k, rw - k), (k, rd - k)
            if min(x[1] - x[0], y[1] - y[0]) <= 4:
                shape.box("roof", x, y, z)
            else:
                _ring(shape, "roof", x, y, z, t=2)
        elif ridge == "y":
            a, b = k, rw - k
            if b - a <= 4:
                shape.box("roof", (a, b), (0, rd), z)
            else:
                shape.box("roof", (a, a + 2), (0, rd), z)
                shape.box("roof", (b - 2, b), (0, rd), z)
                shape.box("roof", (a + 2, b - 2), (1, 2), z)
                shape.box("roof", (a + 2, b - 2), (d, d + 1), z)
        else:
            a, b = k, rd - k
            if b - a <= 4:
                shape.box("roof", (0, rw), (a, b), z)
            else:
                shape.box("roof", (0, rw), (a, a + 2), z)
                shape.box("roof", (0, rw), (b - 2, b), z)
                shape.box("roof", (1, 2), (a + 2, b - 2), z)
                shape.box("roof", (w, w + 1), (a + 2, b - 2), z)


def _house_chimney(shape: Shape, roof: str, ridge: str, wh: int, layers: int) -> None:
    """A 2x2 chimney near the back corner, from the roof layer whose slope reaches it to the top."""
    rw, rd = shape.size[0], shape.size[1]
    cx, cy = rw - 4, rd - 4
    top = wh + layers - 1
    if roof == "gable" and ridge == "y":
        reach = rw - 2 - cx
    elif roof == "gable":
        reach = rd - 2 - cy
    else:
        reach = min(rw - 2 - cx, rd - 2 - cy)
    zc0 = wh + max(1, reach)  # the roof layer whose slope reaches the chimney
    shape.box("chimney", (cx, cx + 2), (cy, cy + 2), (zc0, top))


def draw_house(r: Draw) -> tuple[float, dict]:
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=r.integer("width", 8, 16),
        depth=r.integer("depth", 6, 13),
        wall_height=r.integer("wall_height", 4, 9),
        door_width=r.integer("door_width", 1, 3),
        door_height=r.integer("door_height", 3, 5),
        window=r.integer("window", 1, 3),
        chimney=r.chance("chimney", 0.5),
        roof=r.choice("roof", ("gable", "gable", "hip", "flat")),
        ridge=r.choice("ridge", ("x", "y")),
    )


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


def draw_temple(r: Draw) -> tuple[float, dict]:
    w = r.integer("width", 9, 18)
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=w,
        depth=r.integer("depth", 6, max(6, w - 2)),
        steps=r.integer("steps", 1, 3),
        column_height=r.integer("column_height", 3, 7),
        column=r.integer("column", 1, 2),
        columns_x=r.integer("columns_x", 3, 6),
        columns_y=r.integer("columns_y", 2, 4),
        roof=r.integer("roof", 1, 3),
    )


def tower(
    scale: float = 1.0,
    *,
    width: int = 8,
    depth: int = 8,
    height: int = 14,
    door_width: int = 2,
    door_height: int = 4,
    parapet: bool = True,
    battlements: bool = True,
    chamfer: bool = False,
) -> Shape:
    """A hollow square tower: walls with a door and arrow slits, a floor at the top, a parapet
    overhanging by one cell (``parapet``) and crenellations (merlons) on it (``battlements``);
    ``chamfer`` leaves the four corner columns of the walls out (an octagonal look)."""
    w, d, h = sc(width, scale, 5), sc(depth, scale, 5), sc(height, scale, 6)
    dw, dh = sc(door_width, scale), min(sc(door_height, scale), h - 3)
    o = 1 if parapet else 0
    shape = Shape((w + 2 * o, d + 2 * o, h + o + (1 if battlements else 0)))
    xw, yw = (o, w + o), (o, d + o)
    _ring(shape, "walls", xw, yw, (0, h - 1))
    if chamfer:
        for cx in (xw[0], xw[1] - 1):
            for cy in (yw[0], yw[1] - 1):
                shape.carve((cx, cx + 1), (cy, cy + 1), (0, h - 1))
    mid = o + (w - dw) // 2
    shape.carve((mid, mid + dw), (o, o + 1), (0, dh))
    for z0 in range(dh + 2, h - 3, 4):
        shape.carve((o + w // 2 - 1, o + w // 2), (o, o + 1), (z0, z0 + 2))
        shape.carve((o + w // 2, o + w // 2 + 1), (d + o - 1, d + o), (z0, z0 + 2))
        shape.carve((o, o + 1), (o + d // 2, o + d // 2 + 1), (z0, z0 + 2))
        shape.carve((w + o - 1, w + o), (o + d // 2 - 1, o + d // 2), (z0, z0 + 2))
    if min(w, d) > 8:  # a wide top floor is a ring round a hatch, every brick reaching a wall
        _ring(shape, "floor", xw, yw, (h - 1, h), t=3)
    else:
        shape.box("floor", xw, yw, (h - 1, h))
    top = h
    if parapet:
        _ring(shape, "parapet", (0, w + 2), (0, d + 2), (h, h + 1), t=2)
        top = h + 1
    if battlements:
        ox, oy = (w + 2 * o, d + 2 * o)
        merlon = (top, top + 1)
        for x0 in range(0, ox, 2):
            shape.box("battlements", (x0, x0 + 1), (0, 1), merlon)
            shape.box("battlements", (x0, x0 + 1), (oy - 1, oy), merlon)
        for y0 in range(0, oy, 2):
            shape.box("battlements", (0, 1), (y0, y0 + 1), merlon)
            shape.box("battlements", (ox - 1, ox), (y0, y0 + 1), merlon)
    return shape


def draw_tower(r: Draw) -> tuple[float, dict]:
    w = r.integer("width", 5, 10)
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=w,
        depth=r.integer("depth", max(5, w - 2), w + 2),
        height=r.integer("height", 9, 22),
        door_width=r.integer("door_width", 1, 2),
        door_height=r.integer("door_height", 2, 5),
        parapet=r.chance("parapet", 0.7),
        battlements=r.chance("battlements", 0.75),
        chamfer=r.chance("chamfer", 0.3),
    )


def bridge(
    scale: float = 1.0,
    *,
    length: int = 22,
    width: int = 4,
    pier: int = 3,
    spring: int = 2,
    deck: int = 2,
    gap: int = 4,
    arch: bool = True,
    railings: bool = True,
) -> Shape:
    """Two piers, a corbelled (stepped) arch springing from them (``arch``; without, a beam
    bridge: the piers rise to the deck, with middle piers so that no span is longer than
    six cells), a deck and railings (``railings``)."""
    ln, wd, p = sc(length, scale, 10), sc(width, scale, 2), sc(pier, scale, 2)
    sp, dk, gp = sc(spring, scale), sc(deck, scale), max(2, sc(gap, scale, 2))
    span = ln - 2 * p
    rise = max(1, (span - gp + 1) // 2)
    zd = sp + rise
    shape = Shape((ln, wd, zd + dk + (1 if railings else 0)))
    if arch:
        shape.box("piers", (0, p), (0, wd), (0, sp), feature="pier_left")
        shape.box("piers", (ln - p, ln), (0, wd), (0, sp), feature="pier_right")
        for k in range(rise):
            z = (sp + k, sp + k + 1)
            shape.box("arch", (0, p + k + 1), (0, wd), z, feature="arch_left")
            shape.box("arch", (ln - p - k - 1, ln), (0, wd), z, feature="arch_right")
    else:
        dk = max(dk, 2)
        n = max(1, -(-span // 7))  # spans between piers
        middle = p if p <= 2 else 2
        starts = [0] + [int(round(p + i * (span - (n - 1) * middle) / n + (i - 1) * middle)) for i in range(1, n)]
        starts += [ln - p]
        for i, x0 in enumerate(starts):
            wdt = p if i in (0, len(starts) - 1) else middle
            name = "pier_left" if i == 0 else "pier_right" if i == len(starts) - 1 else f"pier_{i}"
            shape.box("piers", (x0, x0 + wdt), (0, wd), (0, zd), feature=name)
    shape.box("deck", (0, ln), (0, wd), (zd, zd + dk))
    if railings:
        zr = (zd + dk, zd + dk + 1)
        shape.box("railings", (0, ln), (0, 1), zr, feature="railing_front")
        shape.box("railings", (0, ln), (wd - 1, wd), zr, feature="railing_back")
    return shape


def draw_bridge(r: Draw) -> tuple[float, dict]:
    return r.log_uniform("scale", 0.7, 1.3), dict(
        length=r.integer("length", 14, 30),
        width=r.integer("width", 3, 6),
        pier=r.integer("pier", 2, 4),
        spring=r.integer("spring", 1, 3),
        deck=r.integer("deck", 1, 2),
        gap=r.integer("gap", 2, 6),
        arch=r.chance("arch", 0.65),
        railings=r.chance("railings", 0.7),
    )
