"""The StableLego rule on a HiGHS model: the optimum, and capped re-solves that make every
answer a property of the LP rather than of the optimal vertex a solver returns.

The StableLego verdict reads the pulls of *an* optimal solution, but the optimum is often
not unique (two beams side by side can share a load, or one can take it all). Every answer
here is therefore phrased as a question about the set of optimal solutions, and each such
question is one more LP on the same model, warm-started with dual simplex from the optimal
basis after a change of column bounds only (no rows are added):

* **held together** (:meth:`StableLegoLP.hold`): is there an optimal solution in which the
  bricks of a set are all held (largest pull below ``T``, residuals within ``tol``)? Bound
  those bricks' largest-pull columns by :data:`.highs.PULL_CAP` and their residual columns
  by ``0.9 tol``, re-solve: the answer is yes iff the capped optimum is still the optimum
  (within :data:`.highs.OBJECTIVE_RTOL`).
* **stable**: every brick grounded, and all of them held together.
* **collapse set** (:func:`.lpmodel.greedy_collapse`): in build order, keep each brick
  that can be held together with the bricks kept before it.
* **canonical largest score** (:meth:`StableLegoLP.canonical_max`): the smallest largest
  pull over the optimal solutions, ``t* = min {t : phi(t) = z*}`` where ``phi(t)`` is the
  optimum with every largest pull bounded by ``t`` (convex, piecewise linear,
  non-increasing); found by Newton steps from the left on ``phi`` (each a capped re-solve;
  the slope is the sum of the capped columns' reduced costs), exact at a breakpoint.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .highs import (
    COST_SCALE,
    OBJECTIVE_RTOL,
    PRIMAL,
    PULL_CAP,
    PULL_LIMIT,
    RESIDUAL_CAP,
    StabilityError,
    col_values,
    objective,
    to_highs_lp,
    within_optimum,
)
from .lpmodel import Growing, GrowingLP, greedy_collapse
from .model import ALPHA, N_EQ, BrickArrays, Geometry, build_lp, external_rhs, force_block

CANONICAL_STEPS = 30
"""Most capped re-solves :meth:`StableLegoLP.canonical_max` runs (it needs 1-3 in practice)."""
HOLD_ROUNDS = 6
"""Capped re-solves :meth:`StableLegoLP.hold` tries with growing sets of capped bricks before
it caps them all."""


class StableLegoLP(GrowingLP):
    """The StableLego LP (columns ``r+``, ``r-`` per balance row, a largest
    pull per brick, the forces; rows: balance, one max-pull row per pull)."""

    warm_strategy = PRIMAL
    # a push keeps the old optimum primal feasible but for the new brick's rows, while the
    # new columns usually break dual feasibility: primal simplex needs ~10x fewer iterations

    def __init__(self) -> None:
        super().__init__()
        # HiGHS's primal simplex perturbs the bounds before it starts; after a push that made
        # ~2300 degenerate basic variables infeasible (sum 0.02), and phase 1 took the
        # objective from 1.2 to 22 before phase 2 walked back (869 iterations in all). Without
        # it phase 1 is the one pivot that hangs the new brick on its residual, then phase 2
        # (~350 pivots on a 596-brick chair): 178 -> 111 ms CPU per push.
        self.h.setOptionValue("primal_simplex_bound_perturbation_multiplier", 0.0)
        self.rp0 = self._track(Growing(np.int64))
        """Column of ``r+`` of each brick's first balance row (the others follow)."""
        self.rm0 = self._track(Growing(np.int64))
        self.m_col = self._track(Growing(np.int64))
        """Largest-pull column of each brick."""
        self.pull_col = self._track(Growing(np.int64))
        self.pull_owner = self._track(Growing(np.int64))
        """Brick held down by each pull."""

    # --- building -----------------------------------------------------------------
    def load(self, ba: BrickArrays, index: np.ndarray, loads: Sequence = ()) -> Geometry:
        """Pass the whole LP of a structure at once (the one-shot analysis)."""
        lp = build_lp(ba, index, loads)
        self.h.passModel(to_highs_lp(lp))
        n, P = ba.n, lp.geo.n_pts
        self.n_rows, self.n_cols = lp.n_constraints, lp.n_variables
        self.bal_row.extend(N_EQ * np.arange(n))
        self.rp0.extend(N_EQ * np.arange(n))
        self.rm0.extend(N_EQ * n + N_EQ * np.arange(n))
        self.m_col.extend(2 * N_EQ * n + np.arange(n))
        self.pull_col.extend(lp.block_start + P + np.arange(P))
        self.pull_owner.extend(lp.geo.conn_u[lp.geo.pt_conn])
        return lp.geo

    def add_brick(self, ba: BrickArrays, b: int, geo: Geometry, loads: Sequence = ()) -> None:
        """Append brick ``b`` (the last of ``ba``): its five balance rows, its residual and
        largest-pull columns, the forces of ``geo`` (the connections and side faces it
        creates) and one max-pull row per new pull. ``loads``: point loads on it,
        ``(0, weight_N, x, y)``."""
        r0 = self.add_rows(*(2 * [external_rhs(ba.subset(np.array([b])), loads)[0]]))
        self.bal_row.extend([r0])
        blk = force_block(ba, geo, self.bal_row.view)
        k0 = 2 * N_EQ + 1
        eq = r0 + np.arange(N_EQ)
        c0 = self.add_cols(
            np.concatenate([np.ones(2 * N_EQ), [ALPHA], blk.cost]) * COST_SCALE,
            np.concatenate([np.zeros(k0), blk.lower]),
            np.concatenate([np.full(k0, np.inf), blk.upper]),
            np.concatenate([eq, eq, blk.rows]),
            np.concatenate([np.arange(N_EQ), N_EQ + np.arange(N_EQ), k0 + blk.cols]),
            np.concatenate([np.full(N_EQ, -1.0), np.ones(N_EQ), blk.vals]),
        )
        self.rp0.extend([c0])
        self.rm0.extend([c0 + N_EQ])
        self.m_col.extend([c0 + 2 * N_EQ])
        P = len(blk.pull_cols)
        if P:
            f_cols = c0 + k0 + blk.pull_cols
            m_cols = self.m_col.view[blk.pull_owner]
            idx = np.stack([f_cols, m_cols], axis=1).ravel().astype(np.int32)
            self.add_rows(
                np.full(P, -np.inf),
                np.zeros(P),
                (2 * np.arange(P)).astype(np.int32),
                idx,
                np.tile([1.0, -1.0], P),
            )
            self.pull_col.extend(f_cols)
            self.pull_owner.extend(blk.pull_owner)

    # --- reading solutions --------------------------------------------------------
    def values(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(largest pull, largest |residual|)`` per brick of the solution ``x``. The
        largest pull is read from the pull forces (not from the largest-pull column, which
        at an optimum within tolerance may sit a little above them)."""
        n = self.bal_row.n
        e = np.arange(N_EQ)
        rp, rm = self.rp0.view[:, None] + e, self.rm0.view[:, None] + e
        resid = np.abs(x[rp] - x[rm]).max(axis=1) if n else np.zeros(0)
        pull = np.zeros(n)
        if self.pull_col.n:
            np.maximum.at(pull, self.pull_owner.view, x[self.pull_col.view])
        return np.maximum(pull, 0.0) + 0.0, resid

    @staticmethod
    def held(pull: np.ndarray, resid: np.ndarray, ground: np.ndarray, tol: float) -> np.ndarray:
        """Which bricks a solution holds (the StableLego collapse rule, negated)."""
        return ground & (resid <= tol) & (pull < PULL_LIMIT)

    # --- answers ------------------------------------------------------------------
    def optimum(self) -> tuple[np.ndarray, float]:
        """Solve the LP (cold or warm, see :meth:`GrowingLP.run`): ``(x, z*)``."""
        if not self.run():
            raise StabilityError("HiGHS found the StableLego LP infeasible (it has residual columns)")
        return col_values(self.h), objective(self.h)

    def _capped(self, bricks: np.ndarray, cap: float, tol: float | None, *, duals: bool = False, primal: bool = False):
        """Re-solve with the largest pulls of ``bricks`` bounded by ``cap`` (and, with
        ``tol``, their residuals by ``RESIDUAL_CAP * tol``). Returns ``(z, x, reduced
        costs or None)``, or None if infeasible. The bounds and the basis are restored
        afterwards (HiGHS drops its solution on any change, so it is read first)."""
        h = self.h
        basis = h.getBasis()
        m = self.m_col.view[bricks].astype(np.int32)
        k = len(m)
        h.changeColsBounds(k, m, np.zeros(k), np.full(k, cap))
        r = np.zeros(0, np.int32)
        if tol is not None:
            e = np.arange(N_EQ)
            r = np.concatenate([(self.rp0.view[bricks, None] + e).ravel(), (self.rm0.view[bricks, None] + e).ravel()])
            r = r.astype(np.int32)
            h.changeColsBounds(len(r), r, np.zeros(len(r)), np.full(len(r), RESIDUAL_CAP * tol))
        try:
            if not (self.run_primal() if primal else self.run_dual()):
                return None
            sol = h.getSolution()
            rc = np.asarray(sol.col_dual) if duals else None
            return objective(h), np.asarray(sol.col_value), rc
        finally:
            h.changeColsBounds(k, m, np.zeros(k), np.full(k, self.inf))
            if len(r):
                h.changeColsBounds(len(r), r, np.zeros(len(r)), np.full(len(r), self.inf))
            h.setBasis(basis)

    def hold(self, keep: np.ndarray, z_star: float, ground: np.ndarray, tol: float, held: np.ndarray | None = None):
        """An optimal solution holding every brick of ``keep`` together: ``(held, (pull,
        resid))``, or None if there is none.

        ``held``: the bricks an optimal solution at hand holds. Then only the ``keep`` bricks it
        does not hold are capped first; if the capped optimum is above the optimum the answer
        is no (capping more could only raise it), if its solution keeps every ``keep`` brick
        within the caps the answer is yes (it is optimal, and capping every brick would find
        it), else the bricks outside the caps are capped too and the LP re-solved (at most :data:`HOLD_ROUNDS` times, then all of them:
        the question without ``held``). A few capped columns are a small change of the optimal
        basis where capping every brick is a large one; these re-solves use primal simplex (a
        capped pull leaves the basis primal infeasible in a few columns; on the big chair's lazy
        episode one such re-solve took 0.5-1.1 s against 1.2-1.7 s by dual simplex)."""
        if not keep.any():
            return None
        bricks = np.flatnonzero(keep)
        capped = bricks if held is None else bricks[~held[bricks]]
        for _ in range(HOLD_ROUNDS if len(capped) < len(bricks) else 1):
            found = self._capped(capped, PULL_CAP, tol, primal=held is not None)
            if found is None or not within_optimum(found[0], z_star):
                return None
            pull, resid = self.values(found[1])
            # inside the box capping every brick would impose: then capping them all answers yes too
            inside = ground & (pull <= PULL_CAP) & (resid <= RESIDUAL_CAP * tol)
            if inside[bricks].all() or len(capped) == len(bricks):
                return self.held(pull, resid, ground, tol) | keep, (pull, resid)
            capped = np.union1d(capped, bricks[~inside[bricks]])
        return self.hold(keep, z_star, ground, tol)

    def settle(self, x: np.ndarray, z_star: float, ground: np.ndarray, tol: float):
        """The verdict from the optimal solution ``x``: ``(stable, (pull, resid))`` with the
        values of a solution that holds every brick when stable (``x`` if it does)."""
        pull, resid = self.values(x)
        held = self.held(pull, resid, ground, tol)
        if held.all():
            return True, (pull, resid)
        if not ground.all():
            return False, (pull, resid)
        found = self.hold(ground, z_star, ground, tol, held)
        if found is None:
            return False, (pull, resid)
        return True, found[1]

    def collapse(self, x: np.ndarray, z_star: float, ground: np.ndarray, tol: float):
        """Canonical collapse set and the values of the solution holding the rest."""
        pull, resid = self.values(x)
        held = self.held(pull, resid, ground, tol)
        return greedy_collapse(ground, held, (pull, resid), lambda keep: self.hold(keep, z_star, ground, tol))

    def holds_outside(
        self, x: np.ndarray, z_star: float, ground: np.ndarray, tol: float, allowed: np.ndarray
    ) -> bool:
        """Whether some optimal solution holds every brick that is not ``allowed`` to
        collapse (False at once if one of them floats)."""
        must = ~allowed
        if (must & ~ground).any():
            return False
        pull, resid = self.values(x)
        held = self.held(pull, resid, ground, tol)
        if held[must].all():
            return True
        return self.hold(must, z_star, ground, tol, held) is not None

    def canonical_max(self, x: np.ndarray, z_star: float, ground: np.ndarray) -> tuple[float, tuple]:
        """``t*``, the smallest largest pull over the optimal solutions (grounded bricks),
        and the values of a solution attaining it (to the LP's tolerance). See the module
        docstring."""
        best = self.values(x)
        bricks = np.flatnonzero(ground)
        m0 = float(best[0][bricks].max()) if len(bricks) else 0.0
        if m0 <= 0.0:
            return 0.0, best
        goal = z_star * (1.0 + 0.5 * OBJECTIVE_RTOL) + 0.5e-12
        hi, lo = m0, None
        t = m0 * (1.0 - 1e-6)
        for _ in range(CANONICAL_STEPS):
            z, xs, rc = self._capped(bricks, t, None, duals=True)  # never infeasible: residuals are free
            if within_optimum(z, z_star):
                hi, best = t, self.values(xs)
                if lo is not None or t == 0.0:
                    break  # a Newton step from the left reached phi's last piece: t is t*
                t = 0.0 if t < 1e-3 * m0 else 0.5 * t  # t* lies further left
                continue
            lo = t
            # capped columns at their upper bound have reduced cost <= 0; their sum is phi'(t)
            slope = -float(np.minimum(rc[self.m_col.view[bricks]], 0.0).sum()) / COST_SCALE
            t_next = lo + (z - goal) / slope if slope > 0.0 else 0.5 * (lo + hi)
            if t_next >= hi or t_next <= lo:
                break  # t* is hi to the LP's tolerance
            t = t_next
        return hi, best

