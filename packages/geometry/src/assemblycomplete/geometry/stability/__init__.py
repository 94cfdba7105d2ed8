"""Stability analysis: the StableLego force model solved with HiGHS.

``analyze(assembly, loads=..., rule=...)`` is the one-shot analysis; :class:`IncrementalStability`
answers "still stable?" (and "would anything else collapse?") brick by brick for the action
mask. Two verdict rules on the same model: ``"stablelego"`` (default: some optimal solution
of StableLego's LP holds every brick) and ``"lower_bound"`` (some equilibrium keeps every
pull below the limit). See ``docs/stability.md``.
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
