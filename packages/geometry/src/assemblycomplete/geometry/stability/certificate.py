"""A cheap, exact proof of stability for structures that stand in pure compression.

Every term of the objective (residuals, largest pulls, pulls) is ``>= 0``. If a force
distribution exists with zero residual and no pull at all, the LP optimum is therefore 0,
and *every* optimal solution has zero residuals and zero pulls: the structure is stable and
every score is exactly 0. Finding such a distribution proves what the LP would answer,
without solving it.

The search goes top-down, one layer at a time, vectorized over the bricks of the layer. A
brick carries its weight plus the support forces it gives the bricks resting on it (point
forces at their contact points). It must pass the resultant to its own bottom contact points
with support forces ``n >= 0`` only: three equations (force, two moments) per brick. We take
the least-squares correction of the uniform distribution, ``lambda = 1/k + A^T mu`` with
``A A^T mu = b - A 1/k`` (a 3x3 system per brick); knob presses and side forces are zero, so
the force and torque balance along x and y hold trivially. Where that correction goes
negative, the maximum-entropy distribution ``lambda ~ exp(theta . r)`` (always positive,
found by Newton's method on ``theta``) is used instead; it exists exactly when the centre of
pressure lies strictly inside the hull of the contact points. If every brick gets a
distribution the verdict is proven; otherwise the caller falls back to the LP (the search
only ever proves stability, it never declares a collapse).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .model import BrickArrays, G, Geometry

MOMENT_TOL = 1e-13
"""Largest mismatch (in stud pitches) of a brick's centre of pressure that the
maximum-entropy fallback accepts (a torque error of ~1e-18 N m for a 1 g brick)."""


def compression_certificate(
    ba: BrickArrays, geo: Geometry, loads: Sequence[tuple[int, float, float, float]] = ()
) -> bool:
    """True if a pull-free, residual-free force distribution was found (see module doc)."""
    return ba.n == 0 or compression_forces(ba, geo, loads) is not None


def compression_forces(
    ba: BrickArrays, geo: Geometry, loads: Sequence[tuple[int, float, float, float]] = ()
) -> np.ndarray | None:
    """Support force ``n`` at every contact point of ``geo`` of a pull-free, residual-free
    distribution (knob presses and side forces zero), or None if the search fails."""
    n = ba.n
    cx, cy = ba.cx, ba.cy
    W = ba.mass * G
    MX = W * cx  # first moments about the origin, in cell units
    MY = W * cy
    if loads:
        arr = np.asarray(loads, dtype=np.float64).reshape(-1, 4)
        b = arr[:, 0].astype(np.int64)
        np.add.at(W, b, arr[:, 1])
        np.add.at(MX, b, arr[:, 1] * arr[:, 2])
        np.add.at(MY, b, arr[:, 1] * arr[:, 3])
    pc = geo.pt_conn
    if len(pc) == 0:
        return None
    pu = geo.conn_u[pc]
    pl = geo.conn_l[pc]
    qx = geo.conn_x[pc] + geo.pt_dx
    qy = geo.conn_y[pc] + geo.pt_dy
    support = np.zeros(len(pc))
    k = np.bincount(pu, minlength=n)
    if (k == 0).any():
        return None  # a brick without support from below
    pz = ba.z[pu]
    order = np.argsort(-pz, kind="stable")
    zs = pz[order]
    bounds = np.flatnonzero(np.diff(zs)) + 1
    for seg in np.split(order, bounds):
        u = pu[seg]
        rx = qx[seg] - cx[u]
        ry = qy[seg] - cy[u]
        bricks, inv = np.unique(u, return_inverse=True)
        nb = len(bricks)
        kb = k[bricks].astype(np.float64)
        srx = np.bincount(inv, rx, nb)
        sry = np.bincount(inv, ry, nb)
        S = np.empty((nb, 3, 3))
        S[:, 0, 0] = kb
        S[:, 0, 1] = S[:, 1, 0] = srx
        S[:, 0, 2] = S[:, 2, 0] = sry
        S[:, 1, 1] = np.bincount(inv, rx * rx, nb)
        S[:, 1, 2] = S[:, 2, 1] = np.bincount(inv, rx * ry, nb)
        S[:, 2, 2] = np.bincount(inv, ry * ry, nb)
        w = W[bricks]
        if (w <= 0).any():
            return None
        mx = MX[bricks] / w - cx[bricks]
        my = MY[bricks] / w - cy[bricks]
        rhs = np.stack([np.zeros(nb), mx - srx / kb, my - sry / kb], axis=1)
        try:
            mu = np.linalg.solve(S, rhs[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:
            return None
        lam = 1.0 / kb[inv] + mu[inv, 0] + mu[inv, 1] * rx + mu[inv, 2] * ry
        bad = np.bincount(inv, lam < 0, nb) > 0
        if bad.any():
            sel = bad[inv]
            sub_inv = np.cumsum(bad)[inv[sel]] - 1
            fixed = _max_entropy(rx[sel], ry[sel], sub_inv, mx[bad], my[bad])
            if fixed is None:
                return None
            lam[sel] = fixed
        force = w[inv] * lam
        support[seg] = force
        low = pl[seg]
        on = low >= 0
        if on.any():
            lb = low[on]
            f = force[on]
            np.add.at(W, lb, f)
            np.add.at(MX, lb, f * qx[seg][on])
            np.add.at(MY, lb, f * qy[seg][on])
    return support


def _max_entropy(rx, ry, inv, tx, ty, iters: int = 60) -> np.ndarray | None:
    """Strictly positive weights ``p`` per group (``sum p = 1``) with ``sum p r = t``: the
    maximum-entropy distribution ``p ~ exp(theta . r)``, by Newton's method on ``theta``
    (vectorized over the groups). None if some target is not inside its points' hull."""
    nb = len(tx)
    for r, tt in ((rx, tx), (ry, ty)):  # outside the bounding box: surely outside the hull
        lo = np.full(nb, np.inf)
        hi = np.full(nb, -np.inf)
        np.minimum.at(lo, inv, r)
        np.maximum.at(hi, inv, r)
        if ((tt <= lo) | (tt >= hi)).any():
            return None
    theta = np.zeros((nb, 2))
    t = np.stack([tx, ty], axis=1)
    scale = np.maximum(np.abs(rx).max(), np.abs(ry).max())
    for _ in range(iters):
        e = theta[inv, 0] * rx + theta[inv, 1] * ry
        emax = np.full(nb, -np.inf)
        np.maximum.at(emax, inv, e)
        w = np.exp(e - emax[inv])
        p = w / np.bincount(inv, w, nb)[inv]
        m = np.stack([np.bincount(inv, p * rx, nb), np.bincount(inv, p * ry, nb)], axis=1)
        g = m - t
        if np.abs(g).max() <= MOMENT_TOL:
            return p
        cxx = np.bincount(inv, p * rx * rx, nb) - m[:, 0] ** 2
        cxy = np.bincount(inv, p * rx * ry, nb) - m[:, 0] * m[:, 1]
        cyy = np.bincount(inv, p * ry * ry, nb) - m[:, 1] ** 2
        det = cxx * cyy - cxy * cxy
        if (det <= 1e-300).any():
            return None
        step = np.stack(
            [(cyy * g[:, 0] - cxy * g[:, 1]) / det, (cxx * g[:, 1] - cxy * g[:, 0]) / det], axis=1
        )
        norm = np.abs(step).max(axis=1, keepdims=True) * scale
        theta -= step * np.minimum(1.0, 4.0 / np.maximum(norm, 1e-300))
    return None
