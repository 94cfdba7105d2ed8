"""Stability analysis: the StableLego force model solved with HiGHS (SPEC section 6).

``analyze(assembly, loads=...)`` is the one-shot analysis; :class:`IncrementalStability`
answers "still stable?" brick by brick for the action mask. See ``docs/stability.md``.
"""

from .incremental import IncrementalStability
from .model import ALPHA, BETA, HEIGHT, STUD, T_LIMIT, G, PointLoad
from .solve import RESIDUAL_TOL, RULES, BrickStability, StabilityError, StabilityResult, analyze

__all__ = [
    "ALPHA",
    "BETA",
    "G",
    "HEIGHT",
    "STUD",
    "T_LIMIT",
    "RESIDUAL_TOL",
    "RULES",
    "PointLoad",
    "BrickStability",
    "StabilityError",
    "StabilityResult",
    "IncrementalStability",
    "analyze",
]
