"""``assemblycomplete bench masks`` (:func:`run_masks`): the action masks and the exact similarity rule.

The library's big chair without its backrest (about 560 bricks) on the 48^3 workspace, the
whole chair as the target. Rules 1-5 over the full 1,769,472-action space — incrementally after
one placement (what each step costs), from scratch, and by the straightforward per-action loop
— and the exact similarity rule over every surviving candidate (with the scores carried over
from the previous step, as in an episode, and cold) beside recomputing ``S_com`` from scratch
per candidate (timed on a sample of candidates and scaled to all of them; the keys say so).
``same_answer``: all three mask computations agree, and the sampled scores agree to 1e-9.
"""

from __future__ import annotations

import copy
import time
from typing import Any

import numpy as np

from .common import library_file, median_ms


def masks_state():
    """``(state, target)``: the big chair without its backrest, and the whole big chair."""
    from assemblycomplete.geometry import Assembly

    chair = library_file("chair_big").assembly
    state = Assembly(chair.grid_size, [b for b in chair if b.part != "backrest"], name="chair_big without backrest")
    return state, chair.occupancy.copy()


def _time_masks(base, placed, allowed, action, inv_after, repeats: int) -> dict[str, Any]:
    """Rules 1-5 after one placement: incrementally, from scratch and by the per-action oracle."""
    from assemblycomplete.env.actions import N_ORI
    from assemblycomplete.env.masks import geometric_mask
    from assemblycomplete.env.oracle import oracle_geometric_mask

    ch, x, y, z = action
    incremental, result = [], None
    for _ in range(repeats):
        geo = copy.deepcopy(base)
        t0 = time.perf_counter()
        geo.place(ch, x, y, z, int(inv_after[ch // N_ORI]))
        result = geo.valid.ravel().copy()  # the full (n,) mask the step hands on
        incremental.append(time.perf_counter() - t0)
    scratch, scratch_mask = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        scratch_mask = geometric_mask(placed.occupancy, allowed, inv_after).ravel()
        scratch.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    reference_mask = oracle_geometric_mask(placed.occupancy, allowed, inv_after).ravel()
    reference_s = time.perf_counter() - t0
    same = bool(np.array_equal(result, scratch_mask) and np.array_equal(result, reference_mask))
    return {"result": result, "incremental": incremental, "scratch": scratch, "reference_s": reference_s,
            "same": same}


def _time_similarity(base, state, placed, target, action, result, rng, repeats: int, sample: int) -> dict[str, Any]:
    """The similarity rule over every candidate surviving the placement: warm, cold, and the
    oracle's ``S_com`` per candidate on a sample."""
    from assemblycomplete.env.actions import CHANNEL_FOOTPRINTS
    from assemblycomplete.env.masks import candidate_cells
    from assemblycomplete.env.oracle import oracle_s_com_after
    from assemblycomplete.geometry.similarity import IncrementalSimilarity, brick_cells

    ch, x, y, z = action
    shape = (16, *placed.grid_size)

    def groups_of(mask_flat):
        return candidate_cells(*np.unravel_index(np.flatnonzero(mask_flat), shape)), np.flatnonzero(mask_flat)

    groups_before, _ = groups_of(base.valid.ravel())
    groups_after, actions = groups_of(result)
    sim = IncrementalSimilarity(target, current=state.occupancy)
    sim.score_candidates(groups_before)  # the previous step's scores, carried over by add()
    fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[ch])
    sim.add(brick_cells((fx, fy), [[x, y, z]])[0])
    warm, scores = [], None
    for _ in range(repeats):
        s = sim.copy()
        t0 = time.perf_counter()
        scores = s.score_candidates(groups_after)
        warm.append(time.perf_counter() - t0)
    cold = []
    for _ in range(max(3, repeats // 2)):
        s = IncrementalSimilarity(target, current=placed.occupancy)
        t0 = time.perf_counter()
        cold_scores = s.score_candidates(groups_after)
        cold.append(time.perf_counter() - t0)
    pick = np.sort(rng.choice(len(actions), size=min(sample, len(actions)), replace=False))
    t0 = time.perf_counter()
    brute = oracle_s_com_after(placed.occupancy, target, actions[pick], shape)
    per_candidate = (time.perf_counter() - t0) / len(pick)
    same = bool(np.allclose(scores[pick], brute, rtol=0, atol=1e-9) and np.allclose(cold_scores, scores, atol=1e-9))
    return {"candidates": len(actions), "warm": warm, "cold": cold, "sampled": len(pick),
            "per_candidate": per_candidate, "same": same}


def run_masks(repeats: int = 7, seed: int = 0, sample: int = 48) -> dict[str, Any]:
    """The figures of ``bench masks`` (see the module's docstring)."""
    from assemblycomplete.env.actions import N_ORI
    from assemblycomplete.env.masks import GeometricMasks, allowed_region
    from assemblycomplete.geometry import Brick
    from assemblycomplete.geometry.bricks import CATALOGUE

    state, target = masks_state()
    allowed = allowed_region(target, 1)
    inv = np.full(8, 1000)
    base = GeometricMasks(state.occupancy, allowed, inv)
    # one placement: a valid action drawn with the seed (deterministic)
    valid = np.argwhere(base.valid)
    rng = np.random.default_rng(seed)
    action = tuple(int(v) for v in valid[rng.integers(len(valid))])
    ch, x, y, z = action
    placed = state.copy()
    placed.add(Brick(CATALOGUE[ch // N_ORI].name, x, y, z, ch % N_ORI))
    inv_after = inv.copy()
    inv_after[ch // N_ORI] -= 1
    m = _time_masks(base, placed, allowed, action, inv_after, repeats)
    s = _time_similarity(base, state, placed, target, action, m["result"], rng, repeats, sample)
    fast_masks, reference_s, per_candidate = median_ms(m["incremental"]), m["reference_s"], s["per_candidate"]
    return {
        "state_bricks": len(placed),
        "target_cells": int(target.sum()),
        "actions": int(m["result"].size),
        "masks_median_ms": fast_masks,
        "masks_scratch_median_ms": median_ms(m["scratch"]),
        "masks_reference_median_ms": 1000.0 * reference_s,
        "masks_reference_repeats": 1,
        "masks_ratio_reference_over_incremental": 1000.0 * reference_s / fast_masks,
        "masks_ratio_scratch_over_incremental": median_ms(m["scratch"]) / fast_masks,
        "candidates": int(s["candidates"]),
        "similarity_median_ms": median_ms(s["warm"]),
        "similarity_cold_median_ms": median_ms(s["cold"]),
        "similarity_reference_median_ms": 1000.0 * per_candidate * s["candidates"],
        "similarity_reference_sampled": int(s["sampled"]),
        "similarity_reference_per_candidate_ms": 1000.0 * per_candidate,
        "similarity_ratio": 1000.0 * per_candidate * s["candidates"] / median_ms(s["warm"]),
        "masks_same_answer": m["same"],
        "similarity_same_answer": s["same"],
        "same_answer": m["same"] and s["same"],
    }
