"""A small synthetic episode, as the completion pipeline hands it to the evaluation package."""

from __future__ import annotations

from typing import Any

from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.similarity import coverage, s_com

GRID = (12, 12, 8)
# a 4x4 two-layer slab of 2x2 bricks with a 1x2 column on top: the "reference" (target)
TARGET_BRICKS = [Brick("2x2", x, y, z) for z in (0, 1) for x in (2, 4) for y in (2, 4)] + [Brick("1x2", 2, 2, 2)]
INPUT_BRICKS = TARGET_BRICKS[:3]


def brick_dict(b: Brick) -> dict[str, Any]:
    return {"type": b.type, "x": b.x, "y": b.y, "z": b.z, "ori": b.ori}


def target_cells() -> list[list[int]]:
    asm = Assembly(GRID, TARGET_BRICKS)
    return [[int(v) for v in c] for c in zip(*asm.occupancy.nonzero())]


def episode_record(**over: Any) -> dict[str, Any]:
    rec = {
        "schema": "assemblycomplete.episode/1",
        "started": "2026-12-15T15:00:00Z",
        "git_revision": "abc123",
        "hydra_overrides": ["agent=greedy"],
        "config": {"agent": {"name": "greedy"}, "env": {"tol": 1}},
        "agent": "greedy",
        "stability_mode": "lazy",
        "grid_size": list(GRID),
        "input": {"file": "examples/slab.json", "name": "slab_incomplete",
                  "bricks": [brick_dict(b) for b in INPUT_BRICKS], "stable": True},
        "reference": {"name": "slab", "category": "slab", "source": "library"},
        "transform": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
        "target": {"cells": target_cells()},
        "allowed": {"tol": 1},
        "truth": {"name": "slab", "cells": target_cells()},
    }
    rec.update(over)
    return rec


def step_records(n: int | None = None) -> list[dict[str, Any]]:
    """The steps that complete the slab, with the real S_com and overlap after each."""
    target = Assembly(GRID, TARGET_BRICKS).occupancy
    todo = TARGET_BRICKS[len(INPUT_BRICKS):]
    n = len(todo) if n is None else n
    placed = list(INPUT_BRICKS)
    out = []
    prev = s_com(Assembly(GRID, placed).occupancy, target)
    for i, b in enumerate(todo[:n]):
        placed.append(b)
        occ = Assembly(GRID, placed).occupancy
        sc = s_com(occ, target)
        out.append({
            "index": i, "action": 1000 + i, "brick": brick_dict(b), "reward": sc - prev, "s_com": sc,
            "overlap": coverage(occ, target), "valid_actions": 50 - i, "stability_max_score": 0.01 * i,
            "refused": i % 2,
            "seconds": {"masks": 0.01, "similarity": 0.02, "policy": 0.003, "stability": 0.004, "step": 0.05},
        })
        prev = sc
    return out


def result_record(steps: list[dict[str, Any]]) -> dict[str, Any]:
    bricks = INPUT_BRICKS + [Brick(**s["brick"]) for s in steps]
    return {
        "bricks": [brick_dict(b) for b in bricks],
        "bricks_given": len(INPUT_BRICKS), "bricks_added": len(steps),
        "terminated": True, "truncated": False, "interrupted": False,
        "metrics": {"initial_s_com": 0.5, "final_s_com": steps[-1]["s_com"] if steps else 0.5, "iou": 1.0,
                    "coverage": 1.0, "truth_iou": 1.0, "truth_s_com": 1.0},
        "stability": {"stable": True, "max_score": 0.3, "scores": [0.3 * i / len(bricks) for i in range(len(bricks))],
                      "input_stable": True},
        "seconds": {"match": 1.5, "target": 0.1, "episode": 0.4, "stability": 0.05, "total": 2.1},
    }


def write_log(path, steps: list[dict[str, Any]] | None = None, *, result: bool = True, scene: bool = True,
              **episode: Any) -> list[dict[str, Any]]:
    """Write an episode log of ``steps`` (default: all of :func:`step_records`); returns the steps."""
    from assemblycomplete.evaluation.episode_log import EpisodeWriter

    steps = step_records() if steps is None else steps
    with EpisodeWriter(path, episode_record(**episode), scene=scene) as log:
        for s in steps:
            log.step(s)
        if result:
            log.result(result_record(steps))
    return steps
