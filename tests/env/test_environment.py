"""The gymnasium contract of AssemblyComplete-v0, its errors, episodes, seeding and stability modes."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from assemblycomplete.env import (
    ENV_ID,
    MASK_RULES,
    AssemblyCompleteEnv,
    CompletionTask,
    EnvConfig,
    InvalidActionError,
    default_task,
)
from assemblycomplete.env.actions import ActionSpace
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.similarity import s_com
from greedy_runs import greedy_episode

GRID = (12, 12, 12)


def overhang_task() -> CompletionTask:
    """A 1x1 column four bricks tall under a two-layer 12x12 slab target: some placements
    hanging off the column would not stand (the stability mask rule matters from the first step)."""
    X, Y, Z = 12, 12, 7
    target = np.zeros((X, Y, Z), bool)
    target[5, 5, :4] = True
    target[:, :, 4:6] = True
    init = Assembly((X, Y, Z), [Brick("1x1", 5, 5, z) for z in range(4)], name="column")
    return CompletionTask(init, target, name="overhang")




def test_gymnasium_and_sb3_env_checkers_pass():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(AssemblyCompleteEnv(grid_size=GRID))
        check_env(AssemblyCompleteEnv(grid_size=(16, 16, 16), stability="lazy"))
        sb3_check_env(AssemblyCompleteEnv(grid_size=GRID))
        sb3_check_env(AssemblyCompleteEnv(grid_size=GRID, stability="exact"))


def test_registered_and_made_through_gymnasium():
    env = gym.make(ENV_ID, grid_size=GRID)
    obs, info = env.reset(seed=0)
    assert obs["grid"].shape == (3, *GRID) and obs["grid"].dtype == np.uint8
    assert obs["inventory"].shape == (8,)
    assert env.action_space.n == 16 * 12 * 12 * 12
    # the paper's action count on the default workspace
    assert ActionSpace((48, 48, 48)).n == 1_769_472
    from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported

    assert is_masking_supported(env)
    assert get_action_masks(env).shape == (env.action_space.n,)


def test_action_masks_found_by_sb3_contrib_under_subproc_vec_env():
    from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [lambda: AssemblyCompleteEnv(grid_size=GRID) for _ in range(2)]
    vec = SubprocVecEnv(fns, start_method="spawn")
    try:
        vec.reset()
        assert is_masking_supported(vec)
        masks = get_action_masks(vec)
        assert masks.shape == (2, 16 * 12**3) and masks.any(axis=1).all()
        actions = np.array([np.flatnonzero(m)[0] for m in masks])
        vec.step(actions)
    finally:
        vec.close()
    dummy = DummyVecEnv([lambda: AssemblyCompleteEnv(grid_size=GRID)])
    assert get_action_masks(dummy).shape == (1, 16 * 12**3)


def test_pickled_env_continues_identically():
    env = AssemblyCompleteEnv(grid_size=GRID, stability="lazy")
    env.reset(seed=0)
    env.step(int(np.flatnonzero(env.action_masks())[0]))
    clone = pickle.loads(pickle.dumps(env))
    assert np.array_equal(clone.action_masks(), env.action_masks())
    assert clone.s_com == env.s_com
    a = int(np.flatnonzero(env.action_masks())[-1])
    r1 = env.step(a)
    r2 = clone.step(a)
    assert r1[1] == r2[1] and np.array_equal(r1[0]["grid"], r2[0]["grid"])
    assert r1[4]["stability_max_score"] == pytest.approx(r2[4]["stability_max_score"])
    # the action space alone pickles without the environment
    space = pickle.loads(pickle.dumps(env.action_space))
    assert space.n == env.action_space.n and space._env is None


def test_seeding_picks_the_same_tasks():
    t1 = default_task(GRID)
    t2 = CompletionTask(t1.initial.translated(1, 0, 0), np.roll(t1.target, 1, axis=0), name="moved")
    env = AssemblyCompleteEnv(tasks=[t1, t2], grid_size=GRID)
    picks = []
    for _ in range(2):
        env.reset(seed=7)
        picks.append([env.task.name] + [env.reset()[0] and env.task.name for _ in range(30)])
    assert picks[0] == picks[1] and len(set(picks[0])) == 2
    env.reset(options={"task": 1})
    assert env.task.name == "moved"


@pytest.mark.parametrize("rule", ["in_grid", "boundary", "collision", "inventory", "hooking", "similarity"])
def test_masked_action_raises_naming_its_rule_and_changes_nothing(rule):
    task = default_task(GRID)
    inventory = {"1x1": 0} if rule == "inventory" else 5
    env = AssemblyCompleteEnv(task, grid_size=GRID, inventory=inventory if rule == "inventory" else 1000)
    env.reset()
    space = env.layout
    legs = task.initial.bricks
    cases = {
        "in_grid": space.encode(7, 0, 11, 0, 0),        # a 2x6 sticking out of the grid
        "boundary": space.encode(0, 0, 0, 0, 0),        # far from the target
        "collision": space.encode(0, 0, legs[0].x, legs[0].y, 1),
        "inventory": space.encode(0, 0, legs[0].x + 5, legs[0].y + 3, 0),  # the missing leg, but no 1x1 left
        "hooking": space.encode(0, 0, legs[0].x + 1, legs[0].y + 1, 1),  # in the target's dilation, nothing below/above
    }
    if rule == "similarity":
        cand = env.unwrapped._candidates()
        worse = cand.actions[cand.s_com <= env.s_com]
        assert len(worse), "the default task has placements that lower S_com"
        cases["similarity"] = int(worse[0])
    action = cases[rule]
    before = (env.assembly.occupancy.copy(), env.inventory.copy(), env.action_masks())
    assert env.broken_rule(action)[0] == rule
    with pytest.raises(InvalidActionError, match=f"breaks the {rule} rule") as exc:
        env.step(action)
    assert exc.value.rule == rule
    assert np.array_equal(env.assembly.occupancy, before[0]) and np.array_equal(env.inventory, before[1])
    assert np.array_equal(env.action_masks(), before[2])
    assert rule in MASK_RULES


def test_non_integer_and_out_of_range_actions_raise():
    env = AssemblyCompleteEnv(grid_size=GRID)
    env.reset()
    for bad in (-1, env.action_space.n, 1.5, "3", [1, 2]):
        with pytest.raises(InvalidActionError):
            env.step(bad)


def test_greedy_episode_rewards_sum_to_the_potential_difference():
    env = AssemblyCompleteEnv(grid_size=GRID)
    obs, info = env.reset()
    cfg = env.config
    t = env.target
    phi0 = cfg.c * (obs["grid"][0].astype(bool) & t).sum() / t.sum() + cfg.d * info["s_com"]
    total = 0.0
    while True:
        acts, rew = env.candidate_rewards()
        a = int(acts[np.argmax(rew)])
        obs, r, term, trunc, info = env.step(a)
        assert r == pytest.approx(rew[np.argmax(rew)], abs=1e-12)
        occ = obs["grid"][0].astype(bool)
        assert info["s_com"] == pytest.approx(s_com(occ, t), abs=1e-12)
        assert info["overlap"] == pytest.approx((occ & t).sum() / t.sum())
        total += r
        if term or trunc:
            break
    phi1 = cfg.c * info["overlap"] + cfg.d * info["s_com"]
    assert total == pytest.approx(phi1 - phi0, abs=1e-9)
    assert term and not trunc
    assert set(info) >= {"s_com", "overlap", "valid_actions", "stability_max_score", "seconds", "refused"}
    assert set(info["seconds"]) >= {"masks", "similarity", "step"}


def test_paper_reward_is_the_literal_formula():
    env = AssemblyCompleteEnv(grid_size=GRID, reward="paper", c=2.0, d=3.0)
    env.reset()
    acts, rew = env.candidate_rewards()
    a = int(acts[0])
    obs, r, *_ , info = env.step(a)
    occ = obs["grid"][0].astype(bool)
    assert r == pytest.approx(2.0 * (occ & env.target).sum() + 3.0 * info["s_com"])
    assert rew[0] == pytest.approx(r)


def test_covered_target_terminates_and_max_steps_truncates():
    task = default_task(GRID)
    target = task.initial.occupancy.copy()
    target[task.initial.bricks[0].x + 5, task.initial.bricks[0].y + 3, 0] = True  # one cell left to fill
    env = AssemblyCompleteEnv(CompletionTask(task.initial, target), grid_size=GRID, tol=0)
    env.reset()
    (a,) = env.valid_actions()
    *_, term, trunc, info = env.step(int(a))
    assert term and not trunc and info["overlap"] == 1.0
    env = AssemblyCompleteEnv(grid_size=GRID, max_steps=2)
    env.reset()
    for _ in range(2):
        *_, term, trunc, _ = env.step(int(env.valid_actions()[0]))
    assert trunc and not term


def test_sample_draws_valid_actions():
    env = AssemblyCompleteEnv(grid_size=GRID)
    env.reset(seed=0)
    env.action_space.seed(3)
    for _ in range(20):
        a = env.action_space.sample()
        assert env.action_masks()[a]
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()


def test_the_lower_bound_rule_gives_lazy_equal_to_exact_and_admits_at_least_as_much():
    task = overhang_task()
    kw = {"grid_size": task.grid_size, "stability_rule": "lower_bound"}
    exact = AssemblyCompleteEnv(task, stability="exact", **kw)
    lazy = AssemblyCompleteEnv(task, stability="lazy", **kw)
    stablelego = AssemblyCompleteEnv(task, grid_size=task.grid_size, stability="exact")
    # whatever StableLego's optimum holds, some equilibrium holds: the lower bound admits a superset
    assert not (stablelego.action_masks() & ~exact.action_masks()).any()
    assert greedy_episode(lazy) == greedy_episode(exact)


def test_lazy_gives_the_exact_argmax_and_refuses_unstable_steps():
    task = overhang_task()
    exact = AssemblyCompleteEnv(task, grid_size=task.grid_size, stability="exact")
    lazy = AssemblyCompleteEnv(task, grid_size=task.grid_size, stability="lazy")
    off = AssemblyCompleteEnv(task, grid_size=task.grid_size, stability="off")
    assert off.action_masks().sum() > exact.action_masks().sum(), "the state must have unstable candidates"
    assert greedy_episode(lazy) == greedy_episode(exact)
    # the lazy verdict of every candidate is the exact mask
    lazy.reset()
    exact.reset()
    unstable = np.flatnonzero(off.action_masks() & ~exact.action_masks())
    a = int(unstable[0])
    obs0 = lazy.observation()
    obs, r, term, trunc, info = lazy.step(a)
    assert info["refused"] and r == 0.0 and not term and np.array_equal(obs["grid"], obs0["grid"])
    assert not lazy.action_masks()[a]
    with pytest.raises(InvalidActionError, match="stability"):
        lazy.step(a)
    verdicts = {int(x): lazy.unwrapped.stability_protocol.check(int(x), keep=False) for x in np.flatnonzero(off.action_masks())}
    assert {x for x, ok in verdicts.items() if ok} == set(np.flatnonzero(exact.action_masks()).tolist())


def test_lazy_sampling_has_the_exact_distribution():
    """Uniform sampling with lazy refusals lands uniformly on the exact mode's valid actions."""
    from assemblycomplete.agents import RandomAgent

    task = overhang_task()
    exact = set(np.flatnonzero(AssemblyCompleteEnv(task, grid_size=task.grid_size, stability="exact").action_masks()))
    env = AssemblyCompleteEnv(task, grid_size=task.grid_size, stability="lazy")
    counts: dict[int, int] = {}
    refused = 0
    n = 600
    for seed in range(n):
        env.reset()
        agent = RandomAgent(seed)
        while True:
            a = agent.act(None, env.action_masks(), env)
            *_, info = env.step(a)
            if not info["refused"]:
                counts[a] = counts.get(a, 0) + 1
                break
            refused += 1
    assert set(counts) <= exact and refused > 0
    from scipy.stats import chisquare

    observed = np.array([counts.get(a, 0) for a in sorted(exact)])
    assert chisquare(observed).pvalue > 1e-3


