"""A HiGHS model of a stability LP that grows brick by brick and shrinks back.

:class:`GrowingLP` holds one ``highspy.Highs`` model whose rows and columns are appended per
brick (the last brick's rows and columns are always the last ones, so taking it back is a
deletion at the end), the bookkeeping arrays that say which column is which, and the solve
policy (cold solves with presolve and dual simplex, warm re-solves from the previous basis).
The two verdict rules build on it: :mod:`.stablelego` and :mod:`.lower_bound`.

:func:`greedy_collapse` is the canonical collapse set both rules report for a structure
that does not stand (see its docstring).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .highs import DUAL, PRIMAL, StabilityError, new_highs, run_status, simplex


class Growing:
    """A 1-D numpy array with amortised O(1) append and truncate."""

    def __init__(self, dtype, capacity: int = 256) -> None:
        self.buf = np.empty(capacity, dtype=dtype)
        self.n = 0

    def extend(self, values) -> None:
        values = np.asarray(values)
        k = len(values)
        if self.n + k > len(self.buf):
            new = np.empty(max(2 * len(self.buf), self.n + k), dtype=self.buf.dtype)
            new[: self.n] = self.buf[: self.n]
            self.buf = new
        self.buf[self.n : self.n + k] = values
        self.n += k

    def truncate(self, n: int) -> None:
        self.n = n

    @property
    def view(self) -> np.ndarray:
        return self.buf[: self.n]


def csc_parts(cols: np.ndarray, rows: np.ndarray, vals: np.ndarray, n_cols: int):
    """``(starts, indices, values)`` of the columns ``0..n_cols-1`` given as triplets."""
    order = np.argsort(cols, kind="stable")
    counts = np.bincount(cols, minlength=n_cols)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int32)
    return starts, rows[order].astype(np.int32), vals[order]


WARM_DUAL_PRICING = 1
"""Dual simplex pricing of warm re-solves: Devex. HiGHS's default (dual steepest edge)
recomputes its edge weights from scratch after any change of the model, one solve with the
basis per row (measured: 60 of the 64 ms of a 3-iteration re-solve after a push onto a
588-brick chair, lower-bound LP); Devex starts from unit weights."""


WARM_ITERATIONS = 10000
"""Simplex iterations a warm re-solve (:meth:`GrowingLP.run`, :meth:`GrowingLP.run_dual`) may
take before it is given up and the model is solved from scratch instead (the same LP, so the
same optimum and status). A warm re-solve after a push or a capped re-solve takes a few to a
few hundred pivots; on a 163-brick tree cut that does not stand, a capped dual re-solve of the
StableLego LP (4882 rows) stalled: 316 302 Devex pivots in 53 s without an end, where the solve
from scratch (interior point and crossover) takes 0.5 s."""
ITERATIONS_UNLIMITED = 2**31 - 1
"""HiGHS's default ``simplex_iteration_limit``."""


IPM_MIN_ROWS = 4000
"""Smallest cold model that :attr:`GrowingLP.cold_ipm` sends to the interior point method.
Measured in one run (dual simplex vs IPM + crossover, cold, presolve): 858-brick chair 50.6
vs 25.5 s, 642-brick table 30.5 vs 15.7 s, 547-brick shelf 27.1 vs 12.1 s; the other way
round on a block that stands in compression (848 bricks: 1.85 vs 10.9 s), which the
certificate answers without an LP."""


