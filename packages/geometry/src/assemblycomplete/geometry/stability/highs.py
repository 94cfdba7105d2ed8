"""HiGHS plumbing shared by the one-shot and incremental analyses: a silent solver, the
model hand-over, checked runs, and the verdict constants both verdict rules use."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from .model import T_LIMIT, LinearProgram

RESIDUAL_TOL = 1e-6
"""Default tolerance on a balance residual (N, or N m for torques) before a brick is
counted as not held (HiGHS's primal feasibility tolerance is 1e-7)."""

PULL_RTOL = 1e-7
"""A pull within this relative distance of ``T`` counts as reaching it (HiGHS solves to a
1e-7 feasibility tolerance, so closer than that the LP cannot tell the two apart)."""
PULL_LIMIT = T_LIMIT * (1.0 - PULL_RTOL)
"""A brick whose largest pull is at least this collapses."""

PULL_CAP = T_LIMIT * (1.0 - 3 * PULL_RTOL)
"""Upper bound put on pulls (or on a brick's largest pull) when an LP is asked for a force
distribution that *holds* a brick: far enough below :data:`PULL_LIMIT` that a solution
within HiGHS's absolute bound tolerance (1e-7 N) still counts as holding."""

RESIDUAL_CAP = 0.9
"""Residual columns of a brick that must be held are bounded by ``RESIDUAL_CAP * tol``
(again leaving room for HiGHS's bound tolerance)."""

COST_SCALE = 1e3
"""HiGHS is given the objective times this factor (the same optimal solutions). Unscaled,
the BETA term costs 1e-6 per unit, only 10x HiGHS's dual feasibility tolerance (1e-7), and
HiGHS stopped early: on a 308-brick chair its "optimal" objective was 1.3e-4 (relative) above
the true optimum (IPM and the scaled run agree on it); scaled, the weights are 1e3, 1, 1e-3
and the optimum is resolved (and the solve is ~10 % faster). Objective values reported and
compared are unscaled."""

OBJECTIVE_RTOL = 1e-7
"""A solution is *optimal* for the verdict if its objective is within this relative
distance (plus 1e-12 absolute) of the LP optimum: HiGHS's own optimality tolerance, below
which two objective values cannot be told apart."""


class StabilityError(RuntimeError):
    """The LP solver failed (not: the structure is unstable)."""


def within_optimum(value: float, z_star: float) -> bool:
    """Whether an objective ``value`` counts as optimal for the LP with optimum ``z_star``."""
    return value <= z_star * (1.0 + OBJECTIVE_RTOL) + 1e-12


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


def to_highs_lp(lp: LinearProgram, cost_scale: float = COST_SCALE):
    """``lp`` as a ``highspy.HighsLp`` (costs times ``cost_scale``)."""
    import highspy

    h_lp = highspy.HighsLp()
    h_lp.num_col_ = lp.n_variables
    h_lp.num_row_ = lp.n_constraints
    inf = highspy.kHighsInf
    h_lp.col_cost_ = lp.c * cost_scale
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


class SolveTimeLimit(BaseException):  # noqa: N818 - a BaseException like KeyboardInterrupt: never swallowed
    """The deadline of :func:`solve_deadline` passed during (or before) an LP solve."""


_DEADLINE: list[float] = []


@contextmanager
def solve_deadline(seconds: float | None) -> Iterator[None]:
    """Every LP solve inside the block stops when ``seconds`` (None: no limit) have passed,
    raising :class:`SolveTimeLimit`: HiGHS's own ``time_limit``, since a ``SIGALRM`` timer
    cannot cut a C call (one LP of a few thousand bricks takes a minute). Blocks nest (the
    earliest deadline holds)."""
    if seconds is None:
        yield
        return
    _DEADLINE.append(time.perf_counter() + max(0.0, float(seconds)))
    try:
        yield
    finally:
        _DEADLINE.pop()


def run_status(h, *, fail: bool = True) -> bool | None:
    """Run ``h``; True if it found an optimal solution, False if the LP is infeasible.
    Anything else (a solver failure) raises :class:`StabilityError`, or with ``fail=False``
    returns None. Inside :func:`solve_deadline`, a solve past the deadline raises
    :class:`SolveTimeLimit`."""
    import highspy

    if _DEADLINE:
        left = min(_DEADLINE) - time.perf_counter()
        if left <= 0:
            raise SolveTimeLimit("the deadline passed before the LP solve")
        # HiGHS measures its time_limit against the solver object's run time summed over every
        # run() (one object serves every solve of a model), so the limit is that plus what is left
        h.setOptionValue("time_limit", float(h.getRunTime() + left))
    try:
        h.run()
    finally:
        if _DEADLINE:
            h.setOptionValue("time_limit", float("inf"))
    status = h.getModelStatus()
    if status == highspy.HighsModelStatus.kTimeLimit:
        raise SolveTimeLimit("the deadline passed during the LP solve")
    if status == highspy.HighsModelStatus.kOptimal:
        return True
    if status in (highspy.HighsModelStatus.kInfeasible, highspy.HighsModelStatus.kUnboundedOrInfeasible):
        return False
    if not fail:
        return None
    raise StabilityError(f"HiGHS did not solve the stability LP: {h.modelStatusToString(status)}")


def objective(h) -> float:
    """The (unscaled) objective value of the last solve of ``h``."""
    return float(h.getInfo().objective_function_value) / COST_SCALE


def col_values(h) -> np.ndarray:
    """The column values of the last solve of ``h``."""
    return np.asarray(h.getSolution().col_value)


def simplex(h, *, strategy: int) -> None:
    """Select HiGHS's simplex solver: ``strategy`` 1 dual, 4 primal."""
    h.setOptionValue("solver", "simplex")
    h.setOptionValue("simplex_strategy", strategy)


DUAL, PRIMAL = 1, 4
"""HiGHS ``simplex_strategy`` values."""
