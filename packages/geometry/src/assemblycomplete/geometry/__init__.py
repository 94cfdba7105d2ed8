"""Bricks, assemblies, voxel grids, file formats, similarity and stability."""

from assemblycomplete.core import blas  # noqa: F401,I001 - first: pins the BLAS kernels before NumPy loads (see blas.py)
from .assembly import DEFAULT_GRID, Assembly, Brick
from .bricks import CATALOGUE, LOAD_BLOCK, BrickType, brick_type
from assemblycomplete.core.errors import AssemblyError, FormatError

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
