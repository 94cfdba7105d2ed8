"""The added-load proof: a brick placed on a standing structure whose StableLego optimum it does not move.

Let ``S`` stand under the StableLego rule, with an optimal solution ``x`` that holds every
brick and an optimal dual solution ``y`` (the row duals of an optimal basis), and let a brick
``c`` be added. Two things together prove that ``S + c`` stands, without its LP:

* **Primal** (:func:`.certificate.carried_forces`): ``c``'s weight can be carried to the
  ground in compression, ``c`` pressing on the bricks under it and each of them passing what
  it receives on to its own supports. Added to ``x`` (the new brick's other columns at 0),
  these supports give a solution ``x'`` of the grown LP with the same pulls and residuals
  and the same objective: the supports cost nothing. So ``z*(S + c) <= z*(S)``, and ``x'``
  holds every brick (``c`` has no pull and no residual).
* **Dual** (:func:`kept_duals`): ``y`` on the old rows, with values ``y_c`` on the new
  brick's five balance rows and ``mu`` on the new max-pull rows, is dual feasible for the
  grown LP: the old columns do not touch the new rows (the largest-pull column of a brick
  above ``c`` does, in the rows of ``c``'s pulls on it, where ``mu = 0``), so only the new
  columns' reduced costs ``d = cost - A^T y`` must be ``>= 0`` (``= 0`` for the free knob
  presses). Its objective is ``z*(S) + rhs_c . y_c``, a lower bound on ``z*(S + c)``.

If ``rhs_c . y_c >= 0`` the bounds meet: ``z*(S + c) = z*(S)``, ``x'`` is optimal and holds
every brick, so the structure stands (the StableLego verdict is "some optimal solution holds
every brick"), and ``(y, y_c, mu)`` is an optimal dual solution of the grown LP, which the
next brick's proof starts from. ``y_c = 0`` with ``mu`` taking up what the new pulls lack
(within the new brick's largest-pull cost ``ALPHA``) is tried first, in closed form; else
a small LP over ``(y_c, mu)`` (a few dozen rows) maximises ``rhs_c . y_c``. Either proof
failing proves nothing: the StableLego LP decides.

Units are HiGHS's: costs and duals scaled by :data:`.highs.COST_SCALE`.
"""

from __future__ import annotations

import numpy as np

from .certificate import carried_forces
from .highs import PULL_CAP, RESIDUAL_CAP, new_highs, run_status
from .model import N_EQ, BrickArrays, Geometry

DUAL_TOL = 1e-10
"""Largest dual infeasibility (scaled cost units) accepted on a new column: a thousandth of
HiGHS's own dual feasibility tolerance, so that the lower bound is the optimum's to well
within :data:`.highs.OBJECTIVE_RTOL`."""


def added_load_duals(
    rule, lp, values: tuple, duals: np.ndarray, ba: BrickArrays, geo: Geometry, b: int, loads, tol: float
) -> np.ndarray | None:
    """The whole proof for brick ``b``, the last of ``lp`` (the verdict rule ``rule``'s LP):
    ``values`` ``(largest pull, residual)`` per brick of an optimal solution of the structure
    without it that holds every brick, ``duals`` an optimal dual solution of that structure,
    ``ba, geo`` the bricks and every contact of the structure with it, ``loads`` the point
    loads ``(brick, weight, x, y)``. Returns the grown LP's optimal duals if the structure
    with ``b`` provably stands with the same optimum, else None."""
    pull, resid = values
    # the old solution must hold with the margin a capped re-solve asks for, so that the LP's
    # own check of the same structure finds it too
    if len(pull) and (pull.max() > PULL_CAP or resid.max() > RESIDUAL_CAP * tol):
        return None
    if carried_forces(ba, geo, b, [ld for ld in loads if ld[0] == b]) is None:
        return None
    return rule.kept_duals(lp, duals, b)


def _new_columns(lp, b: int):
    """Costs, lower bounds, and the entries ``(col, row, value)`` of brick ``b``'s columns
    (the last ones of ``lp``); None if a column has a finite upper bound (not handled)."""
    c0 = int(lp.rp0.view[b])
    idx = np.arange(c0, lp.n_cols, dtype=np.int32)
    _, _, cost, lower, upper, _ = lp.h.getCols(len(idx), idx)
    if np.isfinite(upper).any():
        return None
    _, start, index, value = lp.h.getColsEntries(len(idx), idx)
    col = np.repeat(np.arange(len(idx)), np.diff(np.append(start, len(index))))
    return c0, np.asarray(cost), np.asarray(lower), col, np.asarray(index), np.asarray(value)


