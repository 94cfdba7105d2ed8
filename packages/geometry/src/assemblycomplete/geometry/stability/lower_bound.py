"""The lower-bound rule: stable if *some* equilibrium keeps every pull below ``T``.

This is the static (lower-bound) theorem of limit analysis applied to the StableLego force
model: the same contact points, knob presses, side faces and balance rows, but instead of
reading the pulls of the StableLego optimum it asks whether any force distribution balances
every brick exactly with every pull below the limit. It is a separately named rule
(``rule="lower_bound"``), not a replacement of the StableLego verdict: whenever StableLego's
optimum holds, that optimum is such an equilibrium (lower-bound stable includes StableLego
stable), but an equilibrium can exist where the StableLego optimum concentrates pulls on
one brick (the converse fails).

The LP is a feasibility problem and much smaller than StableLego's: the support ``n >= 0``
and the pull ``0 <= f <= PULL_CAP`` of every contact point (the limit is a column bound),
the two knob presses per connection, one compression-only force per side face, and only the
five balance rows per brick (equalities; no residual, largest-pull or max-pull rows, zero
objective). New columns start at zero (a single free column ``v = n - f`` bounded below
would start at its bound, i.e. pulling at the limit). A push appends its rows and columns and re-solves with dual
simplex from the previous basis: with a zero objective every basis is dual feasible, and
only the new brick's rows start violated.
"""

from __future__ import annotations

import time

import numpy as np

from .highs import DUAL, PRIMAL, PULL_CAP, PULL_LIMIT, StabilityError, col_values
from .lpmodel import ITERATIONS_UNLIMITED, Growing, GrowingLP, greedy_collapse
from .model import N_EQ, T_LIMIT, BrickArrays, Geometry, external_rhs, force_block, geometry

MIN_MAX_ATOL = 1e-3 * T_LIMIT
"""Precision of :meth:`LowerBoundLP.min_max` (a score to 1e-3: each bisection step is an LP
solve, ~10 in all)."""
MIN_MAX_STEPS = 40


