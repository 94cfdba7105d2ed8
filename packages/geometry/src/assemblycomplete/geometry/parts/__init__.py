"""LDraw parts beyond the brick catalogue: the parts library, part geometry, voxelization.

:mod:`.library` finds a parts library (``--ldraw-library``, ``LDRAWDIR``, ``/usr/share/ldraw``);
:mod:`.mesh` resolves a part through its sub-files to triangles (cached); :mod:`.envelope`
turns a placed part into grid cells and a mass by a documented rule. ``docs/formats.md``
("Foreign parts") describes the whole import.
"""

from .envelope import DENSITY, FILL, mass_of, voxelize
from .library import INSTALL_HINT, PartsLibrary, locate
from .mesh import MissingPart, part_triangles

__all__ = ["DENSITY", "FILL", "INSTALL_HINT", "MissingPart", "PartsLibrary", "locate", "mass_of", "part_triangles",
           "voxelize"]