def kept_duals(lp, duals: np.ndarray, b: int) -> np.ndarray | None:
    """Dual values of the grown LP (``duals`` on the rows before brick ``b``, then the new
    rows) that prove the optimum unchanged by brick ``b`` (the last brick of the StableLego
    LP ``lp``, its rows and columns the last ones; ``duals``: an optimal dual solution of the
    LP without it), or None if none is found. See the module docstring."""
    r0 = int(lp.bal_row.view[b])
    if len(duals) != r0:
        return None
    cols = _new_columns(lp, b)
    if cols is None:
        return None
    c0, cost, lower, col, row, val = cols
    m = len(cost)
    old = row < r0
    d0 = cost.copy()
    np.add.at(d0, col[old], -val[old] * duals[row[old]])
    mine = (row >= r0) & (row < r0 + N_EQ)
    A = np.zeros((m, N_EQ))
    A[col[mine], row[mine] - r0] = val[mine]
    # the new pulls, in the order of their max-pull rows (r0 + 5 + i); those that hold b
    # down share b's largest-pull column (local column 2 * N_EQ) and its cost
    first = np.searchsorted(lp.pull_col.view, c0)
    pulls = lp.pull_col.view[first:] - c0
    owned = lp.pull_owner.view[first:] == b
    m_cost = float(cost[2 * N_EQ])
    free = np.isinf(lower)
    force = np.arange(m) >= 2 * N_EQ + 1  # residual and largest-pull columns: bounds and budget
    mu = np.zeros(len(pulls))
    slack = d0.copy()
    slack[pulls[owned]] += m_cost  # what mu could add at most
    if (np.abs(d0[force & free]) <= DUAL_TOL).all() and (slack[force & ~free] >= -DUAL_TOL).all():
        need = np.maximum(0.0, -d0[pulls[owned]])
        if need.sum() <= m_cost * (1.0 - 1e-9):
            mu[owned] = -need
            return np.concatenate([duals, np.zeros(N_EQ), mu])
    found = _small_dual(lp, r0, A, d0, free, force, pulls[owned], m_cost, cost[:N_EQ])
    if found is None:
        return None
    y_c, mu_owned = found
    mu[owned] = mu_owned
    return np.concatenate([duals, y_c, mu])


def _small_dual(lp, r0: int, A, d0, free, force, owned_cols, m_cost: float, r_cost):
    """``max rhs_c . y_c`` over ``(y_c, mu)`` keeping every new column dual feasible; the
    maximiser if its value is ``>= 0`` (within :data:`DUAL_TOL`), else None."""
    import highspy

    _, _, rhs, _, _ = lp.h.getRows(N_EQ, np.arange(r0, r0 + N_EQ, dtype=np.int32))
    k = len(owned_cols)
    rows = np.flatnonzero(force)
    n_var = N_EQ + k
    mat = np.zeros((len(rows) + 1, n_var))
    mat[: len(rows), :N_EQ] = A[rows]
    pos = {int(c): i for i, c in enumerate(owned_cols)}
    for i, c in enumerate(rows):
        if int(c) in pos:
            mat[i, N_EQ + pos[int(c)]] = 1.0
    mat[-1, N_EQ:] = -1.0  # sum(-mu) <= the largest-pull column's cost
    upper = np.append(d0[rows], m_cost)
    lower = np.append(np.where(free[rows], d0[rows], -np.inf), -np.inf)
    inf = highspy.kHighsInf
    h = new_highs()
    h.setOptionValue("primal_feasibility_tolerance", DUAL_TOL)
    h.setOptionValue("dual_feasibility_tolerance", DUAL_TOL)
    model = highspy.HighsLp()
    model.num_col_, model.num_row_ = n_var, len(upper)
    model.col_cost_ = np.append(-np.asarray(rhs), np.zeros(k))
    # residual columns r+, r-: cost - (-1) y >= 0 and cost - y >= 0, so |y_c| <= their cost
    model.col_lower_ = np.append(-np.asarray(r_cost), np.full(k, -inf))
    model.col_upper_ = np.append(np.asarray(r_cost), np.zeros(k))
    model.row_lower_ = np.where(np.isinf(lower), -inf, lower)
    model.row_upper_ = upper
    csc = mat.T  # column-wise: one column per variable
    nz = csc != 0
    model.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    model.a_matrix_.start_ = np.concatenate([[0], np.cumsum(nz.sum(axis=1))]).astype(np.int32)
    model.a_matrix_.index_ = np.nonzero(nz)[1].astype(np.int32)
    model.a_matrix_.value_ = csc[nz]
    model.a_matrix_.num_col_, model.a_matrix_.num_row_ = n_var, len(upper)
    h.passModel(model)
    if not run_status(h, fail=False):
        return None
    x = np.asarray(h.getSolution().col_value)
    # check the answer itself (inside its bounds), not HiGHS's tolerances
    y_c = np.clip(x[:N_EQ], -np.asarray(r_cost), np.asarray(r_cost))
    mu = np.minimum(x[N_EQ:], 0.0)
    d = d0 - A @ y_c
    d[owned_cols] -= mu
    ok = (np.abs(d[force & free]) <= DUAL_TOL).all() and (d[force & ~free] >= -DUAL_TOL).all()
    ok = ok and -mu.sum() <= m_cost + DUAL_TOL and float(np.asarray(rhs) @ y_c) >= -DUAL_TOL
    return (y_c, mu) if ok else None


__all__ = ["DUAL_TOL", "added_load_duals", "kept_duals"]
