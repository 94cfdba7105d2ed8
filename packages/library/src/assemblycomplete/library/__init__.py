"""The object library: procedurally generated, stable, part-labelled LEGO objects.

``generate`` builds a complete object of a category, ``make_incomplete`` /
``incomplete_pair`` derive incomplete variants (with ground truth), ``load_library``
reads the committed library (``data/library/``), ``build_library`` regenerates it.
See ``docs/library.md``.
"""

from .build import DATA_DIR, LibraryObject, build_library, find, load_library
from .catalog import COMPLETE, INCOMPLETE
from .objects import CATEGORIES, generate, ground_truth, incomplete_pair, make_incomplete, rotate

__all__ = [
    "CATEGORIES",
    "COMPLETE",
    "DATA_DIR",
    "INCOMPLETE",
    "LibraryObject",
    "build_library",
    "find",
    "generate",
    "ground_truth",
    "incomplete_pair",
    "load_library",
    "make_incomplete",
    "rotate",
]
