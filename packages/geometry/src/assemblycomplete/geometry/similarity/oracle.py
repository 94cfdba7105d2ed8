"""The plain oracles of the similarity metrics: straight from the definitions, no distance
transforms, no labelling, no incremental state.

They check :mod:`.metrics` and :mod:`.incremental` (tests) and are the oracle side of the
similarity benchmark (:mod:`assemblycomplete.benchmarks.similarity`). Named ``oracle_*`` like
the other plain oracles of the project (the environment's and the stability solver's).

- :func:`oracle_nearest_sum`: all-pairs distances in bounded chunks;
- :func:`oracle_chamfer`, :func:`oracle_components` (breadth-first search, one voxel at a
  time), :func:`oracle_density` (from the cell list), :func:`oracle_s_com`.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

__all__ = ["oracle_chamfer", "oracle_components", "oracle_density", "oracle_nearest_sum", "oracle_s_com"]


def _cells(v) -> np.ndarray:
    v = np.asarray(v)
    return np.argwhere(v) if v.ndim == 3 else v.reshape(-1, 3)


def oracle_nearest_sum(src, dst, chunk: int = 512) -> float:
    """Sum over ``src`` of the distance to the nearest point of ``dst``, from all pairs,
    ``chunk`` rows at a time (memory ``chunk * len(dst)``)."""
    ps = _cells(src).astype(np.float64)
    pd = _cells(dst).astype(np.float64)
    total = 0.0
    for s in range(0, len(ps), chunk):
        block = ps[s : s + chunk]
        d2 = ((block[:, None, :] - pd[None, :, :]) ** 2).sum(axis=2)
        total += float(np.sqrt(d2.min(axis=1)).sum())
    return total


def oracle_chamfer(a, b, chunk: int = 512) -> float:
    """``D_CD(a, b)`` from all pairs; ``inf`` if either set is empty."""
    pa, pb = _cells(a), _cells(b)
    if len(pa) == 0 or len(pb) == 0:
        return math.inf
    return 0.5 * (
        oracle_nearest_sum(pa, pb, chunk) / len(pa) + oracle_nearest_sum(pb, pa, chunk) / len(pb)
    )


def oracle_components(grid: np.ndarray) -> int:
    """6-connected components by breadth-first search, one voxel at a time."""
    grid = np.asarray(grid, dtype=bool)
    filled = {tuple(int(c) for c in p) for p in np.argwhere(grid)}
    seen: set[tuple[int, int, int]] = set()
    count = 0
    for start in filled:
        if start in seen:
            continue
        count += 1
        seen.add(start)
        todo = deque([start])
        while todo:
            x, y, z = todo.popleft()
            for n in ((x + 1, y, z), (x - 1, y, z), (x, y + 1, z), (x, y - 1, z), (x, y, z + 1), (x, y, z - 1)):
                if n in filled and n not in seen:
                    seen.add(n)
                    todo.append(n)
    return count


def oracle_density(grid: np.ndarray) -> float:
    """``|V| / volume(bbox(V))`` from the cell list; 0 for the empty set."""
    cells = np.argwhere(grid)
    if len(cells) == 0:
        return 0.0
    ext = cells.max(axis=0) - cells.min(axis=0) + 1
    return len(cells) / float(np.prod(ext))


def oracle_s_com(a: np.ndarray, b: np.ndarray, alpha: float = 0.5, beta: float = 0.5) -> float:
    """``S_com`` straight from the definitions, no distance transforms."""
    if not np.any(a) or not np.any(b):
        return 0.0

    def ratio(x: float, y: float) -> float:
        return 0.0 if x <= 0 or y <= 0 else 1.0 - abs(x - y) / max(x, y)

    comp = ratio(oracle_components(a), oracle_components(b))
    dens = ratio(oracle_density(a), oracle_density(b))
    return alpha * math.exp(-oracle_chamfer(a, b)) + beta * 0.5 * (comp + dens)
