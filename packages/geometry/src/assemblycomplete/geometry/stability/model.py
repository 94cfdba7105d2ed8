"""The StableLego force model as a sparse linear program.

Everything here is vectorized with numpy: the geometry of a set of bricks (cells, vertical
connections, contact points, side faces) is extracted with array operations on the brick
index grid, and the constraint matrix is assembled from coordinate triplets.

Model (units: N, m, kg)
-----------------------
Per **vertical connection** (a stud cell where brick ``u`` sits on brick ``l``, or on the
ground when ``u`` is at ``z = 0``) there are ``k`` contact points, ``k = 4`` when ``u`` is a
1xN brick, else 3, at offsets (in stud pitches, from the cell centre)::

    k = 3: (+1/8, -1/8), (-1/4, 0), (+1/8, +1/8)
    k = 4: (0, -1/4), (-1/4, 0), (0, +1/4), (+1/4, 0)

Each point carries a support force ``n >= 0`` (pushes ``u`` up and ``l`` down) and a pull
(clutch) force ``f >= 0`` (pulls ``u`` down and ``l`` up). The four knob presses of the
connection (StableLego's ``x_pos, x_neg, y_pos, y_neg``, each ``>= 0`` and absent from the
objective) enter the model only through their differences, so they are two free variables
``px, py``: ``+px`` along x on ``l`` at its top (``+H/2``), ``-px`` on ``u`` at its bottom
(``-H/2``); the same for y. A ground connection has no equations for the ground.

Per **side face** shared by two bricks of one layer there is one compression-only force
``s >= 0`` pushing both bricks apart, acting at ``-H/2`` (where StableLego puts it).

Per **brick** five balance rows (force along x, y, z; torque about x and y about the brick
centre at mid-height) with residual ``r = r+ - r-``::

    sum(forces) + external = r          torque_x = sum(dy * Fz) - sum(dz * Fy)
                                        torque_y = sum(dz * Fx) - sum(dx * Fz)

External forces: the weight ``m g`` spread over the brick's cells (its torque about the
centre is exactly zero) and point loads. The objective is::

    min  sum(r+ + r-)  +  ALPHA * sum_b max_pull_b  +  BETA * sum(f)

with ``max_pull_b >= f`` for every pull holding brick ``b`` down (the pulls of the
connections where ``b`` is the upper brick). Constants: ``G = 9.8``, ``T = 100 gf``,
stud pitch 0.0078 m, brick height 0.0096 m, ``ALPHA = 0.001``, ``BETA = 1e-6``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..bricks import BY_NAME

G = 9.8
"""Gravity, N/kg (StableLego ``config.json``)."""
T_GRAMS = 100.0
"""Pull limit per contact point in gram-force (StableLego ``config.json``)."""
T_LIMIT = T_GRAMS / 1000.0 * G
"""Pull limit per contact point, N (0.98 N)."""
STUD = 0.0078
"""Stud pitch, m."""
HEIGHT = 0.0096
"""Brick height, m."""
ALPHA = 0.001
"""Objective weight of the per-brick largest pull."""
BETA = 1e-6
"""Objective weight of the sum of all pulls."""

OFFSETS_3 = np.array([[0.125, -0.125], [-0.25, 0.0], [0.125, 0.125]])
"""Contact points under a 2xN brick (3 per stud), offsets from the cell centre in pitches."""
OFFSETS_4 = np.array([[0.0, -0.25], [-0.25, 0.0], [0.0, 0.25], [0.25, 0.0]])
"""Contact points under a 1xN brick (4 per stud)."""

N_EQ = 5
"""Balance rows per brick: Fx, Fy, Fz, torque about x, torque about y."""
FX, FY, FZ, TX, TY = range(N_EQ)


@dataclass(frozen=True)
class PointLoad:
    """A mass resting on cell ``(x, y, z)``: it presses down, with ``mass_kg * G``, on the
    top face of the brick that fills the cell ``(x, y, z - 1)`` below it, at that cell's
    centre."""

    mass_kg: float
    cell: tuple[int, int, int]


@dataclass
class BrickArrays:
    """Per-brick geometry as arrays (index = build order)."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    mass: np.ndarray
    four: np.ndarray
    """True for 1xN bricks (4 contact points per stud under them)."""

    @property
    def n(self) -> int:
        return int(self.x.shape[0])

    @property
    def cx(self) -> np.ndarray:
        """Centre along x, in cell units (cell ``i`` has its centre at ``i``)."""
        return self.x + (self.sx - 1) / 2.0

    @property
    def cy(self) -> np.ndarray:
        return self.y + (self.sy - 1) / 2.0

    @classmethod
    def from_bricks(cls, bricks: Sequence) -> "BrickArrays":
        n = len(bricks)
        x = np.empty(n, np.int64)
        y = np.empty(n, np.int64)
        z = np.empty(n, np.int64)
        sx = np.empty(n, np.int64)
        sy = np.empty(n, np.int64)
        mass = np.empty(n, np.float64)
        for i, b in enumerate(bricks):
            bt = BY_NAME[b.type]
            x[i], y[i], z[i] = b.x, b.y, b.z
            sx[i], sy[i] = bt.footprint(b.ori)
            mass[i] = bt.mass
        return cls(x, y, z, sx, sy, mass, np.minimum(sx, sy) < 2)

    def subset(self, idx: np.ndarray) -> "BrickArrays":
        return BrickArrays(*(getattr(self, f)[idx] for f in ("x", "y", "z", "sx", "sy", "mass", "four")))


