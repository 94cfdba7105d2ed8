"""Trees.

Axes: ``x`` and ``y`` across, ``z`` up; sizes in cells before ``scale``.
"""

from __future__ import annotations

from ..draws import Draw
from ..shape import Shape
from .common import centred, check_style, sc


def tree(
    scale: float = 1.0,
    *,
    trunk: int = 2,
    trunk_height: int = 5,
    canopy: int = 9,
    canopy_height: int = 8,
    crown: str = "cone",
    flat: bool = False,
    roots: bool = False,
) -> Shape:
    """A trunk and a solid crown: ``cone`` (a fir: two layers per width, stepping in one cell a
    side), ``ball`` (narrow, wide, narrow) or ``tiers`` (a fir of separate tiers round the
    trunk). ``flat``: the crown is one trunk thick along y (a cut-out tree, as builders make
    them for scenery); ``roots``: a wider foot at the base of the trunk."""
    check_style("crown", crown, ("cone", "ball", "tiers"))
    t, th = sc(trunk, scale), sc(trunk_height, scale, 2)
    cw, chh = max(sc(canopy, scale, 3), t + 2), sc(canopy_height, scale, 3)
    if (cw - t) % 2:
        cw += 1  # a crown centred on the trunk
    widths: list[int] = []
    if crown == "cone":
        wk = cw
        while len(widths) < chh and wk >= 1:
            widths += [wk, wk]
            wk -= 2
    elif crown == "ball":
        ramp = [max(t, cw - 2 * k) for k in range(max(1, chh // 3), 0, -1)]
        widths = ramp + [cw] * max(2, chh - 2 * len(ramp)) + ramp[::-1]
    else:
        wk = cw
        while len(widths) < chh and wk > t:
            widths += [wk, max(t, wk - 2), t]
            wk -= 2
    widths = [w for w in widths[:chh] if w >= 1]
    size = cw
    shape = Shape((size, size, th + len(widths)))
    ct = centred(size, t)
    shape.box("trunk", ct, ct, (0, th))
    if roots and t + 2 <= size:
        r = centred(size, t + 2)
        shape.box("trunk", r, ct, (0, 1), feature="roots")
        shape.box("trunk", ct, r, (0, 1), feature="roots")
    for k, wk in enumerate(widths):
        c = centred(size, wk)
        shape.box("crown", c, ct if flat else c, (th + k, th + k + 1))
    return shape


def draw_tree(r: Draw) -> tuple[float, dict]:
    t = r.integer("trunk", 1, 2)
    crown = r.choice("crown", ("cone", "ball", "tiers"))
    canopy = r.integer("canopy", t + 4, 12)
    return r.log_uniform("scale", 0.7, 1.4), dict(
        trunk=t,
        trunk_height=r.integer("trunk_height", 3, 7),
        canopy=canopy,
        canopy_height=r.integer("canopy_height", max(4, canopy - 2), canopy + 4),
        crown=crown,
        flat=r.chance("flat", 0.25),
        roots=r.chance("roots", 0.3),
    )
