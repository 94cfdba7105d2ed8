"""The builder's kit of ``author.py``: a model as a list of explicitly placed bricks (and, for a
few models, LDraw parts beyond the eight catalogue bricks: plates, tiles, slopes), the helpers
that stack a column or lay a row in running bond, the LDraw text of a model, and the ``@model``
registry the models of ``set_one.py``, ``set_two.py`` and ``set_three.py`` are written into (in
order)."""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent
PARTS = {"1x1": "3005", "1x2": "3004", "1x4": "3010", "1x6": "3009", "1x8": "3008", "2x2": "3003",
         "2x4": "3001", "2x6": "2456"}
SIZE = {"1x1": (1, 1), "1x2": (1, 2), "1x4": (1, 4), "1x6": (1, 6), "1x8": (1, 8), "2x2": (2, 2), "2x4": (2, 4),
        "2x6": (2, 6)}
RED, BLUE, GREEN, YELLOW, WHITE, BLACK, BROWN, GREY, TAN, ORANGE = 4, 1, 2, 14, 15, 0, 6, 71, 19, 25
OTHER = {
    "plate2x4": ("3020", (-40, 40, -20, 20), 8),
    "tile1x2": ("3069b", (-20, 20, -10, 10), 8),
    "tile2x2": ("3068b", (-20, 20, -20, 20), 8),
    "slope1x2": ("3040b", (-10, 10, -30, 10), 24),
    "slope2x2": ("3039", (-20, 20, -30, 10), 24),
    "slope4x2": ("3037", (-40, 40, -30, 10), 24),
    "ridge1x2": ("3044b", (-10, 10, -20, 20), 24),
}
"""The LDraw parts beyond the catalogue bricks the models use: ``kind -> (part, (X0, X1, Z0, Z1),
height)``, the part's footprint in its own frame (LDU; the top at Y = 0, the bottom at Y =
height). Unturned, a plate or tile is long along x, a slope falls towards -y (its studs on the
high side, at +y) and the double slope's ridge runs along x."""
TURNS = ((1, 0), (0, 1), (-1, 0), (0, -1))
"""Quarter turns about the vertical as ``(cos, sin)``: a slope turned ``k`` falls towards -y, -x,
+y, +x for ``k`` = 0, 1, 2, 3."""


