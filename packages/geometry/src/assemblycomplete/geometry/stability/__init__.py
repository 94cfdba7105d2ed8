"""Stability analysis: the StableLego force model solved with HiGHS.

``analyze(assembly, loads=..., rule=...)`` is the one-shot analysis; :class:`IncrementalStability`
answers "still stable?" (and "would anything else collapse?") brick by brick for the action
mask. Two verdict rules on the same model, objects of :mod:`.verdicts` looked up by name:
``"stablelego"`` (:data:`STABLELEGO`, the default: some optimal solution of StableLego's LP
holds every brick) and ``"lower_bound"`` (:data:`LOWER_BOUND`: some equilibrium keeps every
pull below the limit). See ``docs/stability.md``.
"""

from .incremental import IncrementalStability
from .model import ALPHA, BETA, HEIGHT, STUD, T_LIMIT, G, PointLoad
from .solve import RESIDUAL_TOL, BrickStability, StabilityError, StabilityResult, analyze
from .verdicts import LOWER_BOUND, RULES, STABLELEGO, VERDICT_RULES, VerdictRule, verdict_rule

__all__ = [
    "ALPHA",
    "BETA",
    "G",
    "HEIGHT",
    "STUD",
    "T_LIMIT",
    "RESIDUAL_TOL",
    "RULES",
    "LOWER_BOUND",
    "STABLELEGO",
    "VERDICT_RULES",
    "VerdictRule",
    "verdict_rule",
    "PointLoad",
    "BrickStability",
    "StabilityError",
    "StabilityResult",
    "IncrementalStability",
    "analyze",
]
