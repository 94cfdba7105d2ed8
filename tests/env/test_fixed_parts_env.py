"""The completion environment with fixed parts (foreign LDraw parts) in the input: the masks see
their cells, the agent never moves them, and the stability mask rule counts their weight."""

from __future__ import annotations

import numpy as np
from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask, EnvConfig
from assemblycomplete.geometry import formats

from tests.conftest import LDRAW_DATA


def _task() -> CompletionTask:
    model = formats.load(LDRAW_DATA / "plate_on_brick.ldr", ldraw_library=LDRAW_DATA / "library")
    asm = model.translated(2, 2, 0, grid_size=(12, 12, 6))
    target = np.zeros(asm.grid_size, dtype=bool)
    target[2:6, 2:6, 0:2] = True  # a 4x4x2 block around the input
    return CompletionTask(asm, target, name="plate_on_brick")


def _footprint_cells(env, action) -> np.ndarray:
    p = env.decode(action)
    fx, fy = p.footprint
    g = np.zeros(env.task.grid_size, bool)
    g[p.x : p.x + fx, p.y : p.y + fy, p.z] = True
    return g


def test_no_valid_action_overlaps_a_fixed_part_and_the_collision_rule_says_why():
    env = AssemblyCompleteEnv(_task(), config=EnvConfig(grid_size=(12, 12, 6)))
    env.reset(seed=0)
    fixed = env.assembly.fixed_occupancy
    assert fixed.sum() == 6
    valid = env.valid_actions()
    assert len(valid)
    assert not any((_footprint_cells(env, a) & fixed).any() for a in valid)
    on_plate = env.layout.encode(0, 0, 2, 2, 1)  # a 1x1 in the plate's cell
    assert env.broken_rule(on_plate)[0] == "collision"
    beside = env.layout.encode(0, 0, 4, 2, 1)  # a 1x1 on the brick, beside the plate
    assert env.broken_rule(beside)[0] in ("none", "similarity")


def test_an_episode_keeps_the_fixed_parts_and_counts_their_cells():
    task = _task()
    env = AssemblyCompleteEnv(task, config=EnvConfig(grid_size=(12, 12, 6), stability="lazy"))
    env.reset(seed=0)
    s0 = env.s_com
    while True:
        acts, rewards = env.candidate_rewards()
        if not len(acts):
            break
        env.step(int(acts[int(np.argmax(rewards))]))
    assert env.assembly.fixed == task.initial.fixed
    assert (env.assembly.occupancy & task.initial.fixed_occupancy).sum() == 6
    assert env.s_com > s0 and len(env.added) > 0
    assert env.input_stable is True
