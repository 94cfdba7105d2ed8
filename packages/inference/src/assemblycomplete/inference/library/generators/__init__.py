"""Parametric generators, one per category: each returns a labelled voxel :class:`~..shape.Shape`.

Every generator takes ``scale`` first (all lengths are multiplied by it and rounded)
and keyword parameters for its sizes (width, depth, height, part sizes), in cells.
"""

from __future__ import annotations

from collections.abc import Callable

from ..shape import Shape
from .buildings import bridge, house, temple, tower
from .furniture import bed, bench, bookshelf, chair, sofa, stool, table
from .vehicles import boat, car, plane

GENERATORS: dict[str, Callable[..., Shape]] = {
    "chair": chair,
    "house": house,
    "bench": bench,
    "table": table,
    "plane": plane,
    "temple": temple,
    "stool": stool,
    "bed": bed,
    "bookshelf": bookshelf,
    "sofa": sofa,
    "tower": tower,
    "bridge": bridge,
    "car": car,
    "boat": boat,
}

__all__ = ["GENERATORS"]
