"""The verdict rules: which question decides "does it stand?", each an object with its own behaviour.

Two verdict rules on the same force model (:mod:`.model`):

* :data:`STABLELEGO` (``"stablelego"``, the default): StableLego's LP is solved to its optimum;
  stable iff some optimal solution holds every brick (:mod:`.stablelego`).
* :data:`LOWER_BOUND` (``"lower_bound"``): stable iff every brick is grounded and some
  equilibrium keeps every pull below the limit (:mod:`.lower_bound`, a feasibility LP).

A rule carries what differs between the two: the LP it builds (:meth:`VerdictRule.new_lp`,
:meth:`VerdictRule.lp_size`), whether the solution needs an optimum first
(:meth:`VerdictRule.optimum`), the verdict (:meth:`VerdictRule.settle`), the canonical
collapse set (:meth:`VerdictRule.collapse`), the collapse query "would a brick outside these
collapse?" (:meth:`VerdictRule.holds_outside`), the canonical largest score
(:meth:`VerdictRule.canonical_max`) and its default (:attr:`VerdictRule.canonical_default`),
and the warm-start policy (:attr:`VerdictRule.cold_ipm`). Names are accepted at the boundary
(configs, ``rule=`` arguments) and looked up once with :func:`verdict_rule`.

"Verdict rule" is this stability criterion; the env's *mask rules* are its action masks, and
its *stability mode* (``off``/``lazy``/``exact``) says when a verdict rule is asked.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .lower_bound import LowerBoundLP, NecessaryLP
from .lpmodel import GrowingLP
from .model import N_EQ, Geometry
from .stablelego import StableLegoLP

__all__ = ["LOWER_BOUND", "RULES", "STABLELEGO", "VERDICT_RULES", "Optimum", "VerdictRule", "verdict_rule"]


@dataclass(frozen=True)
class Optimum:
    """An optimal solution of an LP: the column values ``x`` and the objective ``z``."""

    x: np.ndarray
    z: float


class VerdictRule(ABC):
    """One stability criterion. Stateless: every method takes the LP it works on."""

    name: str
    """The rule's name in configs and ``rule=`` arguments."""
    canonical_default: bool
    """What ``canonical=None`` means for :func:`.solve.analyze` and ``result()``."""
    cold_ipm: bool
    """Warm-start policy: a cold solve of a large model of this rule goes to the interior
    point method (:attr:`.lpmodel.GrowingLP.cold_ipm`; a clutch LP)."""
    feasibility: bool
    """The verdict is the feasibility of the capped, residual-free LP (no objective), rather
    than a reading of an optimal solution (what the plain oracle needs to know)."""

    def __repr__(self) -> str:
        return f"<verdict rule {self.name}>"

    def __reduce__(self):
        return (verdict_rule, (self.name,))

    @abstractmethod
    def new_lp(self) -> GrowingLP:
        """An empty LP of this rule."""

    @abstractmethod
    def lp_size(self, n_bricks: int, geo: Geometry) -> tuple[int, int]:
        """``(variables, constraints)`` of this rule's LP for a structure of ``geo``."""

    @abstractmethod
    def necessary_lp(self, tol: float) -> GrowingLP | None:
        """An empty LP of a cheaper test that every structure this rule counts as standing
        passes (infeasible: it collapses), or None where the rule has none."""

    @abstractmethod
    def optimum(self, lp) -> Optimum | None:
        """The solution the other questions start from (None where none is needed)."""

    @abstractmethod
    def settle(self, lp, opt: Optimum | None, ground: np.ndarray, tol: float, *, read: bool):
        """``(stable, (pull, resid) or None)``; ``read``: the values are wanted."""

    @abstractmethod
    def collapse(self, lp, opt: Optimum | None, ground: np.ndarray, tol: float):
        """The canonical collapse set and the values of a solution holding the rest."""

    @abstractmethod
    def holds_outside(self, lp, opt: Optimum | None, ground: np.ndarray, tol: float, allowed: np.ndarray) -> bool:
        """Whether some solution holds every brick that is not ``allowed`` to collapse."""

    @abstractmethod
    def canonical_max(self, lp, opt: Optimum | None, ground: np.ndarray, values: tuple) -> tuple[float, tuple]:
        """The smallest largest pull over the solutions, and the values of one attaining it."""


class StableLego(VerdictRule):
    """Stable iff some optimal solution of StableLego's LP holds every brick."""

    name = "stablelego"
    canonical_default = False
    cold_ipm = True
    feasibility = False

    def new_lp(self) -> StableLegoLP:
        return StableLegoLP()

    def lp_size(self, n_bricks: int, geo: Geometry) -> tuple[int, int]:
        n_var = (2 * N_EQ + 1) * n_bricks + 2 * geo.n_pts + 2 * geo.n_conn + geo.n_side
        return n_var, N_EQ * n_bricks + geo.n_pts

    def necessary_lp(self, tol: float) -> NecessaryLP:
        return NecessaryLP(tol)

    def optimum(self, lp: StableLegoLP) -> Optimum:
        x, z = lp.optimum()
        return Optimum(x, z)

    def settle(self, lp: StableLegoLP, opt, ground, tol, *, read):
        return lp.settle(opt.x, opt.z, ground, tol)

    def collapse(self, lp: StableLegoLP, opt, ground, tol):
        return lp.collapse(opt.x, opt.z, ground, tol)

    def holds_outside(self, lp: StableLegoLP, opt, ground, tol, allowed) -> bool:
        return lp.holds_outside(opt.x, opt.z, ground, tol, allowed)

    def canonical_max(self, lp: StableLegoLP, opt, ground, values):
        return lp.canonical_max(opt.x, opt.z, ground)


class LowerBound(VerdictRule):
    """Stable iff every brick is grounded and some equilibrium keeps every pull below the limit."""

    name = "lower_bound"
    canonical_default = True
    cold_ipm = False
    feasibility = True

    def new_lp(self) -> LowerBoundLP:
        return LowerBoundLP()

    def lp_size(self, n_bricks: int, geo: Geometry) -> tuple[int, int]:
        return geo.n_pts + 2 * geo.n_conn + geo.n_side, N_EQ * n_bricks

    def necessary_lp(self, tol: float) -> None:
        return None  # its own LP is the cheap one

    def optimum(self, lp: LowerBoundLP) -> None:
        return None

    def settle(self, lp: LowerBoundLP, opt, ground, tol, *, read):
        return lp.settle(ground, tol, read=read)

    def collapse(self, lp: LowerBoundLP, opt, ground, tol):
        return lp.collapse(ground, tol)

    def holds_outside(self, lp: LowerBoundLP, opt, ground, tol, allowed) -> bool:
        return lp.holds_outside(ground, allowed)

    def canonical_max(self, lp: LowerBoundLP, opt, ground, values):
        return lp.min_max(values)


STABLELEGO = StableLego()
LOWER_BOUND = LowerBound()
VERDICT_RULES: dict[str, VerdictRule] = {r.name: r for r in (STABLELEGO, LOWER_BOUND)}
"""The verdict rules by name, the default first."""
RULES: tuple[str, ...] = tuple(VERDICT_RULES)
"""The verdict rules' names: StableLego's (the default) and the lower-bound rule."""


def verdict_rule(rule: str | VerdictRule) -> VerdictRule:
    """The verdict rule named ``rule`` (a rule object is returned as is); ValueError naming them."""
    if isinstance(rule, VerdictRule):
        return rule
    found = VERDICT_RULES.get(rule) if isinstance(rule, str) else None
    if found is None:
        raise ValueError(f"unknown verdict rule {rule!r}; expected one of {', '.join(RULES)}")
    return found
