"""Vehicles: plane, car, boat.

Axes: ``x`` across (wing span, car width), ``y`` along the length (nose / front at
high ``y``), ``z`` up; sizes in cells before ``scale``.
"""

from __future__ import annotations

from ..shape import Shape
from .common import centred, sc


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
) -> Shape:
    """A fuselage lying on the baseplate, a high wing across it, a tail (stabiliser and fin)
    and a cockpit in front of the wing.

    A one-layer wing holds only if every wing brick reaches over the fuselage: when the
    span does not allow that, the fuselage is widened by a cell or two, and past that
    the wing gets two layers (``wing_thickness``, default: decided so).
    """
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
    h = fh + max(wt, 1 + fn)
    shape = Shape((sp, ln, h))
    fx = centred(sp, fw)
    shape.box("fuselage", fx, (0, ln), (0, fh))
    wy0 = (ln - wc) // 2
    shape.box("wings", (0, sp), (wy0, wy0 + wc), (fh, fh + wt))
    shape.box("tail", centred(sp, ts), (0, tc), (fh, fh + 1), feature="stabiliser")
    fin = centred(sp, 1)
    shape.box("tail", fin, (0, tc + 1), (fh + 1, fh + 1 + fn), feature="fin")
    cy0 = wy0 + wc + 1
    cy1 = min(ln - 1, cy0 + max(2, wc // 2 + 1))
    if cy1 > cy0:
        shape.box("cockpit", fx, (cy0, cy1), (fh, fh + 1))
    return shape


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
) -> Shape:
    """Four wheels, a chassis, a body, a cabin with windows and a roof."""
    w, ln = sc(width, scale, 4), sc(length, scale, 7)
    wl, wh, bd = sc(wheel, scale), sc(wheel_height, scale), sc(body, scale)
    chh, cl = sc(cabin_height, scale, 2), sc(cabin_length, scale, 3)
    zc = wh + bd
    shape = Shape((w, ln, zc + chh + 1))
    for fy, ys in (("rear", (1, 1 + wl)), ("front", (ln - 1 - wl, ln - 1))):
        for fx, xs in (("left", (0, min(wl, w // 2))), ("right", (w - min(wl, w // 2), w))):
            shape.box("wheels", xs, ys, (0, wh), feature=f"wheel_{fy}_{fx}")
    shape.box("chassis", (0, w), (0, ln), (wh, wh + 1))
    if bd > 1:
        shape.box("body", (0, w), (0, ln), (wh + 1, zc))
    cy = (max(1, (ln - cl) // 2 - 1), max(1, (ln - cl) // 2 - 1) + cl)
    shape.box("cabin", (0, w), cy, (zc, zc + chh))
    shape.carve((0, w), (cy[0] + 1, cy[1] - 1), (zc + 1, zc + chh))
    if cl >= 8:  # a middle pillar carries a long roof
        mid = (cy[0] + cy[1]) // 2
        shape.box("cabin", (0, w), (mid, mid + 1), (zc + 1, zc + chh))
    shape.box("roof", (0, w), cy, (zc + chh, zc + chh + 1))
    return shape


def boat(
    scale: float = 1.0,
    *,
    width: int = 7,
    length: int = 18,
    hull_height: int = 3,
    cabin_height: int = 2,
    mast_height: int = 6,
) -> Shape:
    """A hull (keel, sides narrowing to a bow), a deck cabin and a mast."""
    w, ln, hh = sc(width, scale, 4), sc(length, scale, 8), sc(hull_height, scale, 2)
    chh, mh = sc(cabin_height, scale), sc(mast_height, scale, 2)
    shape = Shape((w, ln, hh + 1 + max(chh, mh)))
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
    shape.box("cabin", (1, w - 1), cab, (hh + 1, hh + 1 + chh))
    mx = centred(w, 1)
    my = (ln // 2, ln // 2 + 1)
    shape.box("mast", mx, my, (hh + 1, hh + 1 + mh))
    return shape
