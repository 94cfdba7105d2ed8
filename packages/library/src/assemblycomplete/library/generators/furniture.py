"""Furniture: chair, stool, bench, table, bed, sofa, bookshelf, cabinet, lamp.

Axes: ``x`` is the width (left to right), ``y`` the depth (front ``y = 0`` to back), ``z``
up. All sizes are in cells (studs across, brick heights up) before ``scale``. Every
generator's defaults give the category's base object; the keyword options (leg styles,
armrests, stretchers, backrest styles, ...) give the other styles the library draws
(``draw_<category>`` beside each generator, see :mod:`..draws`).
"""

from __future__ import annotations

from ..draws import Draw
from ..shape import Shape
from .common import centred, check_positive, check_style, sc, slab, spaced


def _corner_legs(shape: Shape, w: int, d: int, leg: int, z: tuple[int, int], part: str = "legs",
                 inset: int = 0) -> None:
    i = inset
    for fx, xs in (("left", (i, i + leg)), ("right", (w - i - leg, w - i))):
        for fy, ys in (("front", (i, i + leg)), ("back", (d - i - leg, d - i))):
            shape.box(part, xs, ys, z, feature=f"leg_{fy}_{fx}")


def _side_panels(shape: Shape, w: int, d: int, t: int, z: tuple[int, int], part: str = "legs",
                 inset: int = 0) -> None:
    """Two solid end panels (full depth) instead of four legs."""
    i = inset
    shape.box(part, (i, i + t), (i, d - i), z, feature="panel_left")
    shape.box(part, (w - i - t, w - i), (i, d - i), z, feature="panel_right")


def _pedestal(shape: Shape, w: int, d: int, col: int, z: tuple[int, int], part: str = "legs") -> None:
    """A foot (a cross of two bars on the baseplate) and a central column up to ``z[1]``."""
    cx, cy = centred(w, col), centred(d, col)
    z0, z1 = z
    shape.box(part, (0, w), cy, (z0, z0 + 1), feature="foot")
    shape.box(part, cx, (0, d), (z0, z0 + 1), feature="foot")
    shape.box(part, cx, cy, (z0 + 1, z1), feature="column")


def _rails(shape: Shape, part: str, w: int, d: int, leg: int, z: int, *, along: str, inset: int = 0,
           names: tuple[str, str]) -> None:
    """Two bars one layer high joining the legs (``along="x"``: the front pair and the back pair;
    ``"y"``: the left pair and the right pair). A bar covers the legs' cells of its layer, so it
    rests on the legs below and carries the rest of them."""
    i = inset
    if along == "x":
        shape.box(part, (i, w - i), (i, i + leg), (z, z + 1), feature=names[0])
        shape.box(part, (i, w - i), (d - i - leg, d - i), (z, z + 1), feature=names[1])
    else:
        shape.box(part, (i, i + leg), (i, d - i), (z, z + 1), feature=names[0])
        shape.box(part, (w - i - leg, w - i), (i, d - i), (z, z + 1), feature=names[1])


def _legs(shape: Shape, style: str, w: int, d: int, lg: int, z: tuple[int, int], *, inset: int = 0) -> None:
    if style == "corner":
        _corner_legs(shape, w, d, lg, z, inset=inset)
    elif style == "panel":
        _side_panels(shape, w, d, lg, z, inset=inset)
    else:
        _pedestal(shape, w, d, max(2, lg), z)


LEG_STYLES = ("corner", "panel", "pedestal")


