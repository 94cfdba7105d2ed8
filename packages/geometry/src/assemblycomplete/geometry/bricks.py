"""The brick catalogue.

Sizes are ``short x long``. ``ori = 0``: the short side runs along x, the long side
along y; ``ori = 1`` swaps them. Square bricks have one orientation.

``CATALOGUE`` holds the paper's eight inventory bricks in action-index order. The
StableLego 200 g 2x2 load block (id 1) is ``LOAD_BLOCK``: a brick you can import and
analyse as an external load, never part of the inventory or of the action space.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BrickType:
    name: str
    """Catalogue name, ``"<short>x<long>"`` (``"load2x2"`` for the load block)."""
    short: int
    """Extent of the short side, in studs."""
    long: int
    """Extent of the long side, in studs."""
    ldraw_part: str | None
    """LDraw part number (without ``.dat``); None where the brick has no LDraw part."""
    stablelego_id: int
    """Brick id in StableLego and BrickGPT files."""
    mass: float
    """Mass in kg."""
    is_load: bool = False
    """True for the external load block: analysed as a load, not an inventory brick."""

    @property
    def square(self) -> bool:
        return self.short == self.long

    def footprint(self, ori: int) -> tuple[int, int]:
        """Extent ``(along x, along y)`` in studs for orientation ``ori``."""
        if ori == 0:
            return (self.short, self.long)
        if ori == 1:
            return (self.long, self.short)
        raise ValueError(f"orientation must be 0 or 1, got {ori!r}")

    @property
    def cells(self) -> int:
        return self.short * self.long


CATALOGUE: tuple[BrickType, ...] = (
    BrickType("1x1", 1, 1, "3005", 10, 0.00043),
    BrickType("1x2", 1, 2, "3004", 9, 0.00081),
    BrickType("1x4", 1, 4, "3010", 5, 0.00157),
    BrickType("1x6", 1, 6, "3009", 6, 0.00228),
    BrickType("1x8", 1, 8, "3008", 4, 0.00303),
    BrickType("2x2", 2, 2, "3003", 12, 0.00115),
    BrickType("2x4", 2, 4, "3001", 2, 0.00216),
    BrickType("2x6", 2, 6, "2456", 3, 0.00323),
)
"""The eight inventory bricks, in action-index order."""

LOAD_BLOCK = BrickType("load2x2", 2, 2, None, 1, 0.2, is_load=True)
"""StableLego's 200 g 2x2 load block."""

ALL_TYPES: tuple[BrickType, ...] = CATALOGUE + (LOAD_BLOCK,)

BY_NAME: dict[str, BrickType] = {b.name: b for b in ALL_TYPES}
BY_LDRAW: dict[str, BrickType] = {b.ldraw_part: b for b in CATALOGUE if b.ldraw_part}
BY_STABLELEGO_ID: dict[int, BrickType] = {b.stablelego_id: b for b in ALL_TYPES}
INDEX: dict[str, int] = {b.name: i for i, b in enumerate(CATALOGUE)}
"""Action-space index of each inventory brick."""


def brick_type(name: str) -> BrickType:
    """The catalogue entry called ``name``; KeyError naming the known ones otherwise."""
    try:
        return BY_NAME[name]
    except KeyError:
        known = ", ".join(BY_NAME)
        raise KeyError(f"unknown brick type {name!r} (known: {known})") from None