def test_unstable_input_allows_supports_but_no_new_collapse():
    # a column standing, and a 2x2 floating two layers above the ground (it collapses by definition)
    X, Y, Z = 10, 10, 6
    init = Assembly((X, Y, Z), [Brick("1x1", 2, 2, 0), Brick("1x1", 2, 2, 1), Brick("2x2", 6, 6, 2)])
    target = init.occupancy.copy()
    target[6:8, 6:8, 0:2] = True  # the floating brick's support
    target[2, 2, 2:4] = True
    env = AssemblyCompleteEnv(CompletionTask(init, target), grid_size=(X, Y, Z), stability="lazy", tol=0)
    _, info = env.reset()
    assert info["input_stable"] is False
    seq = greedy_episode(env)
    assert seq, "supports can be added under a collapsing input"
    from assemblycomplete.geometry.stability import analyze

    res = analyze(env.assembly)
    assert set(res.collapsing) <= {2}


def test_config_validation_names_the_option():
    with pytest.raises(ValueError, match="env.stability"):
        EnvConfig(stability="sometimes")
    with pytest.raises(ValueError, match="env.inventory"):
        EnvConfig(inventory={"3x3": 1})
    with pytest.raises(ValueError, match="unknown env option"):
        EnvConfig.from_any({"tolerance": 2})
    with pytest.raises(ValueError, match="grid"):
        AssemblyCompleteEnv(default_task(GRID), grid_size=(16, 16, 16))