# --------------------------------------------------------------------------- chair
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
    legs: str = "corner",
    backrest: str = "panel",
    armrests: bool = False,
    arm_height: int = 3,
    stretchers: bool = False,
) -> Shape:
    """Legs, a seat and a backrest along the back edge.

    With ``posts`` the back legs rise above the seat as two posts framing the backrest
    (removing the backrest then leaves the posts standing, as in the paper's incomplete
    chair). ``legs``: ``corner`` (four legs), ``panel`` (two solid side panels) or
    ``pedestal`` (a central column on a cross-shaped foot). ``backrest``: ``panel``,
    ``slats`` (vertical slats under a top rail) or ``ladder`` (horizontal rails between the
    posts). ``armrests``: an arm post at each front corner and an arm rail back to the
    backrest, ``arm_height`` above the seat. ``stretchers``: a bar joining the front and
    back leg of each side, low between the legs (corner legs only).
    """
    check_style("legs", legs, LEG_STYLES)
    check_style("backrest", backrest, ("panel", "slats", "ladder"))
    w, d, lh = sc(width, scale, 3), sc(depth, scale, 3), sc(leg_height, scale)
    st, bh = sc(seat_thickness, scale), sc(back_height, scale)
    lg, bt = min(sc(leg, scale), w // 2 - 0), sc(back_thickness, scale)
    check_positive(width=w, depth=d, leg=lg)
    st = max(2, st) if legs == "pedestal" else slab(st, w, d, lg)
    shape = Shape((w, d, lh + st + bh))
    _legs(shape, legs, w, d, lg, (0, lh))
    if stretchers and legs == "corner" and lh >= 4:
        _rails(shape, "stretchers", w, d, lg, max(1, lh // 3), along="y", names=("stretcher_left", "stretcher_right"))
    shape.box("seat", (0, w), (0, d), (lh, lh + st))
    zt = lh + st
    zb = (zt, zt + bh)
    framed = posts and w >= 2 * lg + 2
    x_in = (lg, w - lg) if framed else (0, w)
    if framed:
        shape.box("posts", (0, lg), (d - bt, d), zb, feature="post_left")
        shape.box("posts", (w - lg, w), (d - bt, d), zb, feature="post_right")
    if backrest == "panel" or bh < 3:
        shape.box("backrest", x_in, (d - bt, d), zb)
    elif backrest == "slats" or not framed:
        # vertical slats on every other cell under a top rail across the full width
        for x0 in range(x_in[0] + (1 if framed else 0), x_in[1], 2):
            shape.box("backrest", (x0, x0 + 1), (d - bt, d), (zt, zb[1] - 1))
        shape.box("backrest", (0, w), (d - bt, d), (zb[1] - 1, zb[1]))
    else:
        # ladder: rails across the full width on every other layer, the top one included
        for z0 in range(zb[1] - 1, zt, -2):
            shape.box("backrest", (0, w), (d - bt, d), (z0, z0 + 1))
    if armrests and framed and bh >= 3:
        za = zt + max(2, min(sc(arm_height, scale, 2), bh - 1)) - 1  # the rail's layer
        for fx, xs in (("left", (0, lg)), ("right", (w - lg, w))):
            shape.box("armrests", xs, (0, lg), (zt, za), feature=f"armrest_{fx}")
            shape.box("armrests", xs, (0, d), (za, za + 1), feature=f"armrest_{fx}")
    return shape


def draw_chair(r: Draw) -> tuple[float, dict]:
    legs = r.choice("legs", ("corner", "corner", "corner", "panel", "pedestal"))
    thin = r.chance("thin", 0.3)
    leg = 1 if thin else r.integer("leg", 1, 2)
    width = r.integer("width", 5, 11)
    p = dict(
        width=width,
        depth=r.integer("depth", max(4, width - 3), width + 2),
        leg_height=r.integer("leg_height", 3, 8),
        seat_thickness=1 if thin else r.integer("seat_thickness", 1, 2),
        back_height=r.integer("back_height", 3, 9),
        leg=leg,
        back_thickness=1,
        posts=r.chance("posts", 0.7),
        legs=legs,
        backrest=r.choice("backrest", ("panel", "slats", "ladder")),
        armrests=r.chance("armrests", 0.35),
        arm_height=r.integer("arm_height", 2, 4),
        stretchers=legs == "corner" and r.chance("stretchers", 0.4),
    )
    return r.log_uniform("scale", 0.7, 1.5), p


# --------------------------------------------------------------------------- stool
def stool(
    scale: float = 1.0,
    *,
    width: int = 6,
    depth: int = 6,
    height: int = 8,
    leg: int = 1,
    seat_thickness: int = 1,
    rung_height: int = 3,
    rungs: bool = True,
    legs: str = "corner",
    inset: int = 0,
) -> Shape:
    """Legs under a seat, the front pair and the back pair joined by a rung. ``legs``:
    ``corner``, ``panel`` or ``pedestal``; ``inset``: the legs stand that many cells in from
    the seat's edge (the seat overhangs)."""
    check_style("legs", legs, LEG_STYLES)
    w, d, h = sc(width, scale, 3), sc(depth, scale, 3), sc(height, scale, 4)
    lg, st, rh = sc(leg, scale), sc(seat_thickness, scale), sc(rung_height, scale)
    ins = min(sc(inset, scale, 0), max(0, (min(w, d) - 2 * lg - 1) // 2))
    st = max(2, st) if legs == "pedestal" else slab(st, w - 2 * ins, d - 2 * ins, lg)
    if ins:
        st = max(st, 2)
    rh = min(rh, h - st - 2)
    shape = Shape((w, d, h))
    _legs(shape, legs, w, d, lg, (0, h - st), inset=ins)
    if rungs and legs == "corner" and rh >= 1:
        _rails(shape, "rungs", w, d, lg, rh, along="x", inset=ins, names=("rung_front", "rung_back"))
    shape.box("seat", (0, w), (0, d), (h - st, h))
    return shape


def draw_stool(r: Draw) -> tuple[float, dict]:
    legs = r.choice("legs", ("corner", "corner", "panel", "pedestal"))
    w = r.integer("width", 3, 8)
    return r.log_uniform("scale", 0.7, 1.5), dict(
        width=w,
        depth=r.integer("depth", max(3, w - 1), w + 1),
        height=r.integer("height", 4, 12),  # foot stools to bar stools
        leg=r.integer("leg", 1, 2),
        seat_thickness=r.integer("seat_thickness", 1, 2),
        rung_height=r.integer("rung_height", 1, 3),
        rungs=r.chance("rungs", 0.6),
        legs=legs,
        inset=r.integer("inset", 0, 1) if legs == "corner" else 0,
    )


# --------------------------------------------------------------------------- bench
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
    backrest: bool = True,
    legs: str = "posts",
    armrests: bool = False,
) -> Shape:
    """A long seat on rows of legs (``legs="posts"``) or on solid cross panels
    (``"panels"``), with a backrest of posts carrying top rails (``backrest``) and arms at
    both ends (``armrests``)."""
    check_style("legs", legs, ("posts", "panels"))
    w, d, lh = sc(length, scale, 6), sc(depth, scale, 3), sc(leg_height, scale)
    st, bh, lg = sc(seat_thickness, scale), sc(back_height, scale, 2), sc(leg, scale)
    rh = min(sc(rail_height, scale), bh - 1)
    n = max(2, min(legs_per_side, w // (2 * lg + 1)))
    if (w - lg) / (n - 1) - lg > 6 and bh >= 3:
        rh = max(rh, 2)  # a one-layer rail cannot reach a post from every brick over that gap
    st = slab(st, min(w, 2 * lg + 6), d, lg)
    top = lh + st
    high = top + (bh if backrest or armrests else 0)
    shape = Shape((w, d, max(high, top)))
    xs = spaced(0, w, n, lg)
    for i, x0 in enumerate(xs):
        if legs == "posts":
            shape.box("legs", (x0, x0 + lg), (0, lg), (0, lh), feature=f"leg_front_{i + 1}")
            shape.box("legs", (x0, x0 + lg), (d - lg, d), (0, lh), feature=f"leg_back_{i + 1}")
        else:
            shape.box("legs", (x0, x0 + lg), (0, d), (0, lh), feature=f"panel_{i + 1}")
    shape.box("seat", (0, w), (0, d), (lh, top))
    if backrest:
        for x0 in xs:
            shape.box("backrest", (x0, x0 + lg), (d - 1, d), (top, top + bh - rh))
        shape.box("backrest", (0, w), (d - 1, d), (top + bh - rh, top + bh))
    if armrests and bh >= 2:
        za = top + max(1, min(bh - 1, (bh + 1) // 2))  # arm rail layer
        # the rail hangs from the arm post: a length one brick can span
        reach = max(n for n in (1, 2, 4, 6, 8) if n <= max(1, d - (1 if backrest else 0)))
        for fx, x0 in (("left", xs[0]), ("right", xs[-1])):
            shape.box("armrests", (x0, x0 + lg), (0, 1), (top, za), feature=f"armrest_{fx}")
            shape.box("armrests", (x0, x0 + lg), (0, reach), (za, za + 1), feature=f"armrest_{fx}")
    return shape


def draw_bench(r: Draw) -> tuple[float, dict]:
    backrest = r.chance("backrest", 0.6)
    return r.log_uniform("scale", 0.7, 1.4), dict(
        length=r.integer("length", 10, 30),
        depth=r.integer("depth", 3, 8),
        leg_height=r.integer("leg_height", 2, 6),
        seat_thickness=r.integer("seat_thickness", 1, 2),
        back_height=r.integer("back_height", 3, 8),
        leg=r.integer("leg", 1, 2),
        rail_height=r.integer("rail_height", 1, 2),
        legs_per_side=r.integer("legs_per_side", 2, 4),
        backrest=backrest,
        legs=r.choice("legs", ("posts", "posts", "panels")),
        armrests=r.chance("armrests", 0.4),
    )


# --------------------------------------------------------------------------- table
def table(
    scale: float = 1.0,
    *,
    width: int = 12,
    depth: int = 8,
    height: int = 8,
    top_thickness: int = 2,
    leg: int = 2,
    legs: str = "corner",
    inset: int = 0,
    stretchers: bool = False,
) -> Shape:
    """A tabletop on four corner legs (``legs="corner"``), two end panels (``"panel"``) or a
    central pedestal on a cross-shaped foot (``"pedestal"``); ``inset`` moves corner legs or
    panels in from the edge (the top overhangs); ``stretchers`` joins the legs low down (the
    left pair and the right pair; for panels, one bar between them)."""
    check_style("legs", legs, LEG_STYLES)
    w, d, h = sc(width, scale, 3), sc(depth, scale, 3), sc(height, scale, 2)
    tt, lg = sc(top_thickness, scale), sc(leg, scale)
    ins = min(sc(inset, scale, 0), max(0, (min(w, d) - 2 * lg - 2) // 2))
    tt = max(2, tt) if legs == "pedestal" else slab(tt, w, d, lg)
    if ins:
        tt = max(tt, 2)
    shape = Shape((w, d, h))
    _legs(shape, legs, w, d, lg, (0, h - tt), inset=ins)
    lh = h - tt
    if stretchers and lh >= 4:
        z = max(1, lh // 4)
        if legs == "corner" and d - 2 * ins <= 16:
            _rails(shape, "stretchers", w, d, lg, z, along="y", inset=ins, names=("stretcher_left", "stretcher_right"))
        elif legs == "panel" and w - 2 * ins <= 16:
            shape.box("stretchers", (ins, w - ins), centred(d, min(2, d)), (z, z + 1), feature="stretcher")
    shape.box("tabletop", (0, w), (0, d), (lh, h))
    return shape


def draw_table(r: Draw) -> tuple[float, dict]:
    legs = r.choice("legs", ("corner", "corner", "corner", "panel", "pedestal"))
    w = r.integer("width", 6, 18)
    return r.log_uniform("scale", 0.7, 1.5), dict(
        width=w,
        depth=r.integer("depth", max(4, w // 3), w),
        height=r.integer("height", 3, 12),  # coffee, dining and bar tables
        top_thickness=r.integer("top_thickness", 1, 2),
        leg=r.integer("leg", 1, 2),
        legs=legs,
        inset=r.integer("inset", 0, 2) if legs != "pedestal" else 0,
        stretchers=legs != "pedestal" and r.chance("stretchers", 0.4),
    )


# --------------------------------------------------------------------------- bed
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
    pillows: int = 1,
) -> Shape:
    """Legs, a frame, a mattress with one or two pillows, a tall headboard and a low
    footboard (``footboard=0``: none)."""
    w, ln, lh = sc(width, scale, 4), sc(length, scale, 6), sc(leg_height, scale)
    mt, hb, lg = sc(mattress, scale), sc(headboard, scale, 2), sc(leg, scale)
    if w >= 10:
        lg = max(lg, 2)
    fb = sc(footboard, scale) if footboard > 0 else 0
    frame = (lh, lh + 1)
    top = lh + 1 + mt
    shape = Shape((w, ln, lh + 1 + max(hb, mt + 1, fb)))
    _corner_legs(shape, w, ln, lg, (0, lh))
    if ln > 14:  # a long frame gets a middle pair of legs
        ym = centred(ln, lg)
        shape.box("legs", (0, lg), ym, (0, lh), feature="leg_middle_left")
        shape.box("legs", (w - lg, w), ym, (0, lh), feature="leg_middle_right")
    shape.box("frame", (0, w), (0, ln), frame)
    shape.box("mattress", (0, w), (1 if fb else 0, ln - 1), (frame[1], top))
    py = (ln - 1 - max(2, ln // 6), ln - 1)
    if pillows >= 2 and w >= 6:
        pw = max(2, (w - 3) // 2)
        shape.box("pillow", (1, 1 + pw), py, (top, top + 1), feature="pillow_left")
        shape.box("pillow", (w - 1 - pw, w - 1), py, (top, top + 1), feature="pillow_right")
    else:
        pw = max(1, w - 2 * max(1, w // 6))
        px = (w - pw) // 2
        shape.box("pillow", (px, px + pw), py, (top, top + 1))
    shape.box("headboard", (0, w), (ln - 1, ln), (frame[1], frame[1] + hb))
    if fb:
        shape.box("footboard", (0, w), (0, 1), (frame[1], frame[1] + fb))
    return shape


def draw_bed(r: Draw) -> tuple[float, dict]:
    w = r.integer("width", 5, 14)
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=w,
        length=r.integer("length", max(9, w + 4), 20),
        leg_height=r.integer("leg_height", 1, 3),
        mattress=r.integer("mattress", 1, 2),
        headboard=r.integer("headboard", 3, 7),
        footboard=r.choice("footboard", (0, 0, 1, 2, 3)),
        leg=r.integer("leg", 1, 2),
        pillows=r.integer("pillows", 1, 2),
    )


# --------------------------------------------------------------------------- sofa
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
    armrests: bool = True,
) -> Shape:
    """Short legs (``leg_height=0``: the base stands on the floor), a base, a seat cushion
    between two armrests (``armrests=False``: armless) and a backrest."""
    w, d = sc(width, scale, 6), sc(depth, scale, 4)
    lh = sc(leg_height, scale) if leg_height > 0 else 0
    bs, ah, bh = sc(base, scale), sc(arm_height, scale, 2), sc(back_height, scale, 3)
    ar, bk = (sc(arm, scale) if armrests else 0), sc(back, scale)
    bh = max(bh, ah + 1)
    top = lh + bs
    shape = Shape((w, d, top + bh))
    if lh:
        _corner_legs(shape, w, d, min(2, max(1, ar)), (0, lh))
    shape.box("base", (0, w), (0, d), (lh, top))
    shape.box("seat", (ar, w - ar), (0, d - bk), (top, top + 1))
    if armrests:
        shape.box("armrests", (0, ar), (0, d), (top, top + ah), feature="armrest_left")
        shape.box("armrests", (w - ar, w), (0, d), (top, top + ah), feature="armrest_right")
    shape.box("backrest", (0, w), (d - bk, d), (top, top + bh))
    return shape


def draw_sofa(r: Draw) -> tuple[float, dict]:
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=r.integer("width", 8, 22),
        depth=r.integer("depth", 5, 10),
        leg_height=r.integer("leg_height", 0, 2),
        base=r.integer("base", 1, 3),
        arm_height=r.integer("arm_height", 2, 4),
        back_height=r.integer("back_height", 3, 7),
        arm=r.integer("arm", 1, 3),
        back=r.integer("back", 1, 2),
        armrests=r.chance("armrests", 0.8),
    )


# --------------------------------------------------------------------------- bookshelf
def bookshelf(
    scale: float = 1.0,
    *,
    width: int = 8,
    depth: int = 3,
    height: int = 14,
    shelves: int = 4,
    back: bool = True,
    divider: bool = False,
    side: int = 1,
) -> Shape:
    """Shelf boards (the bottom one the base, the top one the top) joined by two sides
    (``side`` cells thick) and a back (``back``); ``divider``: a vertical board splitting each
    compartment in two."""
    w, d, h = sc(width, scale, 4), sc(depth, scale, 2), sc(height, scale, 5)
    sd = max(1, min(sc(side, scale), (w - 2) // 2))
    divider = divider or (not back and w > 14)  # without a back, shelves wider than that need a middle support
    n = max(2, min(shelves, (h + 2) // 3))
    zs = spaced(0, h, n, 1)
    shape = Shape((w, d, h))
    for i, z0 in enumerate(zs):
        name = "shelf_bottom" if i == 0 else "shelf_top" if i == n - 1 else f"shelf_{i}"
        shape.box("shelves", (0, w), (0, d), (z0, z0 + 1), feature=name)
    for a, b in zip(zs[:-1], zs[1:]):
        shape.box("sides", (0, sd), (0, d), (a + 1, b), feature="side_left")
        shape.box("sides", (w - sd, w), (0, d), (a + 1, b), feature="side_right")
        if back:
            shape.box("back", (sd, w - sd), (d - 1, d), (a + 1, b))
        if divider and w >= 2 * sd + 5:
            shape.box("sides", centred(w, 1), (0, d), (a + 1, b), feature="divider")
    return shape


def draw_bookshelf(r: Draw) -> tuple[float, dict]:
    h = r.integer("height", 5, 20)
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=r.integer("width", 4, 16),
        depth=r.integer("depth", 2, 5),
        height=h,
        shelves=r.integer("shelves", 2, max(2, min(6, (h + 2) // 3))),
        back=r.chance("back", 0.7),
        divider=r.chance("divider", 0.35),
        side=r.integer("side", 1, 2),
    )


# --------------------------------------------------------------------------- cabinet
def cabinet(
    scale: float = 1.0,
    *,
    width: int = 8,
    depth: int = 4,
    height: int = 10,
    plinth: int = 1,
    doors: int = 2,
    drawers: int = 0,
    feet: bool = False,
) -> Shape:
    """A closed cupboard (wardrobe, dresser, nightstand): a plinth (``feet``: four short feet
    instead), a bottom, two sides, a back and a top, and a front of ``doors`` doors (one
    column of cells left open between two doors) with a knob each, or ``drawers`` drawers
    (one open layer between drawer fronts) with a knob each."""
    w, d, h = sc(width, scale, 4), sc(depth, scale, 3), sc(height, scale, 4)
    pl = sc(plinth, scale) if plinth > 0 else 0
    shape = Shape((w, d + 1, h))  # y = 0: the knobs in front of the doors
    body_y = (1, d + 1)
    if pl:
        if feet:
            for fx, xs in (("left", (0, min(2, w // 3))), ("right", (w - min(2, w // 3), w))):
                for fy, ys in (("front", (1, 2)), ("back", (d, d + 1))):
                    shape.box("plinth", xs, ys, (0, pl), feature=f"foot_{fy}_{fx}")
        else:
            shape.box("plinth", (0, w), body_y, (0, pl))
    z0, z1 = pl, h
    shape.box("body", (0, w), body_y, (z0, z0 + 1), feature="bottom")
    shape.box("body", (0, w), body_y, (z1 - 1, z1), feature="top")
    shape.box("body", (0, 1), body_y, (z0 + 1, z1 - 1), feature="side_left")
    shape.box("body", (w - 1, w), body_y, (z0 + 1, z1 - 1), feature="side_right")
    shape.box("body", (1, w - 1), (d, d + 1), (z0 + 1, z1 - 1), feature="back")
    inner = (z0 + 1, z1 - 1)
    front = (1, 2)
    if drawers > 0:
        # drawer fronts one above the other (each resting on the one below), a knob on each
        n = max(1, min(drawers, inner[1] - inner[0]))
        rows = spaced(inner[0], inner[1], n + 1, 0)
        for i, (za, zb) in enumerate(zip(rows[:-1], rows[1:])):
            f = f"drawer_{i + 1}"
            shape.box("doors", (1, w - 1), front, (za, zb), feature=f)
            kz = za + (zb - za - 1) // 2
            shape.box("doors", centred(w, 2 if w >= 8 else 1), (0, 1), (kz, kz + 1), feature=f)
    else:
        g = (w - 1) // 2
        parts = (("door_left", (1, g), g - 1), ("door_right", (g + 1, w - 1), g + 1)) if doors >= 2 and w >= 6 \
            else (("door", (1, w - 1), 1),)
        for f, xs, kx in parts:
            shape.box("doors", xs, front, inner, feature=f)
            kz = inner[0] + (inner[1] - inner[0]) // 2
            shape.box("doors", (kx, kx + 1), (0, 1), (kz, kz + 1), feature=f)
    return shape


def draw_cabinet(r: Draw) -> tuple[float, dict]:
    h = r.integer("height", 5, 18)
    drawers = r.chance("drawers", 0.4)
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=r.integer("width", 5, 14),
        depth=r.integer("depth", 3, 6),
        height=h,
        plinth=r.integer("plinth", 0, 2),
        doors=0 if drawers else r.integer("doors", 1, 2),
        drawers=r.integer("drawer_count", 2, 4) if drawers else 0,
        feet=r.chance("feet", 0.4),
    )


# --------------------------------------------------------------------------- lamp
def lamp(
    scale: float = 1.0,
    *,
    base: int = 6,
    base_height: int = 1,
    pole: int = 2,
    height: int = 12,
    shade: int = 6,
    shade_height: int = 4,
    cone: bool = True,
) -> Shape:
    """A floor or table lamp: a square base plate, a pole, and a hollow shade on top (a disc two
    layers thick on the pole, then walls: two cells thick stepping in one cell a layer with
    ``cone``, one cell thick straight up without)."""
    b, bh, p = sc(base, scale, 3), sc(base_height, scale), sc(pole, scale)
    hgt, sw, sh = sc(height, scale, 4), sc(shade, scale, 3), sc(shade_height, scale, 2)
    sw = max(sw, p + 2)
    if cone:
        sh = min(sh, max(2, (sw - p) // 2 + 1))
    size = max(b, sw)
    shape = Shape((size, size, hgt + sh + 1))
    shape.box("base", centred(size, b), centred(size, b), (0, bh))
    shape.box("pole", centred(size, p), centred(size, p), (bh, hgt))
    shape.box("shade", centred(size, sw), centred(size, sw), (hgt, hgt + 2))  # two layers: the upper ties the lower
    for k in range(2, sh + 1):
        a = k - 1 if cone else 0
        outer = sw - 2 * a
        x = centred(size, outer)
        if outer <= 4:
            shape.box("shade", x, x, (hgt + k, hgt + k + 1))
            break
        t = 2 if cone else 1
        z = (hgt + k, hgt + k + 1)
        shape.box("shade", x, (x[0], x[0] + t), z)
        shape.box("shade", x, (x[1] - t, x[1]), z)
        shape.box("shade", (x[0], x[0] + t), x, z)
        shape.box("shade", (x[1] - t, x[1]), x, z)
    return shape


def draw_lamp(r: Draw) -> tuple[float, dict]:
    pole = r.integer("pole", 1, 2)
    return r.log_uniform("scale", 0.7, 1.5), dict(
        base=r.integer("base", 3, 8),
        base_height=r.integer("base_height", 1, 2),
        pole=pole,
        height=r.integer("height", 6, 18),
        shade=r.integer("shade", pole + 3, 9),
        shade_height=r.integer("shade_height", 2, 5),
        cone=r.chance("cone", 0.6),
    )
