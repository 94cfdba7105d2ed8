"""Parametric generators, one per category: each returns a labelled voxel :class:`~..shape.Shape`.

Every generator takes ``scale`` first (all lengths are multiplied by it and rounded)
and keyword parameters for its sizes (width, depth, height, part sizes), in cells, and
for its styles (leg styles, optional parts). ``DRAWS[category](Draw(key))`` draws one
object's ``(scale, params)`` from the category's parameter space (:mod:`..draws`).
"""

from __future__ import annotations

from collections.abc import Callable

from ..draws import Draw
from ..shape import Shape
from . import buildings, furniture, nature, vehicles

_MODULES = {
    "chair": furniture,
    "house": buildings,
    "bench": furniture,
    "table": furniture,
    "plane": vehicles,
    "temple": buildings,
    "stool": furniture,
    "bed": furniture,
    "bookshelf": furniture,
    "sofa": furniture,
    "tower": buildings,
    "bridge": buildings,
    "car": vehicles,
    "boat": vehicles,
    "cabinet": furniture,
    "lamp": furniture,
    "truck": vehicles,
    "train": vehicles,
    "rocket": vehicles,
    "tree": nature,
}

GENERATORS: dict[str, Callable[..., Shape]] = {cat: getattr(mod, cat) for cat, mod in _MODULES.items()}
"""Category -> generator (``generator(scale, **params) -> Shape``)."""

DRAWS: dict[str, Callable[[Draw], tuple[float, dict]]] = {cat: getattr(mod, f"draw_{cat}") for cat, mod in _MODULES.items()}
"""Category -> its parameter space (``draw(Draw(key)) -> (scale, params)``)."""

__all__ = ["DRAWS", "GENERATORS"]
