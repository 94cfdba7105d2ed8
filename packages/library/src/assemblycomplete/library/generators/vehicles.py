"""Vehicles: plane, car, boat, truck, train, rocket.

Axes: ``x`` across (wing span, car width), ``y`` along the length (nose / front at
high ``y``), ``z`` up; sizes in cells before ``scale``.
"""

from __future__ import annotations

from ..draws import Draw
from ..shape import Shape
from .common import centred, check_style, ring, sc, spaced


def plane(
    scale: float = 1.0,
    *,
    span: int = 15,
    length: int = 15,
    fuselage_width: int = 3,
    fuselage_height: int = 3,
    wing_chord: int = 4,
    tail_span: int = 7,
    tail_chord: int = 2,
    fin_height: int = 1,
    wing_thickness: int | None = None,
    wing: str = "high",
    wing_offset: int = 0,
    cockpit: bool = True,
) -> Shape:
    """A fuselage lying on the baseplate, a high wing across it, a tail (stabiliser and fin)
    and a cockpit in front of the wing.

    A one-layer wing holds only if every wing brick reaches over the fuselage: when the
    span does not allow that, the fuselage is widened by a cell or two, and past that
    the wing gets two layers (``wing_thickness``, default: decided so). ``wing``: ``high``
    (on top of the fuselage) or ``shoulder`` (the wing layer is the fuselage's top layer);
    ``wing_offset`` moves the wing that many cells towards the nose; ``cockpit``: a raised
    cockpit in front of the wing.
    """
    check_style("wing", wing, ("high", "shoulder"))
    sp, ln = sc(span, scale, 7), sc(length, scale, 7)
    fw, fh = sc(fuselage_width, scale, 2), sc(fuselage_height, scale, 2)
    wc, ts, tc, fn = sc(wing_chord, scale, 2), sc(tail_span, scale, 3), sc(tail_chord, scale), sc(fin_height, scale)
    wt = wing_thickness
    if wt is None:
        wt = 2
        for extra in (0, 1, 2):
            tip = (sp - fw - extra) // 2 + (sp - fw - extra) % 2
            reach = min((n for n in (1, 2, 4, 6, 8) if n >= tip + 1), default=99)
            if 2 * reach <= sp:
                fw, wt = fw + extra, 1
                break
    # stabiliser tips that one brick each can tie to the fuselage (as for the wing)
    want = max(1, (ts - fw + 1) // 2)
    for tip in sorted(range(1, 8), key=lambda t: (abs(t - want), t)):
        reach = min(n for n in (2, 4, 6, 8) if n >= tip + 1)
        if 2 * reach <= fw + 2 * tip and fw + 2 * tip <= sp:
            ts = fw + 2 * tip
            break
    zw = fh if wing == "high" else fh - 1  # the wing's lowest layer
    h = max(zw + wt, fh + 1 + fn)
    shape = Shape((sp, ln, h))
    fx = centred(sp, fw)
    shape.box("fuselage", fx, (0, ln), (0, fh))
    wy0 = min(max(1, (ln - wc) // 2 + sc(wing_offset, scale, -99)), ln - wc - 1)
    shape.box("wings", (0, sp), (wy0, wy0 + wc), (zw, zw + wt))
    shape.box("tail", centred(sp, ts), (0, tc), (fh, fh + 1), feature="stabiliser")
    fin = centred(sp, 1)
    shape.box("tail", fin, (0, tc + 1), (fh + 1, fh + 1 + fn), feature="fin")
    cy0 = wy0 + wc + 1
    cy1 = min(ln - 1, cy0 + max(2, wc // 2 + 1))
    if cockpit and cy1 > cy0:
        shape.box("cockpit", fx, (cy0, cy1), (fh, fh + 1))
    return shape


def draw_plane(r: Draw) -> tuple[float, dict]:
    return r.log_uniform("scale", 0.7, 1.5), dict(
        span=r.integer("span", 9, 19),
        length=r.integer("length", 10, 19),
        fuselage_width=r.integer("fuselage_width", 2, 4),
        fuselage_height=r.integer("fuselage_height", 2, 4),
        wing_chord=r.integer("wing_chord", 2, 5),
        tail_span=r.integer("tail_span", 4, 9),
        tail_chord=r.integer("tail_chord", 1, 3),
        fin_height=r.integer("fin_height", 1, 3),
        wing=r.choice("wing", ("high", "shoulder")),
        wing_offset=r.integer("wing_offset", -2, 2),
        cockpit=r.chance("cockpit", 0.7),
    )


def car(
    scale: float = 1.0,
    *,
    width: int = 6,
    length: int = 12,
    wheel: int = 2,
    wheel_height: int = 2,
    body: int = 2,
    cabin_height: int = 2,
    cabin_length: int = 6,
    cabin_offset: int = 0,
    convertible: bool = False,
    spoiler: bool = False,
) -> Shape:
    """Four wheels, a chassis, a body, a cabin with windows and a roof (``convertible``: no
    roof, the cabin is a windscreen frame only); ``cabin_offset`` moves the cabin that many
    cells towards the front; ``spoiler``: a rear wing on two posts."""
    w, ln = sc(width, scale, 4), sc(length, scale, 7)
    wl, wh, bd = sc(wheel, scale), sc(wheel_height, scale), sc(body, scale)
    chh, cl = sc(cabin_height, scale, 2), sc(cabin_length, scale, 3)
    ch2 = 2 if ln - 2 - 2 * wl > 6 and bd <= 1 else 1  # a long chassis with no body on it: two layers
    wh2 = wh + ch2 - 1
    zc = wh2 + bd
    shape = Shape((w, ln, zc + chh + 1))
    for fy, ys in (("rear", (1, 1 + wl)), ("front", (ln - 1 - wl, ln - 1))):
        for fx, xs in (("left", (0, min(wl, w // 2))), ("right", (w - min(wl, w // 2), w))):
            shape.box("wheels", xs, ys, (0, wh), feature=f"wheel_{fy}_{fx}")
    shape.box("chassis", (0, w), (0, ln), (wh, wh2 + 1))
    if bd > 1:
        shape.box("body", (0, w), (0, ln), (wh2 + 1, zc))
    c0 = max(1, (ln - cl) // 2 - 1)
    c0 = min(max(1, c0 + sc(cabin_offset, scale, -99)), max(1, ln - 1 - cl))
    cy = (c0, c0 + cl)
    if convertible:
        # windscreen: the cabin's front row, hollow in the middle
        shape.box("cabin", (0, w), (cy[1] - 1, cy[1]), (zc, zc + chh))
        shape.carve((1, w - 1), (cy[1] - 1, cy[1]), (zc + 1, zc + chh - 1))
    else:
        shape.box("cabin", (0, w), cy, (zc, zc + chh))
        shape.carve((0, w), (cy[0] + 1, cy[1] - 1), (zc + 1, zc + chh))
        if cl >= 8:  # a middle pillar carries a long roof
            mid = (cy[0] + cy[1]) // 2
            shape.box("cabin", (0, w), (mid, mid + 1), (zc + 1, zc + chh))
        shape.box("roof", (0, w), cy, (zc + chh, zc + chh + 1))
    if spoiler and cy[0] >= 2:
        for xs in ((0, 1), (w - 1, w)):
            shape.box("spoiler", xs, (0, 1), (zc, zc + 1))
        shape.box("spoiler", (0, w), (0, 1), (zc + 1, zc + 2))
    return shape


def draw_car(r: Draw) -> tuple[float, dict]:
    return r.log_uniform("scale", 0.7, 1.5), dict(
        width=r.integer("width", 4, 8),
        length=r.integer("length", 8, 16),
        wheel=r.integer("wheel", 2, 3),
        wheel_height=r.integer("wheel_height", 1, 3),
        body=r.integer("body", 1, 3),
        cabin_height=r.integer("cabin_height", 2, 3),
        cabin_length=r.integer("cabin_length", 3, 8),
        cabin_offset=r.integer("cabin_offset", -2, 2),
        convertible=r.chance("convertible", 0.25),
        spoiler=r.chance("spoiler", 0.3),
    )


def boat(
    scale: float = 1.0,
    *,
    width: int = 7,
    length: int = 18,
    hull_height: int = 3,
    cabin_height: int = 2,
    mast_height: int = 6,
    cabin: bool = True,
    mast: bool = True,
    sail: bool = False,
) -> Shape:
    """A hull (keel, sides narrowing to a bow), a deck, a deck cabin at the stern
    (``cabin``) and a mast amidships (``mast``) with a triangular sail one cell thick behind
    it, standing on the deck (``sail``)."""
    w, ln, hh = sc(width, scale, 4), sc(length, scale, 8), sc(hull_height, scale, 2)
    chh, mh = sc(cabin_height, scale), sc(mast_height, scale, 2)
    mh = min(mh, max(2, (2 * ln) // 3))  # taller masts tip the hull over
    shape = Shape((w, ln, hh + 1 + max(chh if cabin else 0, mh if mast else 0, 1)))
    bow = max(2, w // 2)
    for z in range(hh):
        inset = max(0, hh - 1 - z) if z < hh - 1 else 0
        x = (inset, w - inset)
        for k in range(bow):
            # the bow narrows towards y = ln - 1
            y = ln - bow + k
            a = min(x[0] + k, (w - 1) // 2)
            b = max(x[1] - k, a + 1)
            shape.box("hull", (a, b), (y, y + 1), (z, z + 1))
        shape.box("hull", x, (0, ln - bow), (z, z + 1))
    top = shape.part[:, :, hh - 1] > 0
    deck = shape.occupancy.copy()
    deck[:] = False
    deck[:, :, hh] = top
    shape.mask("deck", deck)
    cab = (1, 1 + max(3, ln // 4))
    if cabin:
        shape.box("cabin", (1, w - 1), cab, (hh + 1, hh + 1 + chh))
    if mast:
        mx = centred(w, 1)
        my = (ln // 2, ln // 2 + 1)
        shape.box("mast", mx, my, (hh + 1, hh + 1 + mh))
        if sail:
            # a right triangle behind the mast: full height at the mast, one layer lower per cell aft
            stop = cab[1] if cabin else 0
            for k in range(1, mh):
                y = my[0] - k
                if y < stop or mh - k < 1:
                    break
                shape.box("mast", mx, (y, y + 1), (hh + 1, hh + 1 + mh - k), feature="sail")
    return shape


def draw_boat(r: Draw) -> tuple[float, dict]:
    mast = r.chance("mast", 0.7)
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=r.integer("width", 4, 9),
        length=r.integer("length", 10, 22),
        hull_height=r.integer("hull_height", 2, 4),
        cabin_height=r.integer("cabin_height", 1, 3),
        mast_height=r.integer("mast_height", 4, 10),
        cabin=not mast or r.chance("cabin", 0.6),
        mast=mast,
        sail=mast and r.chance("sail", 0.5),
    )


def _wheels(shape: Shape, w: int, ys: list[tuple[str, tuple[int, int]]], wheel: int, height: int) -> None:
    for fy, yr in ys:
        for fx, xs in (("left", (0, min(wheel, w // 2))), ("right", (w - min(wheel, w // 2), w))):
            shape.box("wheels", xs, yr, (0, height), feature=f"wheel_{fy}_{fx}")


def truck(
    scale: float = 1.0,
    *,
    width: int = 6,
    length: int = 16,
    wheel: int = 2,
    wheel_height: int = 2,
    axles: int = 2,
    cab_length: int = 4,
    cab_height: int = 4,
    cargo: str = "box",
    cargo_height: int = 4,
) -> Shape:
    """A lorry: wheels on ``axles`` axles (one under the cab), a chassis, a cab at the front
    (a windscreen cut into its upper front) and behind it the cargo: ``box`` (a closed van
    body), ``flatbed`` (a bed with low side boards) or ``tank`` (a tank with bevelled top
    edges)."""
    check_style("cargo", cargo, ("box", "flatbed", "tank"))
    w, ln, wl = sc(width, scale, 4), sc(length, scale, 9), sc(wheel, scale)
    wh, cl, ch = sc(wheel_height, scale), sc(cab_length, scale, 3), sc(cab_height, scale, 3)
    cgh = sc(cargo_height, scale, 2)
    front = (ln - 1 - wl, ln - 1)
    rear = [("rear", (1, 1 + wl))]
    if axles >= 3:
        rear.append(("middle", (2 + wl, 2 + 2 * wl)))
    gap = front[0] - rear[-1][1][1]
    zc = wh + (2 if gap > 6 else 1)  # the first layer above the chassis (two layers over a long gap)
    shape = Shape((w, ln, zc + max(ch, cgh)))
    _wheels(shape, w, [("front", front), *rear], wl, wh)
    shape.box("chassis", (0, w), (0, ln), (wh, zc))
    cab = (ln - cl, ln)
    shape.box("cab", (0, w), cab, (zc, zc + ch))
    shape.carve((1, w - 1), (ln - 1, ln), (zc + max(1, ch - 2), zc + ch - 1))
    body = (0, ln - cl - 1)
    if cargo == "box":
        shape.box("cargo", (0, w), body, (zc, zc + cgh))
        shape.carve((1, w - 1), (1, body[1] - 1), (zc, zc + cgh - 1))
    elif cargo == "flatbed":
        shape.box("cargo", (0, w), body, (zc, zc + 1))
        for xs in ((0, 1), (w - 1, w)):
            shape.box("cargo", xs, body, (zc + 1, zc + 2))
    else:
        shape.box("cargo", (0, w), body, (zc, zc + cgh))
        if w >= 5 and cgh >= 3:
            shape.carve((0, 1), body, (zc + cgh - 1, zc + cgh))
            shape.carve((w - 1, w), body, (zc + cgh - 1, zc + cgh))
    return shape


def draw_truck(r: Draw) -> tuple[float, dict]:
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=r.integer("width", 4, 8),
        length=r.integer("length", 11, 22),
        wheel=r.integer("wheel", 2, 3),
        wheel_height=r.integer("wheel_height", 1, 3),
        axles=r.integer("axles", 2, 3),
        cab_length=r.integer("cab_length", 3, 5),
        cab_height=r.integer("cab_height", 3, 6),
        cargo=r.choice("cargo", ("box", "box", "flatbed", "tank")),
        cargo_height=r.integer("cargo_height", 3, 6),
    )


def train(
    scale: float = 1.0,
    *,
    width: int = 5,
    length: int = 18,
    wheel: int = 2,
    wheel_height: int = 2,
    wheels: int = 3,
    boiler_height: int = 3,
    cab_length: int = 5,
    cab_height: int = 5,
    chimney: int = 2,
    dome: bool = True,
) -> Shape:
    """A steam locomotive: ``wheels`` wheel pairs under a chassis, a boiler with bevelled top
    edges from the front to the cab, a chimney at the front of the boiler (``chimney`` layers
    high), a steam dome on it (``dome``) and a tall cab at the rear with side windows."""
    w, ln, wl = sc(width, scale, 4), sc(length, scale, 10), sc(wheel, scale)
    wh, bh = sc(wheel_height, scale), sc(boiler_height, scale, 2)
    cl, chh, cm = sc(cab_length, scale, 3), sc(cab_height, scale, 3), sc(chimney, scale)
    chh = max(chh, bh + 1)
    n = max(2, min(wheels, (ln - 2) // (wl + 1)))
    ys = spaced(1, ln - 1, n, wl)
    gap = max(b - a - wl for a, b in zip(ys[:-1], ys[1:]))
    zc = wh + (2 if gap > 6 else 1)  # two chassis layers over a long gap between wheels
    shape = Shape((w, ln, zc + max(chh, bh + cm)))
    _wheels(shape, w, [(f"{i + 1}", (y0, y0 + wl)) for i, y0 in enumerate(ys)], wl, wh)
    shape.box("chassis", (0, w), (0, ln), (wh, zc))
    bx = (1, w - 1) if w >= 5 else (0, w)
    boiler = (cl, ln)
    shape.box("boiler", bx, boiler, (zc, zc + bh))
    if bx[1] - bx[0] >= 3 and bh >= 2:
        shape.carve((bx[0], bx[0] + 1), boiler, (zc + bh - 1, zc + bh))
        shape.carve((bx[1] - 1, bx[1]), boiler, (zc + bh - 1, zc + bh))
    mx = centred(w, 1 if w < 6 else 2)
    cy = (ln - 2, ln - 1)
    shape.box("chimney", mx, cy, (zc + bh, zc + bh + cm))
    if dome and ln - cl >= 8:
        dy = (cl + (ln - cl) // 2 - 1, cl + (ln - cl) // 2 + 1)
        shape.box("chimney", mx, dy, (zc + bh, zc + bh + 1), feature="dome")
    shape.box("cab", (0, w), (0, cl), (zc, zc + chh))
    if chh >= 4 and cl >= 3:
        shape.carve((0, w), (1, cl - 1), (zc + chh - 3, zc + chh - 1))
        shape.carve((1, w - 1), (1, cl - 1), (zc, zc + chh - 1))
    return shape


def draw_train(r: Draw) -> tuple[float, dict]:
    return r.log_uniform("scale", 0.7, 1.4), dict(
        width=r.integer("width", 4, 7),
        length=r.integer("length", 12, 24),
        wheel=r.integer("wheel", 2, 3),
        wheel_height=r.integer("wheel_height", 1, 3),
        wheels=r.integer("wheels", 2, 4),
        boiler_height=r.integer("boiler_height", 2, 4),
        cab_length=r.integer("cab_length", 3, 6),
        cab_height=r.integer("cab_height", 4, 7),
        chimney=r.integer("chimney", 1, 3),
        dome=r.chance("dome", 0.6),
    )


def rocket(
    scale: float = 1.0,
    *,
    body: int = 4,
    height: int = 14,
    nose: int = 3,
    fins: int = 4,
    fin_height: int = 4,
    fin_length: int = 2,
    boosters: bool = False,
    windows: bool = True,
) -> Shape:
    """A rocket standing on its fins: a square body (hollow from 5 cells across), a stepped
    nose cone, ``fins`` (2 or 4) fins one cell thick on the baseplate, stepping down outwards,
    optional boosters (two short columns beside the body, left and right: the fins are then
    front and back only) and windows."""
    b, h, nz = sc(body, scale, 2), sc(height, scale, 5), sc(nose, scale, 1)
    fh, fl = sc(fin_height, scale, 2), sc(fin_length, scale)
    bs = max(2, b // 2) if boosters else 0
    off = max(fl, bs)
    size = b + 2 * off
    shape = Shape((size, size, h + nz))
    bx = (off, off + b)
    if b >= 5:
        shape.box("body", bx, bx, (0, 1))
        ring(shape, "body", bx, bx, (1, h))
        shape.box("body", bx, bx, (h - 1, h))
    else:
        shape.box("body", bx, bx, (0, h))
    if windows and b >= 3:
        wz = max(2, h - 4)
        c = centred(size, 1)
        shape.carve(c, (bx[0], bx[0] + 1), (wz, wz + 1))
        shape.carve(c, (bx[1] - 1, bx[1]), (wz, wz + 1))
    # nose: layers stepping in by one cell a side, the last ones repeating the tip (a spike)
    tip = 1 if b % 2 else 2
    wk = b
    for k in range(nz):
        wk = max(tip, wk - 2)
        c = centred(size, wk)
        shape.box("nose", c, c, (h + k, h + k + 1))
    mid = centred(size, 1)
    sides = [("front", "y", 0), ("back", "y", 1)] if fins < 4 or boosters else [
        ("front", "y", 0), ("back", "y", 1), ("left", "x", 0), ("right", "x", 1)]
    for name, axis, end in sides:
        for k in range(fl):
            hk = max(1, fh - k)
            out = (bx[0] - 1 - k, bx[0] - k) if end == 0 else (bx[1] + k, bx[1] + k + 1)
            xs, ys = (mid, out) if axis == "y" else (out, mid)
            shape.box("fins", xs, ys, (0, hk), feature=f"fin_{name}")
    if boosters:
        by = centred(size, bs)
        bh = max(3, h // 2)
        for name, xs in (("left", (bx[0] - bs, bx[0])), ("right", (bx[1], bx[1] + bs))):
            shape.box("boosters", xs, by, (0, bh), feature=f"booster_{name}")
    return shape


def draw_rocket(r: Draw) -> tuple[float, dict]:
    return r.log_uniform("scale", 0.7, 1.4), dict(
        body=r.integer("body", 2, 6),
        height=r.integer("height", 8, 22),
        nose=r.integer("nose", 1, 4),
        fins=r.choice("fins", (2, 4, 4)),
        fin_height=r.integer("fin_height", 2, 6),
        fin_length=r.integer("fin_length", 1, 3),
        boosters=r.chance("boosters", 0.3),
        windows=r.chance("windows", 0.6),
    )
