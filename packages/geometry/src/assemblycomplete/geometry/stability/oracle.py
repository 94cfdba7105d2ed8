"""The plain oracle: the same force model written out cell by cell with Python
loops, StableLego's own variable layout (four knob presses ``>= 0`` per connection instead of
two free differences), rebuilt from scratch for every call and solved with
``scipy.optimize.linprog(method="highs")``. No shortcuts, no warm starts.

Used by the benchmark (its `reference_*` figures) and by the tests as an independent check of
the vectorized model in :mod:`.model`. With the StableLego rule it reports the first optimal
solution HiGHS returns (no capped re-solves, see :mod:`.stablelego`), as StableLego does.
With the lower-bound rule (``rule="lower_bound"``, :data:`.verdicts.LOWER_BOUND`) the same model becomes the feasibility LP of
:mod:`.lower_bound`: residuals fixed at 0, every pull bounded by :data:`.highs.PULL_CAP`, no
objective; stable iff feasible and every brick grounded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from ..assembly import Assembly
from ..bricks import BY_NAME
from .highs import PULL_CAP, PULL_RTOL, RESIDUAL_TOL, StabilityError
from .model import ALPHA, BETA, HEIGHT, OFFSETS_3, OFFSETS_4, STUD, T_LIMIT, G
from .verdicts import VerdictRule, verdict_rule


@dataclass
class OracleResult:
    stable: bool
    pull: np.ndarray
    residual: np.ndarray
    collapses: np.ndarray
    seconds: float
    cpu_seconds: float = float("nan")
    """CPU time, where a caller measured it (the benchmark)."""


class _Program:
    """The LP written out term by term: costs and bounds per variable, equality terms keyed by
    ``(row, variable)`` (five balance rows per brick), and the ``<=`` rows."""

    def __init__(self) -> None:
        self.cost: list[float] = []
        self.bounds: list[tuple[float | None, float | None]] = []
        self.eq: dict[tuple[int, int], float] = {}
        self.ub_rows: list[list[tuple[int, float]]] = []

    def var(self, c: float = 0.0, lo: float | None = 0.0) -> int:
        self.cost.append(c)
        self.bounds.append((lo, None))
        return len(self.cost) - 1

    def add(self, b: int, e: int, v: int, coef: float) -> None:
        key = (5 * b + e, v)
        self.eq[key] = self.eq.get(key, 0.0) + coef

    def force(self, who: int, axis: int, v: int, force: float, zc: float) -> None:
        """A horizontal force along ``axis`` at height ``zc`` on brick ``who``: its balance and
        its torque (about y ``zc * Fx``, about x ``-zc * Fy``)."""
        self.add(who, axis, v, force)
        if axis == 0:
            self.add(who, 4, v, zc * force)
        else:
            self.add(who, 3, v, -zc * force)


def _brick_columns(lp: _Program, n: int) -> tuple[list[list[tuple[int, int]]], list[int]]:
    """Per brick: the five residual pairs (cost 1 each) and the largest-pull column (cost ALPHA)."""
    m_var = []
    res_var: list[list[tuple[int, int]]] = []
    for i in range(n):
        pairs = []
        for e in range(5):
            rp, rm = lp.var(1.0), lp.var(1.0)
            lp.add(i, e, rp, -1.0)
            lp.add(i, e, rm, 1.0)
            pairs.append((rp, rm))
        res_var.append(pairs)
        m_var.append(lp.var(ALPHA))
    return res_var, m_var


def _knob_columns(lp: _Program, i: int, low: int, x: int, y: int, offsets, centre, pulls: list[int]) -> None:
    """The vertical forces of one stud of brick ``i`` on ``low`` (-1: the ground), then its
    knob presses: +x on the lower brick's top is -x on the upper's bottom."""
    for dx, dy in offsets:
        nv, fv = lp.var(0.0), lp.var(BETA)
        pulls.append(fv)
        for who, sign in ((i, 1.0), (low, -1.0)):
            if who < 0:
                continue
            ax = (x + dx - centre[who][0]) * STUD
            ay = (y + dy - centre[who][1]) * STUD
            for v, s in ((nv, sign), (fv, -sign)):
                lp.add(who, 2, v, s)
                lp.add(who, 3, v, s * ay)
                lp.add(who, 4, v, -s * ax)
    h2 = HEIGHT / 2
    for axis in (0, 1):
        for direction in (1.0, -1.0):
            v = lp.var(0.0)
            lp.force(i, axis, v, -direction, -h2)  # upper brick: -direction at its bottom
            if low >= 0:
                lp.force(low, axis, v, direction, h2)  # lower brick: at its top


def _side_columns(lp: _Program, i: int, b, x: int, y: int, occ: np.ndarray) -> None:
    """Side faces of cell ``(x, y)`` of brick ``i`` towards +x and +y: push the neighbour
    along +axis, this brick back (StableLego applies side forces at the bottom edge)."""
    gx, gy = occ.shape[:2]
    for axis, (nx, ny) in enumerate(((x + 1, y), (x, y + 1))):
        if nx >= gx or ny >= gy:
            continue
        other = int(occ[nx, ny, b.z])
        if other < 0 or other == i:
            continue
        v = lp.var(0.0)
        for who, d in ((other, 1.0), (i, -1.0)):
            lp.force(who, axis, v, d, -HEIGHT / 2)


def _connection_columns(lp: _Program, assembly: Assembly) -> tuple[list[list[int]], list[tuple[int, int]]]:
    """The forces of every stud connection and side face; returns each brick's pull columns
    and the vertical connections ``(upper, lower or -1)``."""
    bricks = assembly.bricks
    occ = assembly.index
    centre = []
    for b in bricks:
        sx, sy = b.footprint
        centre.append((b.x + (sx - 1) / 2, b.y + (sy - 1) / 2))
    pulls_of: list[list[int]] = [[] for _ in bricks]
    edges: list[tuple[int, int]] = []
    for i, b in enumerate(bricks):
        sx, sy = b.footprint
        offsets = OFFSETS_4 if min(sx, sy) < 2 else OFFSETS_3
        for x in range(b.x, b.x + sx):
            for y in range(b.y, b.y + sy):
                low = -1 if b.z == 0 else int(occ[x, y, b.z - 1])
                if b.z == 0 or low >= 0:
                    edges.append((i, low))
                    _knob_columns(lp, i, low, x, y, offsets, centre, pulls_of[i])
                _side_columns(lp, i, b, x, y, occ)
    return pulls_of, edges


def _solve(lp: _Program, assembly: Assembly, res_var, pulls_of, feasibility: bool):
    """The matrices, then ``linprog``; for the feasibility question residuals are fixed at 0
    and pulls capped, with no objective (an infeasible LP: no equilibrium, ``x`` all 0)."""
    bricks = assembly.bricks
    n = len(bricks)
    nv = len(lp.cost)
    r, c, v = zip(*((k[0], k[1], val) for k, val in lp.eq.items()), strict=True) if lp.eq else ((), (), ())
    A_eq = sp.csr_matrix((v, (r, c)), shape=(5 * n, nv))
    b_eq = np.zeros(5 * n)
    for i, b in enumerate(bricks):
        b_eq[5 * i + 2] = BY_NAME[b.type].mass * G
    ub_rows = lp.ub_rows
    if ub_rows:
        ur = [k for k, row in enumerate(ub_rows) for _ in row]
        uc = [col for row in ub_rows for col, _ in row]
        uv = [val for row in ub_rows for _, val in row]
        A_ub = sp.csr_matrix((uv, (ur, uc)), shape=(len(ub_rows), nv))
        b_ub = np.zeros(len(ub_rows))
    else:
        A_ub, b_ub = None, None
    cost, bounds = lp.cost, lp.bounds
    if feasibility:
        for pairs in res_var:
            for rp, rm in pairs:
                bounds[rp] = bounds[rm] = (0.0, 0.0)
        for fs in pulls_of:
            for fv in fs:
                bounds[fv] = (0.0, PULL_CAP)
        cost = [0.0] * nv
    res = linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    if feasibility and res.status == 2:
        res.x = np.zeros(nv)  # infeasible: no equilibrium holds every brick
    elif res.status != 0:
        raise StabilityError(f"oracle LP failed: {res.message}")
    return res


def _floating(n: int, edges: list[tuple[int, int]]) -> np.ndarray:
    """The bricks with no path of vertical connections to the ground, by a plain graph search."""
    adj: list[set[int]] = [set() for _ in range(n)]
    grounded = [False] * n
    for u, low in edges:
        if low < 0:
            grounded[u] = True
        else:
            adj[u].add(low)
            adj[low].add(u)
    stack = [i for i in range(n) if grounded[i]]
    while stack:
        u = stack.pop()
        for w in adj[u]:
            if not grounded[w]:
                grounded[w] = True
                stack.append(w)
    return ~np.array(grounded, dtype=bool)


def oracle_analyze(
    assembly: Assembly, tol: float = RESIDUAL_TOL, rule: str | VerdictRule = "stablelego"
) -> OracleResult:
    """The plain oracle analysis (see the module docstring). For the lower-bound rule only
    ``stable`` and the floating bricks (``collapses``) are reported; ``pull`` is that of the
    equilibrium found (zeros if there is none)."""
    verdict = verdict_rule(rule)
    t0 = time.perf_counter()
    n = len(assembly.bricks)
    lp = _Program()
    res_var, m_var = _brick_columns(lp, n)
    pulls_of, edges = _connection_columns(lp, assembly)
    for i in range(n):
        for fv in pulls_of[i]:
            lp.ub_rows.append([(fv, 1.0), (m_var[i], -1.0)])
    res = _solve(lp, assembly, res_var, pulls_of, verdict.feasibility)
    x = res.x
    resid = np.array([max(abs(x[rp] - x[rm]) for rp, rm in res_var[i]) for i in range(n)])
    pull = np.array([max((x[f] for f in pulls_of[i]), default=0.0) for i in range(n)])
    floating = _floating(n, edges)
    if verdict.feasibility:
        stable = res.status == 0 and not floating.any()
        return OracleResult(stable, pull, resid, floating, time.perf_counter() - t0)
    collapses = (resid > tol) | (pull >= T_LIMIT * (1 - PULL_RTOL)) | floating
    return OracleResult(not bool(collapses.any()), pull, resid, collapses, time.perf_counter() - t0)