def test_a_target_covered_at_the_start_leaves_no_valid_action():
    task = default_task(GRID)
    env = AssemblyCompleteEnv(CompletionTask(task.initial, task.initial.occupancy.copy()), grid_size=GRID)
    env.reset()
    assert len(env.valid_actions()) == 0 and not env.action_masks().any()


def test_reset_rebuilds_the_state_after_a_step_cut_short():
    env = AssemblyCompleteEnv(grid_size=GRID)
    env.reset()
    n0, inv0 = len(env.assembly), env.inventory.copy()

    def interrupted(*_a, **_k):
        raise KeyboardInterrupt

    env._sim.add = interrupted  # the step dies after the brick went into the assembly
    with pytest.raises(KeyboardInterrupt):
        env.step(int(env.valid_actions()[0]))
    assert len(env.assembly) == n0 + 1
    env.reset()
    assert len(env.assembly) == n0 and (env.inventory == inv0).all()
    env.step(int(env.valid_actions()[0]))  # and the rebuilt state works
    env.close()
    env.reset()
    assert len(env.assembly) == n0


def test_the_unstable_input_rule_ratchets_after_each_placement():
    """A brick that a placement saved may not collapse again: the allowed collapses are those of
    the current structure, not of the input."""
    X, Y, Z = 10, 10, 6
    init = Assembly((X, Y, Z), [Brick("1x1", 2, 2, 0), Brick("1x1", 2, 2, 1), Brick("2x2", 6, 6, 2)])
    target = init.occupancy.copy()
    target[6:8, 6:8, 0:2] = True
    env = AssemblyCompleteEnv(CompletionTask(init, target), grid_size=(X, Y, Z), stability="lazy", tol=0)
    env.reset()
    assert list(env.stability_protocol.collapsed0) == [2]
    while True:
        acts = env.valid_actions()
        if len(acts) == 0:
            break
        *_, term, trunc, info = env.step(int(acts[0]))
        if not info["refused"]:
            assert set(env.stability_protocol.collapsed0) == set(np.flatnonzero(env.stability_protocol.model.collapsing()))
        if term or trunc:
            break