class Model:
    """A list of bricks ``(type, x, y, z, ori, colour)``; ``ori = 0``: the long side along y; and
    of other parts ``(kind, x, y, z, turn, colour, lift)`` (:data:`OTHER`; ``lift``: LDU above
    the layer's floor, for plates stacked in one layer)."""

    def __init__(self, title: str, category: str, description: str) -> None:
        self.title, self.category, self.description = title, category, description
        self.bricks: list[tuple[str, int, int, int, int, int]] = []
        self.others: list[tuple[str, int, int, int, int, int, int]] = []
        self.cells: set[tuple[int, int, int]] = set()
        self.slots: set[tuple[int, int, int, int]] = set()  # the thirds of a cell plates take

    def b(self, t: str, x: int, y: int, z: int, ori: int = 0, colour: int = RED) -> None:
        sx, sy = SIZE[t] if ori == 0 else SIZE[t][::-1]
        cells = {(x + i, y + j, z) for i in range(sx) for j in range(sy)}
        if cells & self.cells or cells & {c[:3] for c in self.slots}:
            raise ValueError(f"{self.title}: {t} at {(x, y, z)} overlaps a brick")
        self.cells |= cells
        self.bricks.append((t, x, y, z, ori, colour))

    def p(self, kind: str, x: int, y: int, z: int, turn: int = 0, colour: int = RED, lift: int = 0) -> None:
        """A part of :data:`OTHER` whose footprint's low corner is cell ``(x, y)`` in layer ``z``,
        turned ``turn`` quarter turns, ``lift`` LDU (0, 8, 16) above the layer's floor."""
        _, (x0, x1, z0, z1), h = OTHER[kind]
        if lift % 8 or not 0 <= lift <= 24 - h:
            raise ValueError(f"{self.title}: {kind} at {(x, y, z)}: lift {lift} must be 0, 8 or 16 and fit the layer")
        nx, ny = (x1 - x0) // 20, (z1 - z0) // 20
        sx, sy = (nx, ny) if turn % 2 == 0 else (ny, nx)
        flat = {(x + i, y + j, z) for i in range(sx) for j in range(sy)}
        slots = {(*c, s) for c in flat for s in range(lift // 8, (lift + h) // 8)}
        if flat & self.cells or slots & self.slots:
            raise ValueError(f"{self.title}: {kind} at {(x, y, z)} overlaps a brick or part")
        if h == 24:
            self.cells |= flat
        self.slots |= slots
        self.others.append((kind, x, y, z, turn % 4, colour, lift))

    def other_line(self, kind: str, x: int, y: int, z: int, turn: int, colour: int, lift: int) -> str:
        """The LDraw line of a part: turned about Y by ``TURNS[turn]``, moved onto its cells."""
        part, (x0, x1, z0, z1), h = OTHER[kind]
        c, s = TURNS[turn]
        xs = [c * a + s * b for a in (x0, x1) for b in (z0, z1)]
        zs = [-s * a + c * b for a in (x0, x1) for b in (z0, z1)]
        tx, tz, ty = 20 * x - min(xs), 20 * y - min(zs), -24 * z - lift - h
        return f"1 {colour} {tx} {ty} {tz} {c} 0 {s} 0 1 0 {-s} 0 {c} {part}.dat"

    def column(self, t: str, x: int, y: int, z0: int, z1: int, colour: int = RED, ori: int = 0) -> None:
        for z in range(z0, z1):
            self.b(t, x, y, z, ori, colour)

    def row_x(self, x0: int, x1: int, y: int, z: int, colour: int = RED, offset: int = 0) -> None:
        """A one-wide row along x from x0 to x1 (exclusive) in 1x4 bricks, ends filled with 1x2 /
        1x1; ``offset`` starts with a half brick (running bond between layers)."""
        x = x0
        if offset and x1 - x >= 2:
            self.b("1x2", x, y, z, 1, colour)
            x += 2
        while x < x1:
            n = x1 - x
            t = "1x4" if n >= 4 else "1x2" if n >= 2 else "1x1"
            self.b(t, x, y, z, 1 if t != "1x1" else 0, colour)
            x += SIZE[t][1]

    def row_y(self, x: int, y0: int, y1: int, z: int, colour: int = RED, offset: int = 0) -> None:
        y = y0
        if offset and y1 - y >= 2:
            self.b("1x2", x, y, z, 0, colour)
            y += 2
        while y < y1:
            n = y1 - y
            t = "1x4" if n >= 4 else "1x2" if n >= 2 else "1x1"
            self.b(t, x, y, z, 0, colour)
            y += SIZE[t][1]

    def ldraw(self) -> str:
        lines = [f"0 {self.title}", f"0 Name: {self.title.lower().replace(' ', '_')}.ldr",
                 "0 Author: AssemblyComplete test models (placed brick by brick)", "0 !LDRAW_ORG Unofficial_Model", ""]
        items = []
        for i, (t, x, y, z, ori, colour) in enumerate(self.bricks):
            sx, sy = SIZE[t] if ori == 0 else SIZE[t][::-1]
            cx, cy = 20 * x + 10 * sx, 20 * y + 10 * sy
            rot = "0 0 1 0 1 0 -1 0 0" if ori == 0 and sx != sy else "1 0 0 0 1 0 0 0 1"
            items.append(((z, 0, i), f"1 {colour} {cx} {-24 * (z + 1)} {cy} {rot} {PARTS[t]}.dat"))
        for i, o in enumerate(self.others):  # after the bricks of their layer, plates from the lowest
            items.append(((o[3], 1 + o[6] // 8, i), self.other_line(*o)))
        z_prev = None
        for (z, _, _), line in sorted(items):
            if z_prev is not None and z != z_prev:
                lines.append("0 STEP")
            z_prev = z
            lines.append(line)
        lines.append("0 STEP")
        return "\n".join(lines) + "\n"


def ring2(m: Model, x0: int, x1: int, y0: int, y1: int, z: int, colour: int, offset: int) -> None:
    """A ring two cells thick round [x0, x1) x [y0, y1) in 2x bricks (the long sides along x)."""
    for y in (y0, y1 - 2):
        x = x0
        if offset:
            m.b("2x2", x0, y, z, 0, colour)
            x += 2
        while x < x1:
            t = "2x4" if x1 - x >= 4 else "2x2"
            m.b(t, x, y, z, 1 if t == "2x4" else 0, colour)
            x += 4 if t == "2x4" else 2
    for x in (x0, x1 - 2):
        y = y0 + 2
        while y < y1 - 2:
            t = "2x4" if y1 - 2 - y >= 4 else "2x2"
            m.b(t, x, y, z, 0, colour)
            y += 4 if t == "2x4" else 2


MODELS: list[Model] = []


def model(title: str, category: str, description: str):
    def deco(fn):
        m = Model(title, category, description)
        fn(m)
        MODELS.append(m)
        return fn
    return deco
