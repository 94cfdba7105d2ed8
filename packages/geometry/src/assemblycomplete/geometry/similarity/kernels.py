"""The vectorized kernels of :class:`~.incremental.IncrementalSimilarity`.

Squared lattice distances from target cells to candidate boxes or cell sets, the blocked
(pruned) and dense chamfer sums built on them, and the component count of ``V ∪ C`` per
candidate. Every function works on whole batches of candidates; none loops over voxels.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = [
    "blocked_sums",
    "box_d2",
    "candidate_components",
    "cells_d2",
    "dense_sums",
    "pieces",
    "ratio_array",
]

Term = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""``term(rows, sel)``: a block's contribution for candidates ``rows`` and target cells ``sel``."""


def blocked_sums(lo: np.ndarray, hi: np.ndarray, q: np.ndarray, thr_d2: np.ndarray, term: Term, *,
                 shape: tuple[int, int, int], tile: int, chunk_elements: int, dense_fraction: float) -> np.ndarray:
    """``out[j] = sum over the blocks`` of ``term(rows, sel)``: candidates (boxes
    ``[lo, hi]``, inclusive) are grouped in blocks (same layer, corner in one
    ``tile x tile`` tile); for each block, ``sel`` are the cells ``q`` whose squared
    distance to the block's bounding box is below ``thr_d2`` (the only cells where a
    candidate of the block can matter), ``rows`` the block's candidates. Chunks of blocks
    where more than ``dense_fraction`` of the pairs are in reach are computed densely;
    ``chunk_elements`` bounds the block x cell elements of one chunk."""
    n = len(lo)
    out = np.zeros(n)
    if n == 0 or len(q) == 0:
        return out
    lo64 = lo.astype(np.int64)
    key = (lo64[:, 2] * (shape[0] // tile + 1) + lo64[:, 0] // tile) * (
        shape[1] // tile + 1
    ) + lo64[:, 1] // tile
    order = np.argsort(key, kind="stable")
    _, starts = np.unique(key[order], return_index=True)
    ends = np.append(starts[1:], n)
    block_lo = np.minimum.reduceat(lo[order], starts, axis=0)
    block_hi = np.maximum.reduceat(hi[order], starts, axis=0)
    per = max(1, chunk_elements // len(q))
    every = np.arange(len(q))
    for s in range(0, len(starts), per):
        e = min(len(starts), s + per)
        reach = box_d2(block_lo[s:e], block_hi[s:e], q) < thr_d2[None, :]
        if reach.mean() > dense_fraction:
            # little to prune: all of these blocks' candidates against every cell
            rows_all = order[starts[s] : ends[e - 1]]
            for r in range(0, len(rows_all), per):
                rows = rows_all[r : r + per]
                out[rows] = term(rows, every)
            continue
        for b in np.flatnonzero(reach.any(axis=1)):
            rows = order[starts[s + b] : ends[s + b]]
            out[rows] = term(rows, np.flatnonzero(reach[b]))
    return out


def dense_sums(cand, lo_c, hi_c, is_box: bool, q: np.ndarray, q_d2: np.ndarray, *, dtype,
               chunk_elements: int) -> np.ndarray:
    """``sum_q sqrt(min(q_d2, d_C(q)^2))`` over all ``q`` for every candidate (boxes
    ``[lo_c, hi_c)`` when ``is_box``, else the cells ``cand``), in chunks of at most
    ``chunk_elements`` candidate x cell elements, distances in ``dtype``."""
    n = len(lo_c)
    k = 1 if is_box else cand.shape[1]
    out = np.empty(n)
    per = max(1, chunk_elements // (len(q) * (1 if is_box else k)))
    for s in range(0, n, per):
        e = min(n, s + per)
        if is_box:
            d2 = box_d2(lo_c[s:e].astype(dtype), (hi_c[s:e] - 1).astype(dtype), q)
        else:
            d2 = cells_d2(cand[s:e].astype(dtype), q)
        np.minimum(d2, q_d2[None, :], out=d2)
        out[s:e] = np.sqrt(d2, dtype=np.float64).sum(axis=1)
    return out


def candidate_components(labels: np.ndarray, cc: int, cand: np.ndarray, is_box: bool) -> np.ndarray:
    """``CC(V ∪ C_j)`` for every candidate: CC(V) - (V components C touches) + (pieces).

    ``labels``: V's component labels on the grid padded by one empty cell on every side;
    ``cc``: their count."""
    n, k, _ = cand.shape
    px, py, pz = labels.shape
    centre = ((cand[..., 0] + 1) * py + cand[..., 1] + 1) * pz + cand[..., 2] + 1  # padded grid
    steps = np.array([py * pz, -py * pz, pz, -pz, 1, -1], dtype=np.int64)
    lab = labels.ravel()[centre[:, :, None] + steps].reshape(n, k, 6)
    if cc == 0:
        touched = np.zeros(n, dtype=np.int64)
    elif cc <= 3:  # few components: one pass per label beats a sort
        flat = lab.reshape(n, k * 6)
        touched = sum((flat == label).any(axis=1).astype(np.int64) for label in range(1, cc + 1))
    else:
        flat = np.sort(lab.reshape(n, k * 6), axis=1)
        distinct = (flat > 0) & np.concatenate(
            [np.ones((n, 1), bool), flat[:, 1:] != flat[:, :-1]], axis=1
        )
        touched = distinct.sum(axis=1)
    if is_box:
        count = np.ones(n, dtype=np.int64)
    else:
        count = pieces(cand, lab)
    return cc - touched + count


def box_d2(lo: np.ndarray, hi: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Squared distance ``(m, len(q))`` from each cell ``q`` to the nearest cell of each
    box ``[lo, hi]`` (inclusive corners): the distance to the clamped point, a lattice point.

    Written with preallocated buffers and row-broadcast operands only: numpy's fast
    inner loops (a scalar or column operand in the innermost dimension is several
    times slower)."""
    m, nq = len(lo), len(q)
    dtype = q.dtype
    zero = np.zeros((1, nq), dtype=dtype)
    d2 = np.empty((m, nq), dtype=dtype)
    a = np.empty((m, nq), dtype=dtype)
    b = np.empty((m, nq), dtype=dtype)
    for axis in range(3):
        qa = np.ascontiguousarray(q[:, axis])[None, :]
        np.subtract(np.ascontiguousarray(lo[:, axis : axis + 1]), qa, out=a)
        np.subtract(qa, np.ascontiguousarray(hi[:, axis : axis + 1]), out=b)
        np.maximum(a, b, out=a)
        np.maximum(a, zero, out=a)
        if axis == 0:
            np.multiply(a, a, out=d2)
        else:
            np.multiply(a, a, out=a)
            np.add(d2, a, out=d2)
    return d2


def cells_d2(cells: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Squared distance ``(m, len(q))`` from each cell ``q`` to the nearest of each
    candidate's cells (``(m, k, 3)``)."""
    d2 = None
    for j in range(cells.shape[1]):
        a = None
        for axis in range(3):
            t = cells[:, j, axis, None] - q[None, :, axis]
            t *= t
            a = t if a is None else a + t
        d2 = a if d2 is None else np.minimum(d2, a)
    return d2


def ratio_array(x: np.ndarray, y: float) -> np.ndarray:
    """Vectorized :func:`~.metrics.ratio_similarity` of an array against one value."""
    if y <= 0:
        return np.zeros(len(x))
    safe = np.where(x > 0, x, 1.0)
    return np.where(x > 0, 1.0 - np.abs(x - y) / np.maximum(safe, y), 0.0)


def pieces(cand: np.ndarray, lab: np.ndarray) -> np.ndarray:
    """Components of the graph on each candidate's cells, two cells linked when 6-adjacent
    or touching one and the same component of V (``lab``: their neighbours' labels)."""
    n, k, _ = cand.shape
    diff = np.abs(cand[:, :, None, :] - cand[:, None, :, :]).sum(axis=3)
    link = diff <= 1  # adjacent or the same cell
    for a in range(6):
        la = lab[:, :, a]
        for b in range(6):
            lb = lab[:, :, b]
            link |= (la[:, :, None] == lb[:, None, :]) & (la[:, :, None] > 0)
    # transitive closure by repeated squaring
    reach = link.astype(np.float32)
    for _ in range(max(1, int(math.ceil(math.log2(max(k, 2)))))):
        reach = np.minimum(reach @ reach, 1.0)
    reach = reach > 0
    # a cell is a component's representative if no lower-index cell reaches it
    lower = np.tril(np.ones((k, k), dtype=bool), -1)  # lower[i, j]: j < i
    reached_by_lower = (reach & lower[None, :, :]).any(axis=2)
    return (~reached_by_lower).sum(axis=1).astype(np.int64)