class GrowingLP:
    """Rows and columns appended at the end, deleted back to a :meth:`mark`.

    Subclasses register their bookkeeping arrays with :meth:`_track` so that
    :meth:`truncate` cuts them back together with the model."""

    cold_dual_pricing = -1
    """HiGHS ``simplex_dual_edge_weight_strategy`` of a cold solve (-1: HiGHS chooses)."""

    warm_strategy = DUAL
    """Simplex strategy of a warm re-solve after a push (subclasses choose)."""

    def __init__(self) -> None:
        self.h = new_highs()
        self.h.setOptionValue("presolve", "off")
        self.h.setOptionValue("simplex_dual_edge_weight_strategy", WARM_DUAL_PRICING)
        simplex(self.h, strategy=self.warm_strategy)
        self.inf = float(self.h.getInfinity())
        self.n_rows = 0
        self.n_cols = 0
        self._tracked: list[Growing] = []
        self.bal_row = self._track(Growing(np.int64))
        """First of the five balance rows of each brick."""
        self.rows_solved = 0
        """Rows of the model at its last solve (how much a re-solve can reuse)."""
        self.solves = 0
        """LP solves run (each capped re-solve counts)."""
        self.cold_ipm = False
        """Solve a cold model of at least :data:`IPM_MIN_ROWS` rows with HiGHS's interior
        point method and crossover instead of dual simplex (set for structures the
        compression certificate could not prove: clutch LPs, where it is ~2x faster)."""
        self.solve_seconds = 0.0

    def _track(self, g: Growing) -> Growing:
        self._tracked.append(g)
        return g

    # --- growth -------------------------------------------------------------------
    def mark(self) -> tuple:
        return (self.n_rows, self.n_cols, tuple(g.n for g in self._tracked))

    def truncate(self, mark: tuple) -> None:
        rows0, cols0, lengths = mark
        h = self.h
        if self.n_rows > rows0:
            h.deleteRows(self.n_rows - rows0, np.arange(rows0, self.n_rows, dtype=np.int32))
        if self.n_cols > cols0:
            h.deleteCols(self.n_cols - cols0, np.arange(cols0, self.n_cols, dtype=np.int32))
        self.n_rows, self.n_cols = rows0, cols0
        for g, n in zip(self._tracked, lengths):
            g.truncate(n)

    def add_rows(self, lower: np.ndarray, upper: np.ndarray, starts=None, index=None, value=None) -> int:
        """Append rows (entries optional); returns the index of the first."""
        k = len(lower)
        r0 = self.n_rows
        if k:
            if starts is None:
                starts = np.zeros(k, np.int32)
                index = np.zeros(0, np.int32)
                value = np.zeros(0)
            self.h.addRows(
                k,
                np.maximum(lower, -self.inf),
                np.minimum(upper, self.inf),
                len(index),
                starts,
                index,
                value,
            )
            self.n_rows += k
        return r0

    def add_cols(self, cost, lower, upper, rows, local_cols, vals) -> int:
        """Append ``len(cost)`` columns whose entries are ``(rows, local_cols, vals)``
        triplets (``local_cols`` counted from the first new column); returns its index."""
        k = len(cost)
        c0 = self.n_cols
        if k:
            starts, idx, val = csc_parts(np.asarray(local_cols), np.asarray(rows), np.asarray(vals), k)
            self.h.addCols(
                k,
                np.asarray(cost, dtype=np.float64),
                np.maximum(lower, -self.inf),
                np.minimum(upper, self.inf),
                len(idx),
                starts,
                idx,
                val,
            )
            self.n_cols += k
        return c0

    # --- solving ------------------------------------------------------------------
    def run(self) -> bool:
        """Solve the model as it is: from scratch (presolve, dual simplex) when it is mostly
        new since the last solve (more than twice the rows, plus 50), else from the previous
        basis with :attr:`warm_strategy`. True if optimal, False if infeasible."""
        cold = self.n_rows > 2 * self.rows_solved + 50
        ok = self._timed(self.warm_strategy, cold)
        self.rows_solved = self.n_rows
        return ok

    def run_dual(self, *, steepest: bool = False) -> bool:
        """Re-solve from the current basis with dual simplex (after bound changes, which
        keep the basis dual feasible). ``steepest``: dual steepest-edge pricing, worth its
        set-up (one basis solve per row) when many bounds changed and the re-solve is long.
        True if optimal, False if infeasible."""
        if not steepest:
            return self._timed(DUAL, False)
        self.h.setOptionValue("simplex_dual_edge_weight_strategy", 2)
        try:
            return self._timed(DUAL, False)
        finally:
            self.h.setOptionValue("simplex_dual_edge_weight_strategy", WARM_DUAL_PRICING)

    def run_primal(self) -> bool:
        """Re-solve from the current basis with primal simplex (after bound changes that make
        the basis primal infeasible in a few columns: fewer pivots than dual simplex on the
        degenerate StableLego LP). True if optimal, False if infeasible."""
        return self._timed(PRIMAL, False)

    def _timed(self, strategy: int, cold: bool) -> bool:
        t0 = time.perf_counter()
        self.solves += 1
        try:
            ok = None if cold else self._warm_attempt(strategy)
            if ok is None:  # cold, or a warm re-solve that HiGHS gave up on: from scratch
                ok = self._attempt(DUAL, True)
            if ok is None:
                raise StabilityError(
                    f"HiGHS did not solve the stability LP: {self.h.modelStatusToString(self.h.getModelStatus())}"
                )
            return ok
        finally:
            self.solve_seconds += time.perf_counter() - t0

    def _warm_attempt(self, strategy: int) -> bool | None:
        """A re-solve from the current basis within :data:`WARM_ITERATIONS` simplex
        iterations; None if HiGHS gave up or the limit was reached (no answer)."""
        self.h.setOptionValue("simplex_iteration_limit", WARM_ITERATIONS)
        try:
            return self._attempt(strategy, False)
        finally:
            self.h.setOptionValue("simplex_iteration_limit", ITERATIONS_UNLIMITED)

    def _attempt(self, strategy: int, cold: bool) -> bool | None:
        h = self.h
        if cold:
            h.clearSolver()
            h.setOptionValue("presolve", "on")
            h.setOptionValue("simplex_dual_edge_weight_strategy", self.cold_dual_pricing)
        simplex(h, strategy=strategy)
        if cold and self.cold_ipm and self.n_rows >= IPM_MIN_ROWS:
            h.setOptionValue("solver", "ipm")  # with crossover: an optimal basis for what follows
        try:
            return run_status(h, fail=False)
        finally:
            if cold:
                h.setOptionValue("presolve", "off")
                h.setOptionValue("simplex_dual_edge_weight_strategy", WARM_DUAL_PRICING)
            simplex(h, strategy=self.warm_strategy)


def greedy_collapse(
    ground: np.ndarray,
    held: np.ndarray,
    values,
    hold: Callable[[np.ndarray], tuple | None],
):
    """The canonical set of collapsing bricks of a structure that does not stand.

    ``held`` marks the bricks a first solution (``values``) holds; ``hold(mask)`` returns
    ``(held, values)`` of a solution that holds every brick of ``mask`` (together), or None
    if there is none. Going through the bricks in build order, a grounded brick is kept
    (it is held) if it can be held together with every brick kept before it, otherwise it
    collapses; floating bricks always collapse. The answer depends only on the LP and the
    build order, not on which solution a solver returns: every step is a yes/no question
    about the LP. The bricks that do not collapse are held together by the solution returned
    (``values``), so "nothing collapses but these" is itself true of the structure.
    Returns ``(collapses, values)``; one LP per brick the current solution does not hold."""
    collapses = ~ground
    keep = np.zeros(len(ground), dtype=bool)
    held = held.copy()
    for b in np.flatnonzero(ground):
        keep[b] = True
        if held[b]:
            continue
        found = hold(keep)
        if found is None:
            keep[b] = False
            collapses[b] = True
        else:
            held, values = found
    return collapses, values
