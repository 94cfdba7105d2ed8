"""The exact stability mask (``env.stability=exact``) against the plain per-candidate check, and
lazy against exact for the greedy agent, on random standing structures and random targets.

The reference check of a candidate is a fresh one-shot StableLego LP (``analyze(...,
shortcuts=False)``) of the structure with the candidate added: no incremental model, no
certificate, no necessary test. The random structures are clutch structures (overhangs,
cantilevers, bridges with loads), so many candidates collapse and the necessary test fires.
"""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask, stability_protocol
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.stability import analyze
from greedy_runs import greedy_episode

GRID = (10, 6, 7)


def random_structure(rng) -> Assembly:
    """A standing structure of 3-6 bricks grown upwards on narrow supports: each brick rests on
    the one before it, shifted by up to a stud (overhangs that need clutch), sometimes a load
    block on top."""
    X, Y, Z = GRID
    while True:
        asm = Assembly(GRID)
        x, y = int(rng.integers(3, 6)), int(rng.integers(1, 3))
        for z in range(int(rng.integers(3, 6))):
            kind = str(rng.choice(["1x1", "1x2", "1x1", "2x2", "1x4"]))
            x = int(np.clip(x + rng.integers(-1, 2), 0, X - 4))
            y = int(np.clip(y + rng.integers(-1, 2), 0, Y - 4))
            brick = Brick(kind, x, y, z, ori=int(rng.integers(0, 2)))
            if asm.can_add(brick):
                asm.add(brick)
        if rng.random() < 0.3 and len(asm):
            top = asm[len(asm) - 1]
            load = Brick("load2x2", top.x, top.y, top.z + 1)
            if asm.can_add(load):
                asm.add(load)
        if len(asm) >= 3 and analyze(asm, shortcuts=False, canonical=False).stable:
            return asm


def random_task(rng) -> CompletionTask:
    """The structure and, as the target, a random slab over its top (two layers): candidates
    hanging off the top brick, some of which the structure cannot hold."""
    init = random_structure(rng)
    target = init.occupancy.copy()
    X, Y, Z = GRID
    top = max(b.z for b in init.bricks) + 1
    z0 = min(top, Z - 2)
    x0, y0 = int(rng.integers(0, 3)), int(rng.integers(0, 2))
    target[x0 : x0 + int(rng.integers(5, 9)), y0 : y0 + int(rng.integers(3, 6)), z0 : z0 + 2] = True
    return CompletionTask(init, target, name="random")


def stair_task() -> CompletionTask:
    """StableLego's stair of 19 2x4 bricks stepping out by two studs (it stands, largest score
    0.90; the 20th step fails by 0.55 % under both rules) with the next steps in the target:
    candidates at its end need more clutch than any equilibrium has (the necessary test's
    refusals)."""
    grid = (48, 6, 22)
    init = Assembly(grid, [Brick("2x4", 2 * z, 1, z, ori=1) for z in range(19)], name="stair_19")
    target = init.occupancy.copy()
    target[38:45, 0:4, 19:20] = True
    return CompletionTask(init, target, name="stair")


def make_env(task: CompletionTask, stability: str, **kw) -> AssemblyCompleteEnv:
    """The env of ``task`` (its grid; candidates inside the target only, to keep the reference fast)."""
    return AssemblyCompleteEnv(task, grid_size=task.grid_size, stability=stability, tol=0, **kw)


def reference_mask(task: CompletionTask) -> set[int]:
    """The candidates of the first state (every rule but stability) that a fresh one-shot
    StableLego LP finds standing."""
    off = make_env(task, "off")
    ok = set()
    for a in np.flatnonzero(off.action_masks()):
        asm = task.initial.copy()
        asm.add(off.decode(int(a)).as_brick())
        if analyze(asm, shortcuts=False, canonical=False).stable:
            ok.add(int(a))
    return ok




def check_exact_masks(tasks) -> tuple[int, int, int]:
    """Compare the exact mask of each task's first state with the reference check; returns
    (candidates, refused, refusals by the necessary test)."""
    candidates = refused = screened = 0
    for task in tasks:
        env = make_env(task, "exact")
        off = set(np.flatnonzero(make_env(task, "off").action_masks()).tolist())
        exact = set(np.flatnonzero(env.action_masks()).tolist())
        assert exact == reference_mask(task)
        candidates += len(off)
        refused += len(off - exact)
        screened += env.stability_protocol.model.screened
    return candidates, refused, screened


@pytest.mark.parametrize("share", [0.0, 2.0])
def test_exact_mask_equals_the_per_candidate_reference_check(share, monkeypatch):
    """With the necessary test asked for every candidate (share 0) and for the first few only."""
    monkeypatch.setattr(stability_protocol, "SCREEN_SHARE", share)
    rng = np.random.default_rng(3)
    candidates, refused, screened = check_exact_masks([stair_task(), *(random_task(rng) for _ in range(2))])
    # the structures must make the mask matter, and the necessary test must have answered
    assert candidates > 50 and 0.05 * candidates < refused < 0.9 * candidates
    assert screened > 0 if share == 0.0 else screened == 0


@pytest.mark.slow
def test_exact_mask_equals_the_reference_check_on_40_random_structures():
    rng = np.random.default_rng(4)
    candidates, refused, _ = check_exact_masks([random_task(rng) for _ in range(40)])
    assert 0.05 * candidates < refused < 0.9 * candidates


@pytest.mark.parametrize(("seed", "n"), [(5, 2), pytest.param(6, 20, marks=pytest.mark.slow)])
def test_lazy_and_exact_give_the_same_greedy_episode(seed, n):
    rng = np.random.default_rng(seed)
    refusals = placed = 0
    for task in [stair_task(), *(random_task(rng) for _ in range(n))]:
        lazy = make_env(task, "lazy")
        exact = make_env(task, "exact")
        episode = greedy_episode(lazy)
        assert episode == greedy_episode(exact)
        placed += len(episode)
        refusals += lazy.refusals
    assert placed > n, "the greedy agent must place bricks"
    assert refusals > 0, "the lazy runs must have refused steps (else lazy and exact agree trivially)"


def test_the_necessary_test_never_changes_a_verdict():
    """With the test switched off, the exact mask is the same (the test only saves time)."""
    rng = np.random.default_rng(11)
    screened = 0
    for task in [stair_task(), random_task(rng)]:
        env = make_env(task, "exact")
        with_test = env.action_masks()
        model = env.stability_protocol.model
        off = make_env(task, "off").action_masks()
        for a in np.flatnonzero(off):
            brick = env.decode(int(a)).as_brick()
            model.screening = False
            plain = model.would_be_stable(brick)
            model.screening = True
            assert model.would_be_stable(brick) == plain == bool(with_test[a])
        screened += model.screened
    assert screened > 0
