"""LDraw colours: name, RGB and the BrickLink colour id, for the colours our models use.

The names and RGB values are those of the LDraw parts library's ``LDConfig.ldr``; the
BrickLink ids are BrickLink's Color Guide numbers for the same colour (BrickLink names some
differently: LDraw's ``Medium_Lilac`` is BrickLink's Dark Purple, the bluish greys are "Gray").
The table covers every colour the project's LDraw writer hands out (its part-label palette,
red for unlabelled bricks, dark bluish grey for load blocks) and the other common solid brick
colours. A colour outside it is still drawn and listed (by its code; a direct colour
``0x2RRGGBB`` by its RGB) but has no BrickLink id: see :mod:`.parts` for what the wanted list
does with it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Colour:
    code: int
    """LDraw colour code."""
    name: str
    """LDraw name (``LDConfig.ldr``), e.g. ``Light_Bluish_Grey``."""
    rgb: str
    """``#RRGGBB``."""
    bricklink: int | None
    """BrickLink colour id; None where there is no known match."""
    bricklink_name: str | None = None


_TABLE = (
    # code, LDraw name, RGB, BrickLink id, BrickLink name
    (0, "Black", "#1B2A34", 11, "Black"),
    (1, "Blue", "#1E5AA8", 7, "Blue"),
    (2, "Green", "#00852B", 6, "Green"),
    (3, "Dark_Turquoise", "#069D9F", 39, "Dark Turquoise"),
    (4, "Red", "#B40000", 5, "Red"),
    (5, "Dark_Pink", "#D3359D", 47, "Dark Pink"),
    (6, "Brown", "#543324", 8, "Brown"),
    (7, "Light_Grey", "#8A928D", 9, "Light Gray"),
    (8, "Dark_Grey", "#545955", 10, "Dark Gray"),
    (10, "Bright_Green", "#58AB41", 36, "Bright Green"),
    (14, "Yellow", "#FAC80A", 3, "Yellow"),
    (15, "White", "#F4F4F4", 1, "White"),
    (19, "Tan", "#B0A06F", 2, "Tan"),
    (25, "Orange", "#D67923", 4, "Orange"),
    (26, "Magenta", "#901F76", 71, "Magenta"),
    (27, "Lime", "#A5CA18", 34, "Lime"),
    (28, "Dark_Tan", "#897D62", 69, "Dark Tan"),
    (70, "Reddish_Brown", "#5F3109", 88, "Reddish Brown"),
    (71, "Light_Bluish_Grey", "#969696", 86, "Light Bluish Gray"),
    (72, "Dark_Bluish_Grey", "#646464", 85, "Dark Bluish Gray"),
    (73, "Medium_Blue", "#7396C8", 42, "Medium Blue"),
    (85, "Medium_Lilac", "#441A91", 89, "Dark Purple"),
    (272, "Dark_Blue", "#19325A", 63, "Dark Blue"),
    (288, "Dark_Green", "#00451A", 80, "Dark Green"),
    (320, "Dark_Red", "#720012", 59, "Dark Red"),
)

COLOURS: dict[int, Colour] = {c[0]: Colour(*c) for c in _TABLE}
"""LDraw code -> :class:`Colour`, for the colours with a known name and BrickLink id."""

MAIN_COLOUR = 16
"""LDraw's "main colour": a part line in 16 at a model's top level names no colour."""
_UNKNOWN_RGB = "#9BA19D"


def colour(code: int) -> Colour:
    """The :class:`Colour` of an LDraw code; outside the table: its RGB where the code is a
    direct colour (``0x2RRGGBB``), a neutral grey otherwise, and no BrickLink id."""
    known = COLOURS.get(code)
    if known is not None:
        return known
    if 0x2000000 <= code <= 0x2FFFFFF:
        rgb = f"#{code & 0xFFFFFF:06X}"
        return Colour(code, f"Direct_{rgb[1:]}", rgb, None)
    if code == MAIN_COLOUR:
        return Colour(code, "Main_Colour", _UNKNOWN_RGB, None)
    return Colour(code, f"LDraw_{code}", _UNKNOWN_RGB, None)