def cells_of(ba: BrickArrays, which: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """``(owner, x, y, z)`` of every cell of the bricks ``which`` (default all)."""
    ids = np.arange(ba.n) if which is None else np.asarray(which, dtype=np.int64)
    sx, sy = ba.sx[ids], ba.sy[ids]
    count = sx * sy
    owner = np.repeat(ids, count)
    start = np.cumsum(count) - count
    local = np.arange(int(count.sum())) - np.repeat(start, count)
    syo = np.repeat(sy, count)
    cx = ba.x[owner] + local // syo
    cy = ba.y[owner] + local % syo
    return owner, cx, cy, ba.z[owner]


@dataclass
class Geometry:
    """Connections, contact points and side faces of a set of bricks."""

    conn_u: np.ndarray
    """Upper brick of each vertical connection."""
    conn_l: np.ndarray
    """Lower brick (-1: the ground)."""
    conn_x: np.ndarray
    conn_y: np.ndarray
    pt_conn: np.ndarray
    """Connection of each contact point."""
    pt_dx: np.ndarray
    """Contact point offset from its cell centre, in pitches."""
    pt_dy: np.ndarray
    side_a: np.ndarray
    """Brick on the low side of each side face."""
    side_b: np.ndarray
    """Brick on the high side."""
    side_axis: np.ndarray
    """0: the face is normal to x; 1: normal to y."""

    @property
    def n_conn(self) -> int:
        return int(self.conn_u.shape[0])

    @property
    def n_pts(self) -> int:
        return int(self.pt_conn.shape[0])

    @property
    def n_side(self) -> int:
        return int(self.side_a.shape[0])


def contact_points(ba: BrickArrays, conn_u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points of each connection: ``(pt_conn, dx, dy)``; 4 under 1xN bricks, else 3."""
    four = ba.four[conn_u]
    k = np.where(four, 4, 3)
    pt_conn = np.repeat(np.arange(conn_u.shape[0]), k)
    start = np.cumsum(k) - k
    j = np.arange(int(k.sum())) - np.repeat(start, k)
    fp = four[pt_conn]
    j3 = np.minimum(j, 2)
    dx = np.where(fp, OFFSETS_4[j, 0], OFFSETS_3[j3, 0])
    dy = np.where(fp, OFFSETS_4[j, 1], OFFSETS_3[j3, 1])
    return pt_conn, dx, dy


def _side_faces(index: np.ndarray, owner, cx, cy, cz, *, both_ways: bool) -> tuple[np.ndarray, ...]:
    """Faces between the given cells and cells of other bricks beside them.

    With ``both_ways`` False only the face on the high side of each cell is taken (every
    face of a full structure exactly once); with True both sides are taken (the faces of a
    newly placed brick with its neighbours)."""
    gx, gy, _ = index.shape
    a_list, b_list, ax_list = [], [], []
    for axis, (ddx, ddy) in enumerate(((1, 0), (0, 1))):
        for sign in (1, -1) if both_ways else (1,):
            nx, ny = cx + sign * ddx, cy + sign * ddy
            inside = (nx >= 0) & (nx < gx) & (ny >= 0) & (ny < gy)
            other = np.full(owner.shape, -1, dtype=np.int64)
            other[inside] = index[nx[inside], ny[inside], cz[inside]]
            hit = (other >= 0) & (other != owner)
            lo, hi = (owner[hit], other[hit]) if sign == 1 else (other[hit], owner[hit])
            a_list.append(lo)
            b_list.append(hi)
            ax_list.append(np.full(lo.shape, axis, dtype=np.int64))
    return np.concatenate(a_list), np.concatenate(b_list), np.concatenate(ax_list)


def geometry(ba: BrickArrays, index: np.ndarray) -> Geometry:
    """All connections, points and side faces of a structure whose cells are in ``index``."""
    owner, cx, cy, cz = cells_of(ba)
    below = np.full(owner.shape, -1, dtype=np.int64)
    up = cz > 0
    below[up] = index[cx[up], cy[up], cz[up] - 1]
    conn = (cz == 0) | (below >= 0)
    conn_u, conn_l = owner[conn], below[conn]
    pt_conn, dx, dy = contact_points(ba, conn_u)
    sa, sb, sax = _side_faces(index, owner, cx, cy, cz, both_ways=False)
    return Geometry(conn_u, conn_l, cx[conn], cy[conn], pt_conn, dx, dy, sa, sb, sax)


def geometry_of_new(ba: BrickArrays, index: np.ndarray, b: int) -> Geometry:
    """The connections, points and faces that brick ``b`` adds to a structure already in
    ``index`` (which must already hold ``b``'s cells): its own bottom connections, the
    connections of bricks resting on it, and its side faces."""
    owner, cx, cy, cz = cells_of(ba, np.array([b]))
    gz = index.shape[2]
    below = np.full(owner.shape, -1, dtype=np.int64)
    if cz[0] > 0:
        below = index[cx, cy, cz - 1].astype(np.int64)
    bottom = (cz == 0) | (below >= 0)
    above = np.full(owner.shape, -1, dtype=np.int64)
    if cz[0] + 1 < gz:
        above = index[cx, cy, cz + 1].astype(np.int64)
    top = above >= 0
    conn_u = np.concatenate([owner[bottom], above[top]])
    conn_l = np.concatenate([below[bottom], owner[top]])
    conn_x = np.concatenate([cx[bottom], cx[top]])
    conn_y = np.concatenate([cy[bottom], cy[top]])
    pt_conn, dx, dy = contact_points(ba, conn_u)
    sa, sb, sax = _side_faces(index, owner, cx, cy, cz, both_ways=True)
    return Geometry(conn_u, conn_l, conn_x, conn_y, pt_conn, dx, dy, sa, sb, sax)


@dataclass
class Block:
    """Columns for the forces of a :class:`Geometry`: ``[n (P), f (P), px (C), py (C), s (S)]``.

    ``rows, cols, vals`` are the balance-row entries (rows are global, cols local to the
    block); ``cost, lower, upper`` per column; ``pull_cols`` the local columns of the pulls
    and ``pull_owner`` the brick each pull holds down (for the max-pull rows)."""

    rows: np.ndarray
    cols: np.ndarray
    vals: np.ndarray
    cost: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    pull_cols: np.ndarray
    pull_owner: np.ndarray

    @property
    def n_cols(self) -> int:
        return int(self.cost.shape[0])


def force_block(ba: BrickArrays, geo: Geometry, bal_row: np.ndarray) -> Block:
    """Balance-row entries of the force variables of ``geo``; ``bal_row[b]`` is the first of
    brick ``b``'s five rows."""
    P, C, S = geo.n_pts, geo.n_conn, geo.n_side
    cxb, cyb = ba.cx, ba.cy
    half = HEIGHT / 2.0
    rows, cols, vals = [], [], []

    def put(r, c, v):
        rows.append(r)
        cols.append(c)
        vals.append(np.broadcast_to(v, r.shape).astype(np.float64))

    # contact points: n in [0, P), f in [P, 2P)
    pc = geo.pt_conn
    u, low = geo.conn_u[pc], geo.conn_l[pc]
    px_ = geo.conn_x[pc] + geo.pt_dx
    py_ = geo.conn_y[pc] + geo.pt_dy
    ncol = np.arange(P)
    ax_u, ay_u = (px_ - cxb[u]) * STUD, (py_ - cyb[u]) * STUD
    ru = bal_row[u]
    for sign, c in ((1.0, ncol), (-1.0, ncol + P)):
        put(ru + FZ, c, sign)
        put(ru + TX, c, sign * ay_u)
        put(ru + TY, c, -sign * ax_u)
    g = low >= 0
    lg = low[g]
    ax_l, ay_l = (px_[g] - cxb[lg]) * STUD, (py_[g] - cyb[lg]) * STUD
    rl = bal_row[lg]
    for sign, c in ((-1.0, ncol[g]), (1.0, ncol[g] + P)):
        put(rl + FZ, c, sign)
        put(rl + TX, c, sign * ay_l)
        put(rl + TY, c, -sign * ax_l)

    # knob presses: px in [2P, 2P+C), py in [2P+C, 2P+2C)
    ccol = np.arange(C)
    ru = bal_row[geo.conn_u]
    put(ru + FX, 2 * P + ccol, -1.0)
    put(ru + TY, 2 * P + ccol, half)
    put(ru + FY, 2 * P + C + ccol, -1.0)
    put(ru + TX, 2 * P + C + ccol, -half)
    g = geo.conn_l >= 0
    rl = bal_row[geo.conn_l[g]]
    put(rl + FX, 2 * P + ccol[g], 1.0)
    put(rl + TY, 2 * P + ccol[g], half)
    put(rl + FY, 2 * P + C + ccol[g], 1.0)
    put(rl + TX, 2 * P + C + ccol[g], -half)

    # side faces: s in [2P+2C, 2P+2C+S); pushes side_b towards +axis, side_a towards -axis
    scol = 2 * P + 2 * C + np.arange(S)
    isx = geo.side_axis == 0
    rb, ra = bal_row[geo.side_b], bal_row[geo.side_a]
    put(np.where(isx, rb + FX, rb + FY), scol, 1.0)
    put(np.where(isx, ra + FX, ra + FY), scol, -1.0)
    put(np.where(isx, rb + TY, rb + TX), scol, np.where(isx, -half, half))
    put(np.where(isx, ra + TY, ra + TX), scol, np.where(isx, half, -half))

    n_cols = 2 * P + 2 * C + S
    cost = np.zeros(n_cols)
    cost[P : 2 * P] = BETA
    lower = np.zeros(n_cols)
    lower[2 * P : 2 * P + 2 * C] = -np.inf
    upper = np.full(n_cols, np.inf)
    return Block(
        np.concatenate(rows),
        np.concatenate(cols),
        np.concatenate(vals),
        cost,
        lower,
        upper,
        P + np.arange(P),
        geo.conn_u[pc],
    )


def external_rhs(ba: BrickArrays, loads: Sequence[tuple[int, float, float, float]] = ()) -> np.ndarray:
    """Right-hand side of the balance rows, shape ``(n, 5)``: ``-(external force/torque)``.

    ``loads`` are ``(brick, weight_N, x, y)``: a downward force at cell centre ``(x, y)``."""
    rhs = np.zeros((ba.n, N_EQ))
    rhs[:, FZ] = ba.mass * G  # the weight -m g moved to the right-hand side
    if loads:
        arr = np.asarray(loads, dtype=np.float64).reshape(-1, 4)
        b = arr[:, 0].astype(np.int64)
        w = arr[:, 1]
        ax = (arr[:, 2] - ba.cx[b]) * STUD
        ay = (arr[:, 3] - ba.cy[b]) * STUD
        np.add.at(rhs[:, FZ], b, w)
        np.add.at(rhs[:, TX], b, ay * w)  # torque_x of a downward force: -ay * w
        np.add.at(rhs[:, TY], b, -ax * w)  # torque_y: -ax * (-w) = +ax * w
    return rhs


@dataclass
class LinearProgram:
    """``min c.x  s.t.  row_lower <= A x <= row_upper, col_lower <= x <= col_upper``.

    Column layout: ``[r+ (5n), r- (5n), max_pull (n), forces (block)]``; rows:
    ``[balance (5n), max-pull (one per pull)]``."""

    A: sp.csc_matrix
    c: np.ndarray
    col_lower: np.ndarray
    col_upper: np.ndarray
    row_lower: np.ndarray
    row_upper: np.ndarray
    n_bricks: int
    geo: Geometry
    block_start: int

    @property
    def n_variables(self) -> int:
        return int(self.c.shape[0])

    @property
    def n_constraints(self) -> int:
        return int(self.row_lower.shape[0])


def build_lp(ba: BrickArrays, index: np.ndarray, loads=()) -> LinearProgram:
    """The whole LP of a structure (bricks ``ba`` whose cells are in ``index``)."""
    n = ba.n
    geo = geometry(ba, index)
    bal_row = np.arange(n, dtype=np.int64) * N_EQ
    blk = force_block(ba, geo, bal_row)
    n_res = N_EQ * n
    m0 = 2 * n_res
    b0 = m0 + n
    P = geo.n_pts
    # residual columns: row i gets -1 (r+) and +1 (r-)
    res_rows = np.arange(n_res)
    rows = [res_rows, res_rows, blk.rows, n_res + np.arange(P), n_res + np.arange(P)]
    cols = [res_rows, n_res + res_rows, b0 + blk.cols, b0 + blk.pull_cols, m0 + blk.pull_owner]
    vals = [np.full(n_res, -1.0), np.ones(n_res), blk.vals, np.ones(P), np.full(P, -1.0)]
    n_rows = n_res + P
    n_cols = b0 + blk.n_cols
    A = sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_rows, n_cols)
    )
    c = np.concatenate([np.ones(2 * n_res), np.full(n, ALPHA), blk.cost])
    lo = np.concatenate([np.zeros(b0), blk.lower])
    hi = np.concatenate([np.full(b0, np.inf), blk.upper])
    rhs = external_rhs(ba, loads).ravel()
    row_lo = np.concatenate([rhs, np.full(P, -np.inf)])
    row_hi = np.concatenate([rhs, np.zeros(P)])
    return LinearProgram(A, c, lo, hi, row_lo, row_hi, n, geo, b0)


def grounded(ba: BrickArrays, geo: Geometry) -> np.ndarray:
    """True for bricks with a path of vertical connections to the ground."""
    return grounded_bricks(ba.n, geo.conn_u, geo.conn_l)


def grounded_bricks(n: int, conn_u: np.ndarray, conn_l: np.ndarray) -> np.ndarray:
    """:func:`grounded` from the connection arrays (``conn_l`` -1: the ground)."""
    from scipy.sparse.csgraph import connected_components

    if n == 0:
        return np.zeros(0, dtype=bool)
    lower = np.where(conn_l >= 0, conn_l, n)  # node n is the ground
    graph = sp.coo_matrix((np.ones(len(lower)), (conn_u, lower)), shape=(n + 1, n + 1))
    _, label = connected_components(graph, directed=False)
    return label[:n] == label[n]
