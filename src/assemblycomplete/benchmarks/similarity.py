"""Benchmark of the similarity metrics (against its performance targets).

:func:`run` builds two different ~800-brick structures on the 48^3 workspace,
deterministically from a seed, by placing catalogue bricks with ``Assembly.add``
(solid-walled buildings laid course by course, like a person would build them), then
times

- ``S_com`` of the pair with the vectorized one-shot path
  (:func:`assemblycomplete.geometry.similarity.s_com`) beside its plain oracle
  (:func:`assemblycomplete.geometry.similarity.oracle.oracle_s_com`: all-pairs distances in
  bounded chunks, components by breadth-first search), and checks both give the same answer;
- :meth:`assemblycomplete.geometry.similarity.IncrementalSimilarity.score_candidates` on every
  hooking placement (the environment's in-grid, boundary, collision and hooking mask rules)
  around the 600-brick state of the first structure,
  beside recomputing ``S_com`` from scratch for each candidate (timed on a sample and
  scaled to the whole batch; the keys say so).
"""

from __future__ import annotations

import math
import time

import numpy as np
from assemblycomplete.env.masks import (
    allowed_region,
    boundary_mask,
    candidate_cells,
    collision_mask,
    hooking_mask,
)
from assemblycomplete.geometry.assembly import Assembly, Brick
from assemblycomplete.geometry.bricks import CATALOGUE
from assemblycomplete.geometry.similarity import IncrementalSimilarity, s_com
from assemblycomplete.geometry.similarity.oracle import oracle_s_com
from scipy import ndimage

GRID = (48, 48, 48)


# --------------------------------------------------------------------------------------
# realistic structures
# --------------------------------------------------------------------------------------
def _fill_layer(assembly: Assembly, mask: np.ndarray, z: int, rng: np.random.Generator) -> None:
    """Cover the cells of ``mask`` (2-D) in layer ``z`` with catalogue bricks, scanning in
    alternating directions so that courses interlock like a running bond."""
    free = mask & ~assembly.occupancy[:, :, z]
    big_first = sorted(CATALOGUE, key=lambda t: -t.cells)
    along_x = z % 2 == 0
    cells = np.argwhere(free)
    order = np.lexsort((cells[:, 0], cells[:, 1])) if along_x else np.lexsort((cells[:, 1], cells[:, 0]))
    if z % 4 >= 2:
        order = order[::-1]
    gx, gy = mask.shape
    for x, y in cells[order]:
        if not free[x, y]:
            continue
        types = list(big_first)
        if rng.random() < 0.35:  # some variety in brick choice
            types = types[int(rng.integers(1, 4)) :] + types[: int(rng.integers(1, 4))]
        for bt in types:
            oris = (1, 0) if along_x else (0, 1)
            placed = False
            for ori in oris if not bt.square else (0,):
                sx, sy = bt.footprint(ori)
                # anchor so that (x, y) is the corner reached first by the scan direction
                x0 = x if z % 4 < 2 else x - sx + 1
                y0 = y if z % 4 < 2 else y - sy + 1
                if x0 < 0 or y0 < 0 or x0 + sx > gx or y0 + sy > gy:
                    continue
                if free[x0 : x0 + sx, y0 : y0 + sy].all():
                    assembly.add(Brick(bt.name, int(x0), int(y0), z, ori))
                    free[x0 : x0 + sx, y0 : y0 + sy] = False
                    placed = True
                    break
            if placed:
                break


