"""Incremental stability for the action mask: one brick more (or less), "still stable?".

:class:`IncrementalStability` keeps one HiGHS model of the whole structure. ``push(brick)``
appends the brick's rows and columns (its five balance rows, its residual and max-pull
columns, the forces of the connections and side faces it creates, one max-pull row per new
pull) and, when no shortcut answers, re-solves with primal simplex from the previous basis;
``pop()`` deletes exactly those rows and columns again (they are the last ones) and
restores the basis and the verdict saved before the push. The LP after any sequence of
pushes and pops is the LP of the current bricks (up to the order of rows and columns), and
a pull collapse is confirmed by the second stage of :func:`.solve.second_stage` (does any
optimal solution hold?), so the verdict is that of a fresh one-shot solve. ``extend(bricks)``
(and the constructor) add bricks without solving; the verdict is solved for when asked, from
scratch with dual simplex when the model is mostly new, else warm with primal simplex.

Shortcuts, each of which skips a solve whose answer is already known:

* **Floating bricks.** A brick with no path of vertical connections to the ground
  collapses by definition (:mod:`.solve`); if any brick floats after a push the structure is
  unstable and no LP is solved (the rows and columns are still added, so a later solve
  sees the complete model).
* **Isolated bricks.** A brick on the ground with no brick on it, under it or beside it is an
  independent block of the LP whose optimum is zero (its supports carry its weight, no pull,
  no residual); the optimum of the rest is unchanged, so the verdict is the previous one.
* **Compression certificate** (:mod:`.certificate`). If a pull-free, residual-free force
  distribution is found, the optimum is 0 and every optimal solution is pull-free: stable,
  all scores 0, no LP.
* **Pop.** After ``pop`` the model is the one before the matching ``push``: its saved
  verdict and basis are restored without solving.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..assembly import DEFAULT_GRID, Assembly, Brick
from ..bricks import BY_NAME
from .certificate import compression_certificate
from .model import (
    ALPHA,
    N_EQ,
    BrickArrays,
    Geometry,
    contact_points,
    external_rhs,
    force_block,
    geometry_of_new,
    grounded_bricks,
)
from .solve import (
    COST_SCALE,
    PULL_LIMIT,
    RESIDUAL_TOL,
    StabilityResult,
    make_result,
    needs_second_stage,
    new_highs,
    objective,
    run_checked,
    second_stage,
    verdict,
)


@dataclass
class _Frame:
    rows0: int
    cols0: int
    basis: object | None
    state: tuple | None
    verdict: bool | None
    n_conn: int


class _Growing:
    """A 1-D numpy array with amortised O(1) append and truncate."""

    def __init__(self, dtype, capacity: int = 256) -> None:
        self.buf = np.empty(capacity, dtype=dtype)
        self.n = 0

    def extend(self, values: np.ndarray) -> None:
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


class IncrementalStability:
    """Stability of a structure built brick by brick, exact at every step."""

    def __init__(
        self,
        grid_size: Iterable[int] = DEFAULT_GRID,
        bricks: Iterable[Brick] = (),
        *,
        tol: float = RESIDUAL_TOL,
    ) -> None:
        self.tol = tol
        self._asm = Assembly(grid_size)
        self._h = new_highs()
        self._h.setOptionValue("presolve", "off")
        self._h.setOptionValue("solver", "simplex")
        # primal simplex: a push keeps the old optimum primal feasible but for the new brick's
        # rows, while the new columns usually break dual feasibility (measured: ~10x fewer
        # iterations than dual simplex when re-solving after a push)
        self._h.setOptionValue("simplex_strategy", 4)
        self._rows_solved = 0
        """Rows of the model at the last solve (how much a re-solve can reuse)."""
        self._inf = float(self._h.getInfinity())
        self._fields = {f: _Growing(np.int64) for f in ("x", "y", "z", "sx", "sy")}
        self._mass = _Growing(np.float64)
        self._bal_row = _Growing(np.int64)
        self._res_col = _Growing(np.int64)
        self._m_col = _Growing(np.int64)
        self._cost = _Growing(np.float64)
        self._conn_u = _Growing(np.int64)
        self._conn_l = _Growing(np.int64)
        self._conn_x = _Growing(np.int64)
        self._conn_y = _Growing(np.int64)
        self.certificates = 0
        """How many verdicts the compression certificate proved without a solve."""
        self._frames: list[_Frame] = []
        self._n_rows = 0
        self._n_cols = 0
        self._state: tuple | None = (np.zeros(0), np.zeros(0), np.zeros(0, bool))
        """(largest pull, largest residual, grounded) per brick, None until solved."""
        self._verdict: bool | None = True
        """Stable?, None until known."""
        self.solves = 0
        """How many LP solves were run."""
        self.shortcuts = 0
        """How many verdicts a shortcut gave without a solve."""
        self.solve_seconds = 0.0
        self.extend(bricks)

    # --- public API ---------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._asm)

    @property
    def bricks(self) -> tuple[Brick, ...]:
        return self._asm.bricks

    @property
    def assembly(self) -> Assembly:
        """A copy of the current structure."""
        return self._asm.copy()

    @property
    def stable(self) -> bool:
        """True if no brick collapses."""
        if self._verdict is None:
            self._solve()
            self._verdict = not bool(self._collapses().any())
        return self._verdict

    def push(self, brick: Brick) -> bool:
        """Add ``brick`` (AssemblyError if it does not fit) and return whether the structure
        is still stable."""
        self._add(brick)
        return self.stable

    def extend(self, bricks: Iterable[Brick]) -> None:
        """Add several bricks (AssemblyError naming the first that does not fit; the ones
        before it stay). Nothing is solved until a verdict is asked for: loading a structure
        costs one LP solve (if no shortcut answers), not one per brick. ``pop`` still takes
        them back one at a time."""
        for b in bricks:
            self._add(b)

    def pop(self) -> Brick:
        """Take the last brick back; the model and verdict are those before its push."""
        if not self._frames:
            raise IndexError("pop from an empty structure")
        fr = self._frames.pop()
        h = self._h
        if self._n_rows > fr.rows0:
            rows = np.arange(fr.rows0, self._n_rows, dtype=np.int32)
            h.deleteRows(len(rows), rows)
        if self._n_cols > fr.cols0:
            cols = np.arange(fr.cols0, self._n_cols, dtype=np.int32)
            h.deleteCols(len(cols), cols)
        self._n_rows, self._n_cols = fr.rows0, fr.cols0
        if fr.basis is not None:
            h.setBasis(fr.basis)
        self._state = fr.state
        self._verdict = fr.verdict
        for g in (*self._fields.values(), self._mass, self._bal_row, self._res_col, self._m_col):
            g.truncate(g.n - 1)
        self._cost.truncate(fr.cols0)
        for g in (self._conn_u, self._conn_l, self._conn_x, self._conn_y):
            g.truncate(fr.n_conn)
        return self._asm.pop()

    def would_be_stable(self, brick: Brick) -> bool:
        """Whether the structure would be stable with ``brick`` added; changes nothing.
        False (not an error) for a brick that does not fit."""
        if not self._asm.can_add(brick):
            return False
        self._add(brick)
        try:
            return self.stable
        finally:
            self.pop()

    def result(self) -> StabilityResult:
        """Per-brick results of the current structure."""
        t0 = time.perf_counter()
        if self._state is None:
            self._solve()
        pull, resid, ground = self._state
        n_var, n_con = self._n_cols, self._n_rows
        return make_result(
            self._asm.bricks, pull, resid, ground, self._collapses(), n_var, n_con, 0.0, t0, float("nan")
        )

    # --- internals ------------------------------------------------------------------
    def _arrays(self) -> BrickArrays:
        f = self._fields
        sx, sy = f["sx"].view, f["sy"].view
        return BrickArrays(
            f["x"].view, f["y"].view, f["z"].view, sx, sy, self._mass.view, np.minimum(sx, sy) < 2
        )

    def _collapses(self) -> np.ndarray:
        pull, resid, ground = self._state
        return verdict(pull, resid, ground, self.tol)

    def _grounded(self) -> np.ndarray:
        return grounded_bricks(len(self._asm), self._conn_u.view, self._conn_l.view)

    def _add(self, brick: Brick) -> None:
        h = self._h
        frame = _Frame(
            self._n_rows,
            self._n_cols,
            h.getBasis() if self.solves else None,
            self._state,
            self._verdict,
            self._conn_u.n,
        )
        b = self._asm.add(brick)  # validates; raises AssemblyError naming the brick
        self._frames.append(frame)
        bt = BY_NAME[self._asm[b].type]
        placed = self._asm[b]
        sx, sy = bt.footprint(placed.ori)
        for name, v in (("x", placed.x), ("y", placed.y), ("z", placed.z), ("sx", sx), ("sy", sy)):
            self._fields[name].extend(np.array([v]))
        self._mass.extend(np.array([bt.mass]))
        ba = self._arrays()
        geo = geometry_of_new(ba, self._asm.index, b)
        self._conn_u.extend(geo.conn_u)
        self._conn_l.extend(geo.conn_l)
        self._conn_x.extend(geo.conn_x)
        self._conn_y.extend(geo.conn_y)

        # 1. the five balance rows of the new brick (entries come with the columns)
        r0 = self._n_rows
        self._bal_row.extend(np.array([r0]))
        rhs = external_rhs(ba.subset(np.array([b])))[0]
        h.addRows(N_EQ, rhs, rhs, 0, np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0))
        self._n_rows += N_EQ

        # 2. columns: r+ (5), r- (5), max pull (1), then the force block
        c0 = self._n_cols
        self._res_col.extend(np.array([c0]))
        self._m_col.extend(np.array([c0 + 2 * N_EQ]))
        blk = force_block(ba, geo, self._bal_row.view)
        k0 = 2 * N_EQ + 1
        eq = r0 + np.arange(N_EQ)
        rows = np.concatenate([eq, eq, blk.rows])
        cols = np.concatenate([np.arange(N_EQ), N_EQ + np.arange(N_EQ), k0 + blk.cols])
        vals = np.concatenate([np.full(N_EQ, -1.0), np.ones(N_EQ), blk.vals])
        n_new = k0 + blk.n_cols
        cost = np.concatenate([np.ones(2 * N_EQ), [ALPHA], blk.cost])
        lower = np.concatenate([np.zeros(k0), blk.lower])
        upper = np.concatenate([np.full(k0, np.inf), blk.upper])
        starts, idx, val = _csc(cols, rows, vals, n_new)
        h.addCols(
            n_new,
            cost * COST_SCALE,
            np.maximum(lower, -self._inf),
            np.minimum(upper, self._inf),
            len(idx),
            starts,
            idx,
            val,
        )
        self._n_cols += n_new
        self._cost.extend(cost)

        # 3. one max-pull row per new pull: f - max_pull[owner] <= 0
        P = len(blk.pull_cols)
        if P:
            m_cols = self._m_col.view[blk.pull_owner]
            f_cols = c0 + k0 + blk.pull_cols
            idx = np.stack([f_cols, m_cols], axis=1).ravel().astype(np.int32)
            val = np.tile([1.0, -1.0], P)
            starts = (2 * np.arange(P)).astype(np.int32)
            h.addRows(P, np.full(P, -self._inf), np.zeros(P), 2 * P, starts, idx, val)
            self._n_rows += P

        # verdict: shortcuts first
        prev_state, prev_verdict = frame.state, frame.verdict
        isolated = (
            placed.z == 0
            and geo.n_side == 0
            and geo.n_conn == sx * sy
            and not (geo.conn_l >= 0).any()
            and not (geo.conn_u != b).any()
        )
        if isolated:
            # an independent block with optimum zero: the rest of the optimum is unchanged
            self._verdict = prev_verdict
            self._state = None
            if prev_state is not None:
                pull, resid, g_prev = prev_state
                self._state = (np.append(pull, 0.0), np.append(resid, 0.0), np.append(g_prev, True))
            self.shortcuts += 1
            return
        self._state = None
        self._verdict = None
        ground = self._grounded()
        if not ground.all():
            self._verdict = False  # a floating brick collapses, whatever the LP says
            self.shortcuts += 1
            return
        cu = self._conn_u.view
        pt_conn, dx, dy = contact_points(ba, cu)
        empty = np.zeros(0, np.int64)
        full = Geometry(
            cu, self._conn_l.view, self._conn_x.view, self._conn_y.view, pt_conn, dx, dy, empty, empty, empty
        )
        if compression_certificate(ba, full):
            # optimum 0: every optimal solution is pull- and residual-free (certificate.py)
            zero = np.zeros(ba.n)
            self._state = (zero, zero, ground)
            self._verdict = True
            self.certificates += 1

    def _solve(self) -> None:
        h = self._h
        t0 = time.perf_counter()
        self.solves += 1
        # primal simplex re-solves a push from the previous optimal basis (see __init__); a
        # model that is mostly new (the first solve, a structure loaded with ``extend``) is
        # solved from scratch, where dual simplex is several times faster (measured: 52 s vs
        # 15 s on a 596-brick chair); both give an optimal solution of the same LP
        cold = self._n_rows > 2 * self._rows_solved + 50
        if cold:
            h.setOptionValue("simplex_strategy", 1)
        try:
            run_checked(h)  # StabilityError if HiGHS fails
        finally:
            if cold:
                h.setOptionValue("simplex_strategy", 4)
        self._rows_solved = self._n_rows
        self.solve_seconds += time.perf_counter() - t0
        x = np.asarray(h.getSolution().col_value)
        pull, resid = self._per_brick(x)
        ground = self._grounded()  # (result() also solves structures with floating bricks)
        if needs_second_stage(pull, resid, ground, self.tol):
            t0 = time.perf_counter()
            z = objective(h)
            t_star, x2 = second_stage(h, self._cost.view, self._m_col.view, z)
            self.solve_seconds += time.perf_counter() - t0
            if t_star < PULL_LIMIT:
                pull2, resid2 = self._per_brick(x2)
                if not verdict(pull2, resid2, ground, self.tol).any():
                    pull, resid = pull2, resid2
        self._state = (pull, resid, ground)

    def _per_brick(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rc = self._res_col.view
        e = np.arange(N_EQ)
        resid = np.abs(x[rc[:, None] + e] - x[rc[:, None] + N_EQ + e]).max(axis=1)
        return np.maximum(x[self._m_col.view], 0.0) + 0.0, resid


def _csc(cols: np.ndarray, rows: np.ndarray, vals: np.ndarray, n_cols: int):
    order = np.argsort(cols, kind="stable")
    counts = np.bincount(cols, minlength=n_cols)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int32)
    return starts, rows[order].astype(np.int32), vals[order]
