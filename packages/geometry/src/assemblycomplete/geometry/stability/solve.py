"""One-shot stability analysis: build the LP of :mod:`.model`, solve it with HiGHS, report.

Two verdict rules on the same force model (``rule=``, :mod:`.verdicts`):

* ``"stablelego"`` (default, the StableLego model): a brick **collapses** if one of its five balance
  residuals exceeds ``tol``, if its largest pull reaches the limit ``T`` (0.98 N), or if it
  has no path of vertical connections to the ground (a floating brick cannot be held up by
  anything; StableLego's LP would mark at least one brick of such a group, we mark all).
  The pulls are those of the LP optimum; where the optimum is not unique the answers are
  made properties of the LP, not of the optimal vertex a solver returns (:mod:`.stablelego`):
  stable iff some optimal solution holds every brick.
* ``"lower_bound"`` (:mod:`.lower_bound`): stable iff every brick is grounded and some
  equilibrium keeps every pull below ``T`` (the static theorem of limit analysis).

A brick's score is ``largest pull / T`` in ``[0, 1)`` for bricks that hold; collapsing bricks
get score 1. For a structure that does not stand, the collapsing bricks are the canonical set
of :func:`.lpmodel.greedy_collapse` (in build order, each brick is kept if it can be held
together with the ones kept before it).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from assemblycomplete.core.errors import AssemblyError

from ..assembly import Assembly
from .certificate import compression_certificate
from .highs import PULL_LIMIT, PULL_RTOL, RESIDUAL_TOL, StabilityError
from .model import T_LIMIT, BrickArrays, Geometry, PointLoad, geometry, grounded
from .verdicts import RULES, VerdictRule, verdict_rule

__all__ = [
    "PULL_LIMIT",
    "PULL_RTOL",
    "RESIDUAL_TOL",
    "RULES",
    "BrickStability",
    "StabilityError",
    "StabilityResult",
    "analyze",
    "make_result",
    "resolve_loads",
    "fixed_loads",
    "checked_load",
]

@dataclass(frozen=True)
class BrickStability:
    index: int
    key: str | None
    pull: float
    """Largest pull holding the brick down, N."""
    score: float
    """``pull / T`` in [0, 1) for bricks that hold; 1.0 for collapsing ones."""
    collapses: bool
    residual: float
    """Largest absolute balance residual (N or N m)."""
    grounded: bool


@dataclass
class StabilityResult:
    bricks: list[BrickStability]
    stable: bool
    max_score: float
    n_variables: int
    n_constraints: int
    solve_seconds: float
    """Time in the LP solver."""
    total_seconds: float
    """Model building and solving."""
    objective: float

    @property
    def collapsing(self) -> list[int]:
        return [b.index for b in self.bricks if b.collapses]

    @property
    def scores(self) -> np.ndarray:
        return np.array([b.score for b in self.bricks])


def fixed_loads(assembly: Assembly) -> list[PointLoad]:
    """The weight of the assembly's fixed parts as point loads on the bricks they rest on
    (``FixedPart.rests_on``; the rule in :mod:`assemblycomplete.geometry.fixed`): each part's
    mass split equally over its supports, the ground's shares dropped, and so are the shares
    of supports whose brick is no longer there."""
    out = []
    for f in assembly.fixed:
        if not f.rests_on:
            continue
        share = f.mass / len(f.rests_on)
        for x, y, z in f.rests_on:
            if z >= 0 and assembly.index[x, y, z] >= 0:
                out.append(PointLoad(share, (x, y, z + 1)))
    return out


def checked_load(i: int, load: PointLoad, grid_size) -> tuple[int, int, int, float]:
    """``(x, y, z, mass)`` of point load ``i``; AssemblyError for a bad cell or mass."""
    gx, gy, gz = grid_size
    try:
        x, y, z = (int(v) for v in load.cell)
    except (TypeError, ValueError):
        raise AssemblyError(f"point load {i}: cell must be three integers, got {load.cell!r}") from None
    try:
        mass = float(load.mass_kg)
    except (TypeError, ValueError):
        mass = float("nan")
    if not (mass >= 0 and np.isfinite(mass)):
        raise AssemblyError(f"point load {i}: mass must be a finite number >= 0 kg, got {load.mass_kg!r}")
    if not (0 <= x < gx and 0 <= y < gy and 1 <= z <= gz):
        raise AssemblyError(
            f"point load {i}: cell ({x}, {y}, {z}) has no cell of the {gx}x{gy}x{gz} grid below it"
        )
    return x, y, z, mass


def resolve_loads(assembly: Assembly, loads: Sequence[PointLoad]) -> list[tuple[int, float, float, float]]:
    """``(brick, weight, x, y)`` for each point load; AssemblyError for a load on nothing."""
    from .model import G

    out = []
    for i, load in enumerate(loads):
        x, y, z, mass = checked_load(i, load, assembly.grid_size)
        b = int(assembly.index[x, y, z - 1])
        if b < 0:
            raise AssemblyError(f"point load {i}: no brick under cell ({x}, {y}, {z}) to rest on")
        out.append((b, mass * G, float(x), float(y)))
    return out


def lp_size(n_bricks: int, geo: Geometry, rule: str | VerdictRule = "stablelego") -> tuple[int, int]:
    """``(variables, constraints)`` of the LP of ``rule`` for a structure of ``geo``."""
    return verdict_rule(rule).lp_size(n_bricks, geo)


def analyze(
    assembly: Assembly,
    *,
    loads: Sequence[PointLoad] = (),
    tol: float = RESIDUAL_TOL,
    shortcuts: bool = True,
    rule: str | VerdictRule = "stablelego",
    canonical: bool | None = None,
) -> StabilityResult:
    """Stability of ``assembly`` (in its build order) under gravity and ``loads`` (and the
    weight of its fixed parts, :func:`fixed_loads`; fixed parts are never supports).

    ``rule``: ``"stablelego"`` (default) or ``"lower_bound"``, by name or as a
    :class:`.verdicts.VerdictRule` (see the module docstring).
    With ``shortcuts`` (default) a structure that provably stands in pure compression is
    answered without the LP (:mod:`.certificate`: same verdict under both rules, all scores
    exactly 0); ``shortcuts=False`` always solves the LP. With ``canonical`` (StableLego rule
    only) ``max_score`` of a stable structure is the smallest largest score over all optimal
    solutions (:meth:`.StableLegoLP.canonical_max`: unique, whichever vertex HiGHS returns;
    a few more LP solves), and the per-brick values are those of a solution attaining it.
    For the lower-bound rule ``canonical`` reports the smallest largest pull over all
    equilibria (:meth:`.LowerBoundLP.min_max`, ~15 more feasibility solves); without it the
    per-brick pulls are those of the equilibrium found, which sit at the limit by
    construction (a feasibility vertex), so they say nothing about the margin.
    ``canonical=None`` (default) is False for StableLego and True for the lower bound."""
    verdict = verdict_rule(rule)
    if canonical is None:
        canonical = verdict.canonical_default
    t0 = time.perf_counter()
    bricks = assembly.bricks
    n = len(bricks)
    ba = BrickArrays.from_bricks(bricks)
    resolved = resolve_loads(assembly, [*loads, *fixed_loads(assembly)])
    if n == 0:
        return StabilityResult([], True, 0.0, 0, 0, 0.0, time.perf_counter() - t0, 0.0)
    geo = geometry(ba, assembly.index)
    ground = grounded(ba, geo)
    certified = ground.all() and compression_certificate(ba, geo, resolved)
    if shortcuts and certified:
        zero = np.zeros(n)
        n_var, n_con = verdict.lp_size(n, geo)
        return make_result(bricks, zero, zero, ground, np.zeros(n, bool), n_var, n_con, 0.0, t0, 0.0)
    lp = verdict.new_lp()
    if verdict.cold_ipm:
        lp.cold_ipm = not certified
    lp.load(ba, assembly.index, resolved)
    opt = verdict.optimum(lp)
    z = 0.0 if opt is None else opt.z
    stable, values = verdict.settle(lp, opt, ground, tol, read=True)
    collapses = np.zeros(n, dtype=bool)
    best = None
    if not stable:
        collapses, values = verdict.collapse(lp, opt, ground, tol)
    elif canonical:
        t, values = verdict.canonical_max(lp, opt, ground, values)
        best = t / T_LIMIT
    pull, resid = values
    return make_result(
        bricks, pull, resid, ground, collapses, lp.n_cols, lp.n_rows, lp.solve_seconds, t0, z, best_score=best
    )


def make_result(
    bricks, pull, resid, ground, collapses, n_var, n_con, dt, t0, obj, best_score: float | None = None
) -> StabilityResult:
    """A :class:`StabilityResult`; ``best_score`` (if given) is the canonical largest score."""
    score = np.where(collapses, 1.0, np.minimum(pull / T_LIMIT, 1.0))
    out = [
        BrickStability(
            index=i,
            key=b.key,
            pull=float(pull[i]),
            score=float(score[i]),
            collapses=bool(collapses[i]),
            residual=float(resid[i]),
            grounded=bool(ground[i]),
        )
        for i, b in enumerate(bricks)
    ]
    if best_score is None:
        best_score = float(score.max()) if len(out) else 0.0
    return StabilityResult(
        bricks=out,
        stable=not bool(collapses.any()),
        max_score=float(best_score),
        n_variables=int(n_var),
        n_constraints=int(n_con),
        solve_seconds=dt,
        total_seconds=time.perf_counter() - t0,
        objective=obj,
    )
