"""Reading LDraw text into an assembly: :func:`loads`, and :func:`loads_colours` for the colours.

A model of catalogue bricks only is read here (each part a brick on the stud/brick lattice);
a model with any other part, or with our ``FIXED`` meta lines, is read by
:func:`~.foreign.load_with_fixed`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from assemblycomplete.core.errors import AssemblyError, FormatError

from ...assembly import Assembly
from ..common import build, fit_grid
from .foreign import load_with_fixed
from .placement import LATTICE_TOL, Placed, brick_corners, brick_of, flatten, model_fields, orientations
from .sections import Section, colour_code, parse_sections

__all__ = ["loads", "loads_colours"]


def _parts(text: str, file: str | None) -> tuple[list[Section], list[Placed]]:
    """The sections of ``text`` and the parts its model places (an error if it places none)."""
    sections = parse_sections(text, file)
    if not sections or not any(sec.refs for sec in sections):
        raise AssemblyError("the model has no bricks", file=file)
    return sections, flatten(sections, file)


def _has_fixed(placed: list[Placed]) -> bool:
    """Whether any part is beyond the catalogue or carries our ``FIXED`` meta line."""
    return any(p.type is None or p.fixed_meta is not None for p in placed)


def _lattice(corner: np.ndarray, placed: list[Placed], file: str | None) -> np.ndarray:
    """The integer grid corners of ``corner``, which must lie on the stud/brick lattice."""
    ints = np.round(corner)
    off = np.abs(corner - ints) > LATTICE_TOL
    if off.any():
        i = int(np.argmax(off.any(axis=1)))
        p = placed[i]
        raise FormatError(
            f"part at LDraw ({', '.join(f'{v:g}' for v in p.pos)}) is off the stud/brick lattice "
            f"(grid corner {corner[i].round(3).tolist()})",
            file=file,
            line=p.line,
        )
    return ints.astype(np.int64)


def loads(text: str, *, file: str | None = None, grid_size: Iterable[int] | None = None,
          ldraw_library: str | None = None) -> Assembly:
    """Parse LDraw text. ``ldraw_library``: the parts library for parts that are not catalogue
    bricks (default: ``LDRAWDIR``, else ``/usr/share/ldraw``; see :mod:`...parts.library`)."""
    sections, placed = _parts(text, file)
    if not placed:
        raise AssemblyError("the model has no bricks", file=file)
    main = sections[0]
    if _has_fixed(placed):
        subs = [sec.name for sec in sections if sec.name]
        return load_with_fixed(placed, main, file=file, grid_size=grid_size, ldraw_library=ldraw_library,
                               sub_models=subs)[0]

    oris = orientations(placed, file)
    corner = brick_corners(placed, oris, file)
    if main.grid is None:
        corner = corner - corner.min(axis=0)
    ints = _lattice(corner, placed, file)

    bricks = [brick_of(p, ints[i], int(oris[i]), file) for i, p in enumerate(placed)]
    grid = grid_size if grid_size is not None else main.grid
    grid = fit_grid(bricks, grid, file=file)
    return build(bricks, grid, file=file, lines=[p.line for p in placed], **model_fields(main, file))


def loads_colours(text: str, *, file: str | None = None, ldraw_library: str | None = None) -> list[int]:
    """The LDraw colour code of each brick of ``text``, in the order :func:`loads` gives the
    bricks (sub-models composed; a part in colour 16 takes the colour its sub-model is placed
    in; a direct colour ``0x2RRGGBB`` is its number). 16 on a top-level line stays 16 (the
    "main colour", which the file does not name). Fixed parts (parts beyond the catalogue,
    ``ldraw_library`` as for :func:`loads`) are not bricks: their colours are in ``Assembly.fixed``."""
    sections, placed = _parts(text, file)
    if _has_fixed(placed):
        placed = load_with_fixed(placed, sections[0], file=file, grid_size=None, ldraw_library=ldraw_library,
                                 sub_models=[sec.name for sec in sections if sec.name])[1]
    return [colour_code(p.colour) for p in placed]