class LowerBoundLP(GrowingLP):
    """The lower-bound feasibility LP (see the module docstring)."""

    warm_strategy = DUAL
    pull_cap = PULL_CAP
    """Upper bound of every pull column (the rule's limit)."""
    row_slack = 0.0
    """Each balance row holds within this of its right-hand side (0: equalities)."""

    def __init__(self) -> None:
        super().__init__()
        # zero objective: HiGHS's dual simplex would perturb the costs (to fight dual
        # degeneracy) and so solve a random-cost LP; without perturbation a push onto a
        # 588-brick chair takes 3-7 iterations instead of thousands
        self.h.setOptionValue("dual_simplex_cost_perturbation_multiplier", 0.0)
        self.rhs = self._track(Growing(np.float64))
        """Right-hand side of every row (five per brick, in brick order)."""
        self.f_col = self._track(Growing(np.int64))
        """Pull column of each contact point."""
        self.f_owner = self._track(Growing(np.int64))
        """Upper brick of each contact point (the brick its pull holds down)."""
        self.side_col = self._track(Growing(np.int64))
        self.side_a = self._track(Growing(np.int64))
        self.side_b = self._track(Growing(np.int64))

    # --- building -----------------------------------------------------------------
    def _add_columns(self, ba: BrickArrays, geo: Geometry, bal_row: np.ndarray) -> None:
        blk = force_block(ba, geo, bal_row)
        P, C = geo.n_pts, geo.n_conn
        upper = blk.upper.copy()
        upper[P : 2 * P] = self.pull_cap  # pulls below the limit
        c0 = self.add_cols(np.zeros(blk.n_cols), blk.lower, upper, blk.rows, blk.cols, blk.vals)
        self.f_col.extend(c0 + P + np.arange(P))
        self.f_owner.extend(geo.conn_u[geo.pt_conn])
        self.side_col.extend(c0 + 2 * P + 2 * C + np.arange(geo.n_side))
        self.side_a.extend(geo.side_a)
        self.side_b.extend(geo.side_b)

    def load(self, ba: BrickArrays, index: np.ndarray, loads=()) -> Geometry:
        """Add a whole structure at once (the one-shot analysis)."""
        rhs = external_rhs(ba, loads).ravel()
        self.add_rows(rhs - self.row_slack, rhs + self.row_slack)
        self.rhs.extend(rhs)
        self.bal_row.extend(N_EQ * np.arange(ba.n))
        geo = geometry(ba, index)
        self._add_columns(ba, geo, self.bal_row.view)
        return geo

    def add_brick(self, ba: BrickArrays, b: int, geo: Geometry, loads=()) -> None:
        """Append brick ``b`` (the last of ``ba``) and the forces of ``geo``; ``loads`` as for
        :meth:`.StableLegoLP.add_brick`."""
        rhs = external_rhs(ba.subset(np.array([b])), loads)[0]
        r0 = self.add_rows(rhs - self.row_slack, rhs + self.row_slack)
        self.rhs.extend(rhs)
        self.bal_row.extend([r0])
        self._add_columns(ba, geo, self.bal_row.view)

    # --- answers ------------------------------------------------------------------
    def values(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(largest pull, residual)`` per brick of the equilibrium ``x`` (residual 0: the
        rows are equalities, held to HiGHS's tolerance)."""
        n = self.bal_row.n
        pull = np.zeros(n)
        if self.f_col.n:
            np.maximum.at(pull, self.f_owner.view, x[self.f_col.view])
        return np.maximum(pull, 0.0) + 0.0, np.zeros(n)

    @staticmethod
    def held(pull: np.ndarray, resid: np.ndarray, ground: np.ndarray, tol: float) -> np.ndarray:
        return ground & (pull < PULL_LIMIT)

    def equilibrium(
        self,
        uncapped: np.ndarray | None = None,
        removed: np.ndarray | None = None,
        cap: float | None = None,
        *,
        steepest: bool = False,
    ):
        """An equilibrium (column values) with every pull of a brick not in ``uncapped``
        below the limit, the bricks of ``removed`` taken out (their rows dropped, their side
        faces with other bricks unloaded); None if there is none. ``cap`` replaces the pull
        limit of every point. Without arguments this is the verdict's LP, solved warm from
        the previous basis; with them the bounds are changed for this solve only (and the
        basis restored)."""
        h = self.h
        if self.n_cols == 0:  # no forces at all: only a structure with nothing left to hold balances
            nothing = self.bal_row.n == 0 or (removed is not None and removed.all())
            return np.zeros(0) if nothing else None
        changed = []
        if cap is not None:
            cols = self.f_col.view.astype(np.int32)
            h.changeColsBounds(len(cols), cols, np.zeros(len(cols)), np.full(len(cols), cap))
            changed.append(("cols", cols, np.zeros(len(cols)), np.full(len(cols), self.pull_cap)))
        if uncapped is not None and uncapped.any():
            pts = np.flatnonzero(uncapped[self.f_owner.view])
            cols = self.f_col.view[pts].astype(np.int32)
            h.changeColsBounds(len(cols), cols, np.zeros(len(cols)), np.full(len(cols), self.inf))
            changed.append(("cols", cols, np.zeros(len(cols)), np.full(len(cols), self.pull_cap)))
        if removed is not None and removed.any():
            rows = (self.bal_row.view[removed][:, None] + np.arange(N_EQ)).ravel().astype(np.int32)
            h.changeRowsBounds(len(rows), rows, np.full(len(rows), -self.inf), np.full(len(rows), self.inf))
            rhs = self.rhs.view[rows]
            changed.append(("rows", rows, rhs - self.row_slack, rhs + self.row_slack))
            a, b = removed[self.side_a.view], removed[self.side_b.view]
            cut = self.side_col.view[a != b].astype(np.int32)
            if len(cut):
                h.changeColsBounds(len(cut), cut, np.zeros(len(cut)), np.zeros(len(cut)))
                changed.append(("cols", cut, np.zeros(len(cut)), np.full(len(cut), self.inf)))
        basis = h.getBasis() if changed else None
        try:
            ok = self.run_dual(steepest=True) if steepest and self.rows_solved else self.run()
            return col_values(h) if ok else None
        finally:
            for kind, idx, lo, hi in changed:
                if kind == "cols":
                    h.changeColsBounds(len(idx), idx, lo, hi)
                else:
                    h.changeRowsBounds(len(idx), idx, lo, hi)
            if basis is not None and basis.valid:
                h.setBasis(basis)

    def settle(self, ground: np.ndarray, tol: float, *, read: bool = False):
        """``(stable, (pull, resid) or None)``: floating bricks collapse without a solve; the
        equilibrium is read only with ``read`` (the verdict does not need it)."""
        if not ground.all():
            return False, None
        ok = self.feasible()
        return ok, (self.values(col_values(self.h)) if ok and read else None)

    def feasible(self) -> bool:
        """The verdict's LP (every pull capped), solved warm; True if it has a solution."""
        if self.n_cols == 0:
            return self.bal_row.n == 0
        return self.run()

    def collapse(self, ground: np.ndarray, tol: float):
        """Canonical collapse set (see :func:`.lpmodel.greedy_collapse`) and the values of
        an equilibrium holding the rest."""
        floating = ~ground
        everything = np.ones(len(ground), dtype=bool)
        x0 = self.equilibrium(uncapped=everything, removed=floating, steepest=True)
        if x0 is None:  # cannot happen: with unbounded pulls every grounded brick balances
            raise StabilityError("HiGHS found no equilibrium even with unbounded pulls")
        pull, resid = self.values(x0)

        def hold(keep: np.ndarray):
            x = self.equilibrium(uncapped=~keep, removed=floating, steepest=True)
            if x is None:
                return None
            p, r = self.values(x)
            return self.held(p, r, ground, tol) | keep, (p, r)

        return greedy_collapse(ground, self.held(pull, resid, ground, tol), (pull, resid), hold)

    def min_max(self, values: tuple) -> tuple[float, tuple]:
        """The smallest largest pull over all equilibria, ``t*`` (to :data:`MIN_MAX_ATOL`),
        and the values of an equilibrium within it; ``values`` are those of one that holds.
        Bisection on a uniform pull limit, each step a warm dual-simplex re-solve; the upper
        end moves down to the largest pull of each equilibrium found."""
        best = values
        hi, lo = float(values[0].max()) if len(values[0]) else 0.0, 0.0
        for _ in range(MIN_MAX_STEPS):
            if hi - lo <= MIN_MAX_ATOL:
                break
            t = 0.5 * (lo + hi)
            x = self.equilibrium(cap=t, steepest=True)
            if x is None:
                lo = t
            else:
                best = self.values(x)
                hi = min(t, float(best[0].max()))
        return hi, best

    def holds_outside(self, ground: np.ndarray, allowed: np.ndarray) -> bool:
        """Whether some equilibrium holds every brick not ``allowed`` to collapse."""
        if (~allowed & ~ground).any():
            return False
        return self.equilibrium(uncapped=allowed, removed=~ground) is not None


NECESSARY_PULL_RTOL = 1e-6
"""The necessary test's pull limit lies this far (relative) above ``T``: ten times HiGHS's
tolerances above the StableLego rule's own limit, so that no solution the rule counts as
holding is cut off by a solver tolerance."""
NECESSARY_ROW_SLACK = 2.0
"""The necessary test's balance rows hold within this many residual tolerances."""
NECESSARY_ITERATIONS = 2000
"""Simplex iterations the necessary test may take before it gives no answer. Its solves take
about 100 pivots (median) on the big chair's candidates, but HiGHS stalled on one of them (a
warm re-solve of the feasibility LP that had not ended after two minutes, with primal and with
dual simplex); a stalled test costs at most this many pivots and the StableLego LP decides."""
NECESSARY_COLD_ITERATIONS = 20000
"""Simplex iterations the necessary test's solve from scratch may take before it gives no
answer. With Devex pricing (:attr:`NecessaryLP.cold_dual_pricing`) a 179-brick tree's test
took 1364; with the steepest edge that HiGHS chooses by default it had not ended after 50 000
(a stall: two minutes for one test)."""


class NecessaryLP(LowerBoundLP):
    """The necessary test of the StableLego verdict: the lower-bound LP with every balance row
    within ``2 tol`` of its right-hand side and every pull at most ``T (1 + 1e-6)``.

    A solution that the StableLego rule counts as holding every brick (each residual within
    ``tol``, each pull below ``T (1 - 1e-7)``) satisfies these rows and bounds with room to
    spare, so where this LP is infeasible no optimal StableLego solution holds every brick:
    the structure collapses under the StableLego rule without its LP being solved. The
    converse does not hold (a feasible test proves nothing), and the test is never a verdict
    of its own."""

    pull_cap = T_LIMIT * (1.0 + NECESSARY_PULL_RTOL)
    warm_strategy = PRIMAL
    cold_dual_pricing = 1  # Devex: the default steepest edge stalls on some infeasible tests
    # the candidates the test is asked about mostly collapse, and proving that by dual simplex
    # from the previous basis took ~3x the pivots: on the big chair's candidates at its first
    # refusal (354 bricks, 40 candidates) Devex dual 112 ms median (380 pivots), dual steepest
    # edge 51 ms, primal 37 ms (104 pivots), against 152 ms for StableLego's own check

    def __init__(self, tol: float) -> None:
        self.row_slack = NECESSARY_ROW_SLACK * float(tol)
        super().__init__()

    def refutes(self) -> bool:
        """True if HiGHS proves the test's LP infeasible: from scratch when the model is mostly
        new (as :meth:`.GrowingLP.run`; within :data:`NECESSARY_COLD_ITERATIONS` simplex
        iterations), else warm from the previous basis within :data:`NECESSARY_ITERATIONS`.
        False if it is feasible or the limit is reached first (no answer: the rule's LP
        decides)."""
        if self.n_cols == 0:
            return self.bal_row.n > 0
        h = self.h
        cold = self.n_rows > 2 * self.rows_solved + 50
        h.setOptionValue("simplex_iteration_limit", NECESSARY_COLD_ITERATIONS if cold else NECESSARY_ITERATIONS)
        t0 = time.perf_counter()
        self.solves += 1
        try:
            found = self._attempt(DUAL if cold else self.warm_strategy, cold)
        finally:
            h.setOptionValue("simplex_iteration_limit", ITERATIONS_UNLIMITED)
            self.solve_seconds += time.perf_counter() - t0
        if found is not None or cold:  # (a capped cold solve: later tests start warm from where it stopped)
            self.rows_solved = self.n_rows
        return found is False
