"""The straightforward reference: the same force model written out cell by cell with Python
loops, StableLego's own variable layout (four knob presses ``>= 0`` per connection instead of
two free differences), rebuilt from scratch for every call and solved with
``scipy.optimize.linprog(method="highs")``. No shortcuts, no warm starts.

Used by the benchmark (the "reference" column) and by the tests as an independent check of
the vectorized model in :mod:`.model`. With the StableLego rule it reports the first optimal
solution HiGHS returns (no capped re-solves, see :mod:`.stablelego`), as StableLego does.
With ``rule="lower_bound"`` the same model becomes the feasibility LP of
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
from .solve import check_rule


@dataclass
class ReferenceResult:
    stable: bool
    pull: np.ndarray
    residual: np.ndarray
    collapses: np.ndarray
    seconds: float
    cpu_seconds: float = float("nan")
    """CPU time, where a caller measured it (the benchmark)."""


def reference_analyze(assembly: Assembly, tol: float = RESIDUAL_TOL, rule: str = "stablelego") -> ReferenceResult:
    """The plain reference analysis (see the module docstring). For ``"lower_bound"`` only
    ``stable`` and the floating bricks (``collapses``) are reported; ``pull`` is that of the
    equilibrium found (zeros if there is none)."""
    check_rule(rule)
    t0 = time.perf_counter()
    bricks = assembly.bricks
    n = len(bricks)
    occ = assembly.index
    gx, gy, gz = assembly.grid_size
    cost: list[float] = []
    bounds: list[tuple[float | None, float | None]] = []

    def var(c: float = 0.0, lo: float | None = 0.0) -> int:
        cost.append(c)
        bounds.append((lo, None))
        return len(cost) - 1

    eq: dict[tuple[int, int], float] = {}
    ub_rows: list[list[tuple[int, float]]] = []

    def add(b: int, e: int, v: int, coef: float) -> None:
        key = (5 * b + e, v)
        eq[key] = eq.get(key, 0.0) + coef

    centre = []
    for b in bricks:
        sx, sy = b.footprint
        centre.append((b.x + (sx - 1) / 2, b.y + (sy - 1) / 2))
    m_var = []
    res_var: list[list[tuple[int, int]]] = []
    for i in range(n):
        pairs = []
        for e in range(5):
            rp, rm = var(1.0), var(1.0)
            add(i, e, rp, -1.0)
            add(i, e, rm, 1.0)
            pairs.append((rp, rm))
        res_var.append(pairs)
        m_var.append(var(ALPHA))
    pulls_of: list[list[int]] = [[] for _ in range(n)]
    edges: list[tuple[int, int]] = []
    h2 = HEIGHT / 2
    for i, b in enumerate(bricks):
        sx, sy = b.footprint
        offsets = OFFSETS_4 if min(sx, sy) < 2 else OFFSETS_3
        for x in range(b.x, b.x + sx):
            for y in range(b.y, b.y + sy):
                z = b.z
                low = -1 if z == 0 else int(occ[x, y, z - 1])
                if z == 0 or low >= 0:
                    edges.append((i, low))
                    for dx, dy in offsets:
                        nv, fv = var(0.0), var(BETA)
                        pulls_of[i].append(fv)
                        for who, sign in ((i, 1.0), (low, -1.0)):
                            if who < 0:
                                continue
                            ax = (x + dx - centre[who][0]) * STUD
                            ay = (y + dy - centre[who][1]) * STUD
                            for v, s in ((nv, sign), (fv, -sign)):
                                add(who, 2, v, s)
                                add(who, 3, v, s * ay)
                                add(who, 4, v, -s * ax)
                    # knob presses: +x on the lower brick's top is -x on the upper's bottom
                    # torque of a horizontal force F at height zc: about y  zc * Fx, about x  -zc * Fy
                    for axis in (0, 1):
                        for direction in (1.0, -1.0):
                            v = var(0.0)
                            pairs = [(i, -direction, -h2)]  # upper brick: -direction at its bottom
                            if low >= 0:
                                pairs.append((low, direction, h2))  # lower brick: at its top
                            for who, force, zc in pairs:
                                add(who, axis, v, force)
                                if axis == 0:
                                    add(who, 4, v, zc * force)
                                else:
                                    add(who, 3, v, -zc * force)
                # side faces towards +x and +y: push the neighbour along +axis, this brick back
                for axis, (nx, ny) in enumerate(((x + 1, y), (x, y + 1))):
                    if nx >= gx or ny >= gy:
                        continue
                    other = int(occ[nx, ny, b.z])
                    if other < 0 or other == i:
                        continue
                    v = var(0.0)
                    zc = -h2  # StableLego applies side forces at the bottom edge
                    for who, d in ((other, 1.0), (i, -1.0)):
                        add(who, axis, v, d)
                        if axis == 0:
                            add(who, 4, v, zc * d)
                        else:
                            add(who, 3, v, -zc * d)
    for i in range(n):
        for fv in pulls_of[i]:
            ub_rows.append([(fv, 1.0), (m_var[i], -1.0)])
    nv = len(cost)
    r, c, v = zip(*((k[0], k[1], val) for k, val in eq.items()), strict=True) if eq else ((), (), ())
    A_eq = sp.csr_matrix((v, (r, c)), shape=(5 * n, nv))
    b_eq = np.zeros(5 * n)
    for i, b in enumerate(bricks):
        b_eq[5 * i + 2] = BY_NAME[b.type].mass * G
    if ub_rows:
        ur = [k for k, row in enumerate(ub_rows) for _ in row]
        uc = [col for row in ub_rows for col, _ in row]
        uv = [val for row in ub_rows for _, val in row]
        A_ub = sp.csr_matrix((uv, (ur, uc)), shape=(len(ub_rows), nv))
        b_ub = np.zeros(len(ub_rows))
    else:
        A_ub, b_ub = None, None
    if rule == "lower_bound":
        for pairs in res_var:
            for rp, rm in pairs:
                bounds[rp] = bounds[rm] = (0.0, 0.0)
        for fs in pulls_of:
            for fv in fs:
                bounds[fv] = (0.0, PULL_CAP)
        cost = [0.0] * nv
    res = linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    if rule == "lower_bound" and res.status == 2:
        res.x = np.zeros(nv)  # infeasible: no equilibrium holds every brick
    elif res.status != 0:
        raise StabilityError(f"reference LP failed: {res.message}")
    x = res.x
    resid = np.array([max(abs(x[rp] - x[rm]) for rp, rm in res_var[i]) for i in range(n)])
    pull = np.array([max((x[f] for f in pulls_of[i]), default=0.0) for i in range(n)])
    # ground reachability by a plain graph search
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
    floating = ~np.array(grounded, dtype=bool)
    if rule == "lower_bound":
        stable = res.status == 0 and not floating.any()
        return ReferenceResult(stable, pull, resid, floating, time.perf_counter() - t0)
    collapses = (resid > tol) | (pull >= T_LIMIT * (1 - PULL_RTOL)) | floating
    return ReferenceResult(not bool(collapses.any()), pull, resid, collapses, time.perf_counter() - t0)
