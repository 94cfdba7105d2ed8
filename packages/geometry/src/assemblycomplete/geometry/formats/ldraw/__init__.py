"""LDraw ``.ldr`` / ``.mpd``.

Units: 20 LDU per stud, 24 LDU per brick height, -Y up, a part's origin at the top centre
of its body. A grid cell ``(x, y, z)`` (z up) maps to LDraw by the proper rotation

    X = 20 * x,   Y = -24 * z,   Z = 20 * y

so a brick with minimum corner ``(x, y, z)`` and footprint ``(sx, sy)`` sits at
``X = 20 (x + sx/2)``, ``Y = -24 (z + 1)``, ``Z = 20 (y + sy/2)``; bricks at z = 0 stand on
the plane Y = 0. In their identity orientation all catalogue parts (3005, 3004, 3010, 3009,
3008, 3003, 3001, 2456) have their long side along LDraw X, i.e. along grid x: that is our
``ori = 1``; ``ori = 0`` is the part turned 90 degrees about Y. Any of the four rotations
about Y is read (180 degrees gives the same cells); anything else -- tilted, scaled,
mirrored, not a multiple of 90 degrees -- is an error naming the line.

MPD files: ``0 FILE`` sections; the first is the model, and type-1 lines naming another
section place that sub-model with the line's transform (composed without recursion, cycles and
the limits of :mod:`.mpd` are errors).

We write our own meta commands so that every file we write reads back as the identical
assembly: ``0 !ASSEMBLYCOMPLETE GRID X Y Z``, ``0 !ASSEMBLYCOMPLETE MODEL {json}`` (name,
category, metadata) and, before each part line, ``0 !ASSEMBLYCOMPLETE BRICK {json}`` (key,
part label, and ``"load": true`` for the load block, written as a 3003). A file without a
GRID line is translated so that the minimum corner of its bricks is at grid 0.

Parts that are not catalogue bricks (plates, slopes, wheels, ...) are resolved through an
LDraw parts library and become fixed parts of the model (:mod:`.foreign`); without a
library they are an error naming the line and saying how to install one. A fixed part is
written back as its own type-1 line, preceded by ``0 !ASSEMBLYCOMPLETE FIXED {json}`` (its
cells, mass and supports), so that our files read back identically without a library.

The subpackage, one job per module (each imports only those above it):

- :mod:`.mpd`: sub-models composed without recursion, and their limits;
- :mod:`.sections`: the line syntax, our meta commands, one pass into sections;
- :mod:`.placement`: the parts a model places, their transforms read as bricks;
- :mod:`.foreign`: models with parts beyond the catalogue (fixed parts);
- :mod:`.reading`: :func:`loads`, :func:`loads_colours`;
- :mod:`.writing`: :func:`dumps`, :func:`brick_colours`, :func:`as_mpd`.
"""

from .placement import LATTICE_TOL, POS_TOL, ROT_TOL, turn_flags
from .reading import loads, loads_colours
from .sections import FIXED_KEY, META, colour_code
from .writing import DEFAULT_COLOUR, LOAD_COLOUR, PALETTE, as_mpd, brick_colours, dumps

__all__ = [
    "DEFAULT_COLOUR",
    "FIXED_KEY",
    "LATTICE_TOL",
    "LOAD_COLOUR",
    "META",
    "PALETTE",
    "POS_TOL",
    "ROT_TOL",
    "as_mpd",
    "brick_colours",
    "colour_code",
    "dumps",
    "loads",
    "loads_colours",
    "turn_flags",
]
