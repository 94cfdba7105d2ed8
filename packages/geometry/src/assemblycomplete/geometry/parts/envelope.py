"""The cells a placed LDraw part fills, and its mass.

**The solid.** LDraw parts are surface meshes, mostly open underneath (a brick is a shell
whose hollow takes the studs of the part below), so an inside test on the mesh would leave
a brick as a thin shell. The solid of a part is instead its *envelope*: everything under the
part's upper surface, down to the part's lowest point. It is measured on vertical rays,
``SAMPLES x SAMPLES`` per stud cell (at the centres of a 5 LDU grid): along each ray the
highest triangle hit is the top, the part's lowest vertex the bottom. The hollow under a
brick or plate counts as filled (as it does for our own bricks); an overhang is filled down
to the part's lowest point (so a cell under an overhang is never free for a brick that could
not be placed there).

**The cells.** A cell (20 x 20 LDU, 24 LDU high) is filled when the envelope covers at least
:data:`FILL` (a quarter) of its volume. A plate is 8 LDU, a third of a brick: a plate lying
in a layer covers a third of its cell and fills it; two or three plates stacked in one layer
fill that one cell; three stacked plates are one brick layer. A part that straddles two
layers fills each layer it covers by at least a quarter (a brick raised by one plate fills
two layers). Studs (4 LDU above the top) never fill the cell above.

**The mass.** The envelope's volume times :data:`DENSITY`, the effective density that gives
a 2x4 brick (3001, envelope 40 x 80 x 24 LDU) its catalogue mass of 2.16 g: about
0.44 g/cm³ of envelope (hollow ABS). A catalogue brick that is imported as a fixed part keeps
its catalogue mass instead.
"""

from __future__ import annotations

import numpy as np

from ..bricks import BY_NAME
from ..fixed import LDU_BRICK, LDU_STUD

SAMPLES = 4
"""Rays per stud cell along each horizontal axis (5 LDU apart)."""
FILL = 0.25
"""Share of a cell's volume the envelope must cover for the cell to be filled."""
_PITCH = LDU_STUD / SAMPLES
DENSITY = BY_NAME["2x4"].mass / (40.0 * 80.0 * 24.0)
"""kg per LDU³ of envelope: a 3001's catalogue mass over its envelope volume (1 LDU = 0.4 mm)."""
LDU_M = 0.0004
"""One LDU in metres."""
_CHUNK = 2_000_000
"""Triangle-ray pairs tested at once."""


