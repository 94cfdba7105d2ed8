"""Building instructions and parts lists: step pictures (LeoCAD or the built-in renderer), the
``instructions.html`` page, ``parts.csv`` and a BrickLink wanted list.

- :mod:`.steps` -- which bricks each step adds (a layer at a time, or N per step);
- :mod:`.parts` -- parts lists by part and colour, given vs added; ``parts.csv``, ``wanted.xml``;
- :mod:`.colours` -- LDraw colours: names, RGB, BrickLink ids;
- :mod:`.inventory` -- what a builder owns, read from a BrickLink XML, a ``parts.csv`` or a CSV;
- :mod:`.colouring` -- the colours of added bricks (touched colours, then the inventory's);
- :mod:`.leocad` -- LeoCAD under ``xvfb-run``, one PNG per LDraw step;
- :mod:`.builtin` -- the same pictures drawn with matplotlib;
- :mod:`.page` -- the HTML page;
- :mod:`.build` -- :class:`Instructions` and :func:`write_instructions`, which tie them together.
"""

from .build import (
                    FILES,
                    GIVEN_KEY,
                    RENDERERS,
                    Instructions,
                    load_model,
                    resolve_renderer,
                    stock_text,
                    write_instructions,
)
from .leocad import RenderError, leocad_available, picture_has_content, render_ldraw_steps
from .parts import PartRow, Piece, part_rows, parts_csv, pieces_of, unknown_colours, wanted_xml
from .steps import plan_steps

__all__ = [
    "FILES",
    "GIVEN_KEY",
    "RENDERERS",
    "Instructions",
    "PartRow",
    "Piece",
    "RenderError",
    "leocad_available",
    "load_model",
    "picture_has_content",
    "part_rows",
    "parts_csv",
    "pieces_of",
    "plan_steps",
    "render_ldraw_steps",
    "resolve_renderer",
    "stock_text",
    "unknown_colours",
    "wanted_xml",
    "write_instructions",
]
