"""Bricks, assemblies, voxel grids, file formats, similarity and stability."""

from .assembly import DEFAULT_GRID, Assembly, Brick
from .bricks import CATALOGUE, LOAD_BLOCK, BrickType, brick_type
from .errors import AssemblyError, FormatError

__all__ = [
    "DEFAULT_GRID",
    "Assembly",
    "Brick",
    "BrickType",
    "CATALOGUE",
    "LOAD_BLOCK",
    "brick_type",
    "AssemblyError",
    "FormatError",
]
