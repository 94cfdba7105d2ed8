"""One-shot stability analysis: build the LP of :mod:`.model`, solve it with HiGHS, report.

A brick **collapses** if one of its five balance residuals exceeds ``tol`` (the forces the
model allows cannot hold it), if its largest pull reaches the limit ``T`` (0.98 N), or if it
has no path of vertical connections to the ground (a floating brick cannot be held up by
anything; StableLego's LP would mark at least one brick of such a group, we mark all).
Otherwise its score is ``largest pull / T`` in ``[0, 1)``; collapsing bricks get score 1.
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
from .model import N_EQ, T_LIMIT, BrickArrays, LinearProgram, PointLoad, build_lp, grounded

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
    h_lp.col_cost_ = lp.c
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


def solve_highs(lp: LinearProgram) -> tuple[np.ndarray, float, float]:
    """Solve with highspy; returns ``(x, objective, seconds)``. Raises StabilityError."""
    import highspy

    h = new_highs()
    h.passModel(to_highs_lp(lp))
    t0 = time.perf_counter()
    h.run()
    dt = time.perf_counter() - t0
    status = h.getModelStatus()
    if status != highspy.HighsModelStatus.kOptimal:
        raise StabilityError(f"HiGHS did not solve the stability LP: {h.modelStatusToString(status)}")
    x = np.asarray(h.getSolution().col_value)
    return x, float(h.getInfo().objective_function_value), dt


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
    return pull, resid


def verdict(pull: np.ndarray, resid: np.ndarray, ground: np.ndarray, tol: float) -> np.ndarray:
    """Which bricks collapse."""
    return (resid > tol) | (pull >= T_LIMIT) | ~ground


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
        if not float(load.mass_kg) >= 0:
            raise AssemblyError(f"point load {i}: mass must be >= 0 kg, got {load.mass_kg!r}")
        if not (0 <= x < gx and 0 <= y < gy and 1 <= z <= gz):
            raise AssemblyError(
                f"point load {i}: cell ({x}, {y}, {z}) has no cell of the {gx}x{gy}x{gz} grid below it"
            )
        b = int(assembly.index[x, y, z - 1])
        if b < 0:
            raise AssemblyError(f"point load {i}: no brick under cell ({x}, {y}, {z}) to rest on")
        out.append((b, float(load.mass_kg) * G, float(x), float(y)))
    return out


def analyze(
    assembly: Assembly,
    *,
    loads: Sequence[PointLoad] = (),
    tol: float = RESIDUAL_TOL,
) -> StabilityResult:
    """Stability of ``assembly`` (in its build order) under gravity and ``loads``."""
    t0 = time.perf_counter()
    bricks = assembly.bricks
    n = len(bricks)
    ba = BrickArrays.from_bricks(bricks)
    resolved = resolve_loads(assembly, loads)
    if n == 0:
        return StabilityResult([], True, 0.0, 0, 0, 0.0, time.perf_counter() - t0, 0.0)
    lp = build_lp(ba, assembly.index, resolved)
    x, obj, dt = solve_highs(lp)
    pull, resid = per_brick(lp, x)
    ground = grounded(ba, lp.geo)
    collapses = verdict(pull, resid, ground, tol)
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
