"""The builder's kit of ``author.py``: a model as a list of explicitly placed bricks, the
helpers that stack a column or lay a row in running bond, the LDraw text of a model, and the
``@model`` registry the models of ``author.py`` are written into (in order)."""


from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent
PARTS = {"1x1": "3005", "1x2": "3004", "1x4": "3010", "1x6": "3009", "1x8": "3008", "2x2": "3003",
         "2x4": "3001", "2x6": "2456"}
SIZE = {"1x1": (1, 1), "1x2": (1, 2), "1x4": (1, 4), "1x6": (1, 6), "1x8": (1, 8), "2x2": (2, 2), "2x4": (2, 4),
        "2x6": (2, 6)}
RED, BLUE, GREEN, YELLOW, WHITE, BLACK, BROWN, GREY, TAN, ORANGE = 4, 1, 2, 14, 15, 0, 6, 71, 19, 25


class Model:
    """A list of bricks ``(type, x, y, z, ori, colour)``; ``ori = 0``: the long side along y."""

    def __init__(self, title: str, category: str, description: str) -> None:
        self.title, self.category, self.description = title, category, description
        self.bricks: list[tuple[str, int, int, int, int, int]] = []
        self.cells: set[tuple[int, int, int]] = set()

    def b(self, t: str, x: int, y: int, z: int, ori: int = 0, colour: int = RED) -> None:
        sx, sy = SIZE[t] if ori == 0 else SIZE[t][::-1]
        cells = {(x + i, y + j, z) for i in range(sx) for j in range(sy)}
        if cells & self.cells:
            raise ValueError(f"{self.title}: {t} at {(x, y, z)} overlaps a brick")
        self.cells |= cells
        self.bricks.append((t, x, y, z, ori, colour))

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
        z_prev = None
        for t, x, y, z, ori, colour in sorted(self.bricks, key=lambda b: b[3]):
            if z_prev is not None and z != z_prev:
                lines.append("0 STEP")
            z_prev = z
            sx, sy = SIZE[t] if ori == 0 else SIZE[t][::-1]
            cx, cy = 20 * x + 10 * sx, 20 * y + 10 * sy
            rot = "0 0 1 0 1 0 -1 0 0" if ori == 0 and sx != sy else "1 0 0 0 1 0 0 0 1"
            lines.append(f"1 {colour} {cx} {-24 * (z + 1)} {cy} {rot} {PARTS[t]}.dat")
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