def _rect(shape: tuple[int, int], x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    m = np.zeros(shape, dtype=bool)
    m[x0:x1, y0:y1] = True
    return m


def build_structure(kind: str, seed: int = 0, bricks: int = 800, grid=GRID) -> Assembly:
    """A deterministic building of about ``bricks`` bricks, laid course by course.

    ``kind = "house"``: a rectangular house with 2-cell walls on a solid floor, door and
    window openings. ``kind = "tower"``: an L-shaped hall with 3-cell walls, an inner
    cross wall, and a tower that rises above it, stepping in.
    """
    rng = np.random.default_rng(seed)
    gx, gy, gz = grid
    shape2 = (gx, gy)
    asm = Assembly(grid, name=f"bench-{kind}-{seed}")
    if kind == "house":
        w = int(rng.integers(round(0.54 * gx), round(0.69 * gx)))
        d = int(rng.integers(round(0.54 * gy), round(0.69 * gy)))
        x0, y0 = (gx - w) // 2, (gy - d) // 2
        outer = _rect(shape2, x0, y0, x0 + w, y0 + d)
        inner = _rect(shape2, x0 + 2, y0 + 2, x0 + w - 2, y0 + d - 2)
        walls = outer & ~inner
        door = _rect(shape2, x0 + w // 2 - 2, y0, x0 + w // 2 + 2, y0 + 2)
        windows = _rect(shape2, x0, y0 + 4, x0 + 2, y0 + 10) | _rect(shape2, x0 + w - 2, y0 + d - 10, x0 + w, y0 + d - 4)
        z = 0
        _fill_layer(asm, outer, z, rng)
        z = 1
        while len(asm) < bricks and z < gz:
            layer = walls.copy()
            if z <= 6:
                layer &= ~door
            if 3 <= z % 12 <= 7:
                layer &= ~windows
            _fill_layer(asm, layer, z, rng)
            z += 1
    elif kind == "tower":
        w = int(rng.integers(round(0.62 * gx), round(0.77 * gx)))
        d = int(rng.integers(round(0.62 * gy), round(0.77 * gy)))
        x0, y0 = (gx - w) // 2, (gy - d) // 2
        hall = _rect(shape2, x0, y0, x0 + w, y0 + d // 2) | _rect(shape2, x0, y0, x0 + w // 2, y0 + d)
        inside = ndimage.binary_erosion(hall, iterations=3)
        cross = _rect(shape2, x0 + w // 4 - 1, y0, x0 + w // 4 + 2, y0 + d)
        hall_walls = (hall & ~inside) | (cross & hall)
        tx, ty = x0 + 2, y0 + 2
        side = max(6, round(0.3 * min(gx, gy)))
        hall_height = max(3, gz // 5)
        z = 0
        while len(asm) < bricks and z < gz:
            if z < hall_height:
                layer = hall_walls
            else:
                step = min(side // 4, (z - hall_height) // 5)
                t = _rect(shape2, tx + step, ty + step, tx + side - step, ty + side - step)
                layer = t & ~ndimage.binary_erosion(t, iterations=2)
            _fill_layer(asm, layer, z, rng)
            z += 1
    else:
        raise ValueError(f"unknown structure kind {kind!r} (known: house, tower)")
    return asm


# --------------------------------------------------------------------------------------
# candidate placements (the environment's rules 1-3 and 5)
# --------------------------------------------------------------------------------------
def hooking_candidates(current: np.ndarray, target: np.ndarray, tol: int = 1) -> list[np.ndarray]:
    """Cells ``(n, k, 3)`` of every placement that the environment's mask rules 1-3 and 5
    allow (:mod:`assemblycomplete.env.masks`: in grid, inside the target dilated by ``tol``
    cells (cube), free, and hooked: z = 0 or a cell directly above or below a filled one),
    all bricks in stock; one array per brick type and orientation that has any, in channel
    order (:func:`~assemblycomplete.env.masks.candidate_cells`)."""
    current = np.asarray(current, dtype=bool)
    allowed = allowed_region(target, tol)
    valid = boundary_mask(allowed) & collision_mask(current) & hooking_mask(current)
    return candidate_cells(*np.nonzero(valid))


# --------------------------------------------------------------------------------------
# the benchmark
# --------------------------------------------------------------------------------------
def _median_ms(fn, repeats: int) -> tuple[float, object]:
    times = []
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3), result


def _warm_step(first: Assembly, target: np.ndarray, groups: list[np.ndarray], state_bricks: int,
               repeats: int) -> tuple[float, object]:
    """One step of an episode, timed: the previous state scored its candidates (cache warm),
    then the next brick is added and the new state's candidates (``groups``) are scored.
    Returns the median time in ms and the last scores."""
    before = Assembly(first.grid_size, first.bricks[: state_bricks - 1])
    warm = IncrementalSimilarity(target, current=before.occupancy)
    warm.score_candidates(hooking_candidates(before.occupancy, target))
    last = first.bricks[state_bricks - 1].cells()
    step_times, step_scores = [], None
    for _ in range(repeats):
        trial = warm.copy()
        t0 = time.perf_counter()
        trial.add(last)
        step_scores = trial.score_candidates(groups)
        step_times.append(time.perf_counter() - t0)
    return float(np.median(step_times) * 1e3), step_scores


def run(
    repeats: int = 20,
    seed: int = 0,
    reference_repeats: int | None = None,
    reference_candidates: int = 64,
    state_bricks: int = 600,
) -> dict:
    """Time ``S_com`` (vectorized vs its oracle) and candidate scoring (incremental vs
    per-candidate recomputation). See the module docstring; keys in ``docs/similarity.md``."""
    if repeats < 1:
        raise ValueError("repeats must be at least 1")
    ref_repeats = reference_repeats if reference_repeats is not None else max(1, min(repeats, 5))
    first = build_structure("house", seed)
    second = build_structure("tower", seed + 1)
    a, b = first.occupancy, second.occupancy

    fast_ms, fast = _median_ms(lambda: s_com(a, b), repeats)
    ref_ms, ref = _median_ms(lambda: oracle_s_com(a, b), ref_repeats)

    # candidate scoring around the state_bricks-brick state of the first structure
    state = Assembly(first.grid_size, first.bricks[:state_bricks])
    target = first.occupancy
    groups = hooking_candidates(state.occupancy, target)
    n_cand = int(sum(len(g) for g in groups))
    inc = IncrementalSimilarity(target, current=state.occupancy)
    inc.cache = False  # cold: every candidate computed
    cand_ms, scores = _median_ms(lambda: inc.score_candidates(groups), repeats)

    step_ms, step_scores = _warm_step(first, target, groups, state_bricks, repeats)

    flat = [c for g in groups for c in g]
    rng = np.random.default_rng(seed)
    m = min(reference_candidates, n_cand)
    sample = np.sort(rng.choice(n_cand, size=m, replace=False)) if m else np.zeros(0, int)

    def recompute() -> np.ndarray:
        out = np.empty(len(sample))
        for i, j in enumerate(sample):
            grid = state.occupancy.copy()
            c = flat[j]
            grid[c[:, 0], c[:, 1], c[:, 2]] = True
            out[i] = s_com(grid, target)
        return out

    sample_ms, sample_ref = _median_ms(recompute, ref_repeats)
    scale = n_cand / m if m else 0.0
    cand_same = bool(
        np.all(np.abs(np.asarray(scores)[sample] - np.asarray(sample_ref)) <= 1e-9)
        and np.all(np.abs(np.asarray(step_scores) - np.asarray(scores)) <= 1e-9)
    )
    return {
        "median_ms": fast_ms,
        "reference_median_ms": ref_ms,
        "ratio": ref_ms / fast_ms if fast_ms > 0 else math.inf,
        "same_answer": bool(abs(float(fast) - float(ref)) <= 1e-9),
        "s_com": float(fast),
        "bricks": [len(first), len(second)],
        "voxels": [int(a.sum()), int(b.sum())],
        "repeats": repeats,
        "reference_repeats": ref_repeats,
        "state_bricks": len(state),
        "candidates": n_cand,
        "candidates_median_ms": cand_ms,
        "candidates_reference_median_ms": sample_ms * scale,
        "candidates_reference_sampled": int(m),
        "candidates_ratio": (sample_ms * scale) / cand_ms if cand_ms > 0 else math.inf,
        "candidates_step_median_ms": step_ms,
        "candidates_same_answer": cand_same,
    }


def episode(seed: int = 0, kind: str = "house", phases=(1, 100, 300, 600)) -> dict:
    """The similarity mask's cost over a whole build of ``build_structure(kind, seed)``.

    At every step: all hooking placements of the current state are scored with
    :meth:`IncrementalSimilarity.score_candidates` (cache on), then the next brick of
    the build is added. Returns, per phase of the build (``phases`` are the brick counts
    where a new phase starts), the median number of candidates and the median and
    largest step time (score + add) in ms, and the total time in s."""
    full = build_structure(kind, seed)
    target = full.occupancy
    sim = IncrementalSimilarity(target)
    state = Assembly(full.grid_size)
    rows = []
    for brick in full.bricks:
        groups = hooking_candidates(state.occupancy, target)
        t0 = time.perf_counter()
        sim.score_candidates(groups)
        t1 = time.perf_counter()
        sim.add(brick.cells())
        t2 = time.perf_counter()
        state.add(brick)
        rows.append((sum(len(g) for g in groups), (t1 - t0) * 1e3, (t2 - t1) * 1e3))
    r = np.array(rows)
    edges = [0, *phases, len(r)]
    out: dict = {"kind": kind, "bricks": len(full), "phases": []}
    for lo, hi in zip(edges[:-1], edges[1:]):
        part = r[lo:hi]
        if len(part) == 0:
            continue
        step = part[:, 1] + part[:, 2]
        out["phases"].append(
            {
                "bricks": [int(lo), int(hi - 1)],
                "candidates_median": float(np.median(part[:, 0])),
                "score_median_ms": float(np.median(part[:, 1])),
                "add_median_ms": float(np.median(part[:, 2])),
                "step_median_ms": float(np.median(step)),
                "step_max_ms": float(step.max()),
            }
        )
    out["total_s"] = float((r[:, 1] + r[:, 2]).sum() / 1e3)
    return out
