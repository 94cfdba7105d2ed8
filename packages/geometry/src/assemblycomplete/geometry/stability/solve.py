"""One-shot stability analysis: build the LP of :mod:`.model`, solve it with HiGHS, report.

A brick **collapses** if one of its five balance residuals exceeds ``tol`` (the forces the
model allows cannot hold it), if its largest pull reaches the limit ``T`` (0.98 N), or if it
has no path of vertical connections to the ground (a floating brick cannot be held up by
anything; StableLego's LP would mark at least one brick of such a group, we mark all).
Otherwise its score is ``largest pull / T`` in ``[0, 1)``; collapsing bricks get score 1.

When the optimal solution found has a brick over the pull limit (and no residual), a second
stage (:func:`second_stage`) asks whether another optimal solution keeps every brick under
it; if one does, the structure is stable and that solution is reported. This makes the
verdict a property of the LP, not of the optimal vertex the solver returned.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..assembly import Assembly
from ..errors import AssemblyError
from .certificate import compression_certificate
from .model import (
    N_EQ,
    T_LIMIT,
    BrickArrays,
    Geometry,
    LinearProgram,
    PointLoad,
    build_lp,
    geometry,
    grounded,
)

RESIDUAL_TOL = 1e-6
"""Default tolerance on a balance residual (N, or N m for torques) before a brick is
counted as not held (HiGHS's primal feasibility tolerance is 1e-7)."""


class StabilityError(RuntimeError):
    """The LP solver failed (not: the structure is unstable)."""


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


COST_SCALE = 1e3
"""HiGHS is given the objective times this factor (the same optimal solutions). Unscaled,
the BETA term costs 1e-6 per unit, only 10x HiGHS's dual feasibility tolerance (1e-7), and
HiGHS stopped early: on a 308-brick chair its "optimal" objective was 1.3e-4 (relative) above
the true optimum (IPM and the scaled run agree on it); scaled, the weights are 1e3, 1, 1e-3
and the optimum is resolved (and the solve is ~10 % faster). Objective values reported and
used (second stage) are unscaled."""

_BANNER_DONE = False


def new_highs():
    """A silent ``highspy.Highs`` (the first one constructed in a process prints a banner on
    the C stdout: it is sent to /dev/null)."""
    import highspy

    global _BANNER_DONE
    if not _BANNER_DONE:
        sys.stdout.flush()
        saved = os.dup(1)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        try:
            h = highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            os.close(null)
        _BANNER_DONE = True
    else:
        h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    return h


def to_highs_lp(lp: LinearProgram):
    import highspy

    h_lp = highspy.HighsLp()
    h_lp.num_col_ = lp.n_variables
    h_lp.num_row_ = lp.n_constraints
    inf = highspy.kHighsInf
    h_lp.col_cost_ = lp.c * COST_SCALE
    h_lp.col_lower_ = np.where(np.isinf(lp.col_lower), -inf, lp.col_lower)
    h_lp.col_upper_ = np.where(np.isinf(lp.col_upper), inf, lp.col_upper)
    h_lp.row_lower_ = np.where(np.isinf(lp.row_lower), -inf, lp.row_lower)
    h_lp.row_upper_ = np.where(np.isinf(lp.row_upper), inf, lp.row_upper)
    A = lp.A
    h_lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    h_lp.a_matrix_.start_ = A.indptr.astype(np.int32)
    h_lp.a_matrix_.index_ = A.indices.astype(np.int32)
    h_lp.a_matrix_.value_ = A.data
    h_lp.a_matrix_.num_col_ = lp.n_variables
    h_lp.a_matrix_.num_row_ = lp.n_constraints
    return h_lp


def solve_highs(lp: LinearProgram):
    """Solve with highspy; returns ``(highs, x, objective, seconds)``. Raises StabilityError."""
    h = new_highs()
    h.passModel(to_highs_lp(lp))
    t0 = time.perf_counter()
    run_checked(h)
    dt = time.perf_counter() - t0
    x = np.asarray(h.getSolution().col_value)
    return h, x, objective(h), dt


def objective(h) -> float:
    """The (unscaled) objective value of the last solve of ``h``."""
    return float(h.getInfo().objective_function_value) / COST_SCALE


def run_checked(h) -> None:
    import highspy

    h.run()
    status = h.getModelStatus()
    if status != highspy.HighsModelStatus.kOptimal:
        raise StabilityError(f"HiGHS did not solve the stability LP: {h.modelStatusToString(status)}")


OBJECTIVE_SLACK = 1e-9
"""Relative slack on the optimal objective value in the second stage (plus 1e-12 absolute)."""


def second_stage(h, cost: np.ndarray, m_cols: np.ndarray, z_star: float) -> tuple[float, np.ndarray]:
    """``cost`` and ``z_star`` unscaled (``h`` holds ``cost * COST_SCALE``). Among the (near-)optimal solutions of the LP held by ``h``, the smallest possible
    largest pull of any brick: ``min t  s.t.  constraints, cost.x <= z* (1 + 1e-9) + 1e-12,
    max_pull_b <= t``. Returns ``(t*, x)``; the model is restored afterwards (rows, column,
    costs and basis), so ``h`` can be warm-started again.

    The StableLego objective weighs the sum of the bricks' largest pulls, so two bricks that
    can share a load (two beams side by side) give many optimal solutions, some with a brick
    over the limit and some without. The verdict is made independent of which optimal vertex
    a solver happens to return by asking whether *some* optimal solution holds."""
    nc0, nr0 = h.getNumCol(), h.getNumRow()
    basis = h.getBasis()
    inf = h.getInfinity()
    nz = np.flatnonzero(cost).astype(np.int32)
    h.addRow(-inf, z_star * (1 + OBJECTIVE_SLACK) + 1e-12, len(nz), nz, cost[nz])
    h.addCol(1.0, 0.0, inf, 0, np.zeros(0, np.int32), np.zeros(0))
    k = len(m_cols)
    idx = np.stack([m_cols, np.full(k, nc0)], axis=1).ravel().astype(np.int32)
    h.addRows(
        k,
        np.full(k, -inf),
        np.zeros(k),
        2 * k,
        (2 * np.arange(k)).astype(np.int32),
        idx,
        np.tile([1.0, -1.0], k),
    )
    h.changeColsCost(len(nz), nz, np.zeros(len(nz)))
    try:
        run_checked(h)
        x = np.asarray(h.getSolution().col_value)
    finally:
        h.deleteRows(k + 1, np.arange(nr0, nr0 + k + 1, dtype=np.int32))
        h.deleteCols(1, np.array([nc0], dtype=np.int32))
        h.changeColsCost(len(nz), nz, cost[nz] * COST_SCALE)
        h.setBasis(basis)
    return float(x[nc0]), x[:nc0]


def per_brick(lp: LinearProgram, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(largest pull, largest |residual|)`` per brick from a solution vector."""
    n = lp.n_bricks
    n_res = N_EQ * n
    resid = np.abs(x[:n_res] - x[n_res : 2 * n_res]).reshape(n, N_EQ).max(axis=1) if n else np.zeros(0)
    P = lp.geo.n_pts
    pulls = x[lp.block_start + P : lp.block_start + 2 * P]
    pull = np.zeros(n)
    if P:
        np.maximum.at(pull, lp.geo.conn_u[lp.geo.pt_conn], pulls)
    return np.maximum(pull, 0.0) + 0.0, resid


PULL_RTOL = 1e-7
"""A pull within this relative distance of ``T`` counts as reaching it (HiGHS solves to a
1e-7 feasibility tolerance, so closer than that the LP cannot tell the two apart)."""
PULL_LIMIT = T_LIMIT * (1.0 - PULL_RTOL)


def verdict(pull: np.ndarray, resid: np.ndarray, ground: np.ndarray, tol: float) -> np.ndarray:
    """Which bricks collapse."""
    return (resid > tol) | (pull >= PULL_LIMIT) | ~ground


def needs_second_stage(pull: np.ndarray, resid: np.ndarray, ground: np.ndarray, tol: float) -> bool:
    """Only a collapse by pull alone can depend on which optimal solution was returned."""
    return bool((pull >= PULL_LIMIT).any() and ground.all() and (resid <= tol).all())


def resolve_loads(assembly: Assembly, loads: Sequence[PointLoad]) -> list[tuple[int, float, float, float]]:
    """``(brick, weight, x, y)`` for each point load; AssemblyError for a load on nothing."""
    from .model import G

    out = []
    gx, gy, gz = assembly.grid_size
    for i, load in enumerate(loads):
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
        b = int(assembly.index[x, y, z - 1])
        if b < 0:
            raise AssemblyError(f"point load {i}: no brick under cell ({x}, {y}, {z}) to rest on")
        out.append((b, mass * G, float(x), float(y)))
    return out


def lp_size(n_bricks: int, geo: Geometry) -> tuple[int, int]:
    """``(variables, constraints)`` of the LP of :func:`.model.build_lp`."""
    n_var = (2 * N_EQ + 1) * n_bricks + 2 * geo.n_pts + 2 * geo.n_conn + geo.n_side
    return n_var, N_EQ * n_bricks + geo.n_pts


def analyze(
    assembly: Assembly,
    *,
    loads: Sequence[PointLoad] = (),
    tol: float = RESIDUAL_TOL,
    shortcuts: bool = True,
) -> StabilityResult:
    """Stability of ``assembly`` (in its build order) under gravity and ``loads``.

    With ``shortcuts`` (default) a structure that provably stands in pure compression is
    answered without the LP (:mod:`.certificate`: same verdict, all scores exactly 0);
    ``shortcuts=False`` always solves the LP."""
    t0 = time.perf_counter()
    bricks = assembly.bricks
    n = len(bricks)
    ba = BrickArrays.from_bricks(bricks)
    resolved = resolve_loads(assembly, loads)
    if n == 0:
        return StabilityResult([], True, 0.0, 0, 0, 0.0, time.perf_counter() - t0, 0.0)
    if shortcuts:
        geo = geometry(ba, assembly.index)
        if compression_certificate(ba, geo, resolved):
            zero = np.zeros(n)
            n_var, n_con = lp_size(n, geo)
            ok = np.zeros(n, dtype=bool)
            dt = time.perf_counter() - t0
            return make_result(bricks, zero, zero, ~ok, ok, n_var, n_con, dt, t0, 0.0)
    lp = build_lp(ba, assembly.index, resolved)
    h, x, obj, dt = solve_highs(lp)
    pull, resid = per_brick(lp, x)
    ground = grounded(ba, lp.geo)
    collapses = verdict(pull, resid, ground, tol)
    if needs_second_stage(pull, resid, ground, tol):
        t1 = time.perf_counter()
        m_cols = 2 * N_EQ * n + np.arange(n)
        t_star, x2 = second_stage(h, lp.c, m_cols, obj)
        dt += time.perf_counter() - t1
        if t_star < PULL_LIMIT:
            pull2, resid2 = per_brick(lp, x2)
            coll2 = verdict(pull2, resid2, ground, tol)
            if not coll2.any():
                pull, resid, collapses = pull2, resid2, coll2
    return make_result(bricks, pull, resid, ground, collapses, lp.n_variables, lp.n_constraints, dt, t0, obj)


def make_result(bricks, pull, resid, ground, collapses, n_var, n_con, dt, t0, obj) -> StabilityResult:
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
    return StabilityResult(
        bricks=out,
        stable=not bool(collapses.any()),
        max_score=float(score.max()) if len(out) else 0.0,
        n_variables=int(n_var),
        n_constraints=int(n_con),
        solve_seconds=dt,
        total_seconds=time.perf_counter() - t0,
        objective=obj,
    )