def top_surface(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(i, j, top)``: the rays (sample indices along X and Z) that hit the part and the
    highest hit on each (the smallest LDraw Y; -Y is up)."""
    x, y, z = tris[:, :, 0], tris[:, :, 1], tris[:, :, 2]
    x0, z0 = x[:, 0], z[:, 0]
    ax, az = x[:, 1] - x0, z[:, 1] - z0
    bx, bz = x[:, 2] - x0, z[:, 2] - z0
    det = ax * bz - bx * az
    keep = np.abs(det) > 1e-9  # a triangle seen edge-on from above covers no ray
    tris, x, y, z, x0, z0, ax, az, bx, bz, det = (a[keep] for a in (tris, x, y, z, x0, z0, ax, az, bx, bz, det))
    if not len(tris):
        empty = np.zeros(0, np.int64)
        return empty, empty, np.zeros(0)
    i_lo = np.ceil(x.min(axis=1) / _PITCH - 0.5 - 1e-9).astype(np.int64)
    i_hi = np.floor(x.max(axis=1) / _PITCH - 0.5 + 1e-9).astype(np.int64)
    j_lo = np.ceil(z.min(axis=1) / _PITCH - 0.5 - 1e-9).astype(np.int64)
    j_hi = np.floor(z.max(axis=1) / _PITCH - 0.5 + 1e-9).astype(np.int64)
    ni = np.maximum(0, i_hi - i_lo + 1)
    nj = np.maximum(0, j_hi - j_lo + 1)
    count = ni * nj
    imin, jmin = int(i_lo.min()), int(j_lo.min())
    width = int((j_hi.max() - jmin) + 1)
    height = int((i_hi.max() - imin) + 1)
    top = np.full(max(0, height) * max(0, width), np.inf)
    # triangles in chunks whose ray pairs fit _CHUNK
    ends = np.cumsum(count)
    start_t = 0
    while start_t < len(tris):
        base = ends[start_t - 1] if start_t else 0
        stop_t = int(np.searchsorted(ends, base + _CHUNK, side="right"))
        stop_t = max(stop_t, start_t + 1)
        sel = np.arange(start_t, stop_t)
        c = count[sel]
        total = int(c.sum())
        if total:
            t = np.repeat(sel, c)
            off = np.arange(total) - np.repeat(np.cumsum(c) - c, c)
            ii = i_lo[t] + off // nj[t]
            jj = j_lo[t] + off % nj[t]
            px = (ii + 0.5) * _PITCH - x0[t]
            pz = (jj + 0.5) * _PITCH - z0[t]
            d = det[t]
            l1 = (px * bz[t] - bx[t] * pz) / d
            l2 = (ax[t] * pz - px * az[t]) / d
            inside = (l1 >= -1e-9) & (l2 >= -1e-9) & (l1 + l2 <= 1 + 1e-9)
            t, ii, jj, l1, l2 = t[inside], ii[inside], jj[inside], l1[inside], l2[inside]
            yy = y[t, 0] + l1 * (y[t, 1] - y[t, 0]) + l2 * (y[t, 2] - y[t, 0])
            np.minimum.at(top, (ii - imin) * width + (jj - jmin), yy)
        start_t = stop_t
    hit = np.flatnonzero(np.isfinite(top))
    return hit // width + imin, hit % width + jmin, top[hit]


def voxelize(tris: np.ndarray) -> tuple[np.ndarray, float]:
    """``(cells, volume)`` of a part whose triangles are given in the lattice frame (LDU, the
    origin on a cell corner, LDraw axes): the filled cells as ``(n, 3)`` integers
    ``(x, y, z)`` with ``x`` along LDraw X, ``y`` along LDraw Z and ``z`` up (layer ``k``
    spans LDraw Y from ``-24 (k + 1)`` to ``-24 k``), and the envelope volume in LDU³."""
    if not len(tris):
        return np.zeros((0, 3), np.int64), 0.0
    i, j, top = top_surface(tris)
    if not len(i):
        return np.zeros((0, 3), np.int64), 0.0
    bottom = float(tris[:, :, 1].max())
    w_top = -top / LDU_BRICK  # layer units, up
    w_bot = -bottom / LDU_BRICK
    volume = float(np.sum(w_top - w_bot)) * LDU_BRICK * _PITCH * _PITCH
    cx, cy = i // SAMPLES, j // SAMPLES
    x0, y0 = int(cx.min()), int(cy.min())
    nx, ny = int(cx.max()) - x0 + 1, int(cy.max()) - y0 + 1
    k0 = int(np.floor(w_bot + 1e-9))
    k1 = int(np.ceil(w_top.max() - 1e-9))
    cells = []
    flat = (cx - x0) * ny + (cy - y0)
    for k in range(k0, max(k1, k0 + 1)):
        part = np.clip(np.minimum(w_top, k + 1) - np.maximum(w_bot, k), 0.0, 1.0)
        cov = np.bincount(flat, weights=part, minlength=nx * ny) / (SAMPLES * SAMPLES)
        full = np.flatnonzero(cov >= FILL - 1e-9)
        if len(full):
            cells.append(np.stack([full // ny + x0, full % ny + y0, np.full(len(full), k)], axis=1))
    out = np.concatenate(cells).astype(np.int64) if cells else np.zeros((0, 3), np.int64)
    return out, volume


def mass_of(volume_ldu3: float) -> float:
    """Mass in kg of an envelope of ``volume_ldu3`` (see :data:`DENSITY`)."""
    return float(volume_ldu3) * DENSITY
