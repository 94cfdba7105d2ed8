"""The environment's removal actions (``env.removal``, off by default): the mask is exactly the
per-brick reference check, a brick under a fixed part and the bricks placed in the episode are
never taken off, and a removal's transition, reward and S_com are those of the structure without
the brick."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask, EnvConfig
from assemblycomplete.env.action_space import InvalidActionError
from assemblycomplete.env.removal import REMOVAL_CHANNEL, removal_action
from assemblycomplete.geometry import Brick
from assemblycomplete.geometry.similarity.metrics import s_com
from assemblycomplete.geometry.stability import analyze
from assemblycomplete.geometry.stability.removal import without

from tests.geometry.test_stability_removal import cantilever, with_plate_on

GRID = (32, 8, 8)


def _task(asm, extra=()) -> CompletionTask:
    """The target: ``asm`` less the bricks ``extra``, and a block beside its column."""
    target = without(asm, extra).occupancy
    target[0:4, 0:4, 0:3] = True  # room for supports beside the column
    return CompletionTask(asm, target, name=asm.name or "cantilever")


def _env(asm, extra=(), **kw) -> AssemblyCompleteEnv:
    env = AssemblyCompleteEnv(_task(asm, extra), config=EnvConfig(grid_size=GRID, tol=0, removal=True, **kw))
    env.reset(seed=0)
    return env


def _removal_bits(env) -> np.ndarray:
    """The mask's removal channel, per input brick."""
    mask = env.action_masks()
    return np.array([mask[removal_action(env, env.assembly[i])] for i in range(env.n_given)])


def test_removal_is_off_by_default_and_keeps_the_papers_action_space():
    env = AssemblyCompleteEnv(_task(cantilever(6)), config=EnvConfig(grid_size=GRID))
    assert EnvConfig().removal is False and env.action_space.n == 16 * 32 * 8 * 8
    assert _env(cantilever(6)).action_space.n == (REMOVAL_CHANNEL + 1) * 32 * 8 * 8


@pytest.mark.parametrize("rule", ["stablelego", "lower_bound"])
def test_the_removal_mask_equals_the_per_brick_reference_check(rule):
    """A standing cantilever with a loose brick on its column: each input brick's removal is
    valid exactly when the rest stands without it."""
    asm = cantilever(6, grid=GRID)
    asm.add(Brick("1x1", 1, 1, 0))
    env = _env(asm, stability_rule=rule)
    ref = np.array([bool(analyze(without(asm, [i]), rule=rule).stable) for i in range(len(asm))])
    assert (_removal_bits(env) == ref).all() and ref.any() and not ref.all()
    assert env.action_masks()[env.layout.n:].sum() == ref.sum()  # no removal beyond the input's bricks
    for i in range(len(asm)):
        rule_name, why = env.broken_rule(removal_action(env, asm[i]))
        assert (rule_name == "none") == ref[i], why


def test_a_brick_under_a_fixed_part_and_the_placed_bricks_are_never_taken_off():
    base = cantilever(6, grid=GRID)
    asm = with_plate_on(base, base[8])
    env = _env(asm)
    bits = _removal_bits(env)
    assert not bits[8]  # the plate rests on it
    with pytest.raises(InvalidActionError, match="removal") as err:
        env.step(removal_action(env, asm[8]))
    assert "must stay" in str(err.value)
    actions, _ = env.candidate_rewards()
    placed = [a for a in actions if a < env.layout.n][0]
    env.step(placed)
    new = env.assembly[len(env.assembly) - 1]
    assert not env.action_masks()[removal_action(env, new)]  # placed in the episode: it stays
    assert env.broken_rule(removal_action(env, new))[0] == "removal"


def test_a_removal_takes_the_brick_off_and_pays_the_change_of_the_potential():
    asm = cantilever(6, grid=GRID)
    env = _env(asm)
    tip = asm[len(asm) - 1]
    a = removal_action(env, tip)
    assert env.action_masks()[a]
    s0, overlap0, inv0 = env.s_com, env.overlap, env.inventory.copy()
    acts, rewards = env.candidate_rewards()
    expected = float(rewards[list(acts).index(a)])
    _, reward, terminated, truncated, info = env.step(a)
    assert info["removed"] == tip and info["removals"] == 1 and env.removed == [tip]
    assert [b.pose() for b in env.assembly] == [b.pose() for b in asm][:-1] and env.n_given == len(asm) - 1
    assert env.s_com == pytest.approx(s_com(env.assembly.occupancy, env.target), abs=1e-12)
    assert reward == pytest.approx((env.overlap - overlap0) + (env.s_com - s0), abs=1e-12)
    assert reward == pytest.approx(expected, abs=1e-12)
    assert env.inventory[2] == inv0[2] + 1  # (1x4) back in hand
    assert not env.action_masks()[a]  # nothing there any more
    # the brick may go back where it was: the placement is among the valid ones again once it raises S_com
    back = env.layout.encode_brick(tip)
    assert env.broken_rule(back)[0] in ("none", "similarity", "stability")


def test_a_greedy_episode_with_removals_records_them():
    from assemblycomplete.agents import run_episode
    from assemblycomplete.agents.baselines import GreedyAgent

    asm = cantilever(5, grid=GRID)
    asm.add(Brick("2x2", 20, 4, 0))  # outside the target: taking it off raises S_com
    env = _env(asm, extra=[len(asm) - 1])
    res = run_episode(env, GreedyAgent(), seed=0)
    kinds = [s.kind for s in res.steps]
    assert "remove" in kinds and res.steps[kinds.index("remove")].brick == Brick("2x2", 20, 4, 0)
    assert Brick("2x2", 20, 4, 0).pose() not in {b.pose() for b in env.assembly}
    assert res.steps[kinds.index("remove")].as_dict()["kind"] == "remove"
    assert "kind" not in next(s for s in res.steps if s.kind == "place").as_dict()
    assert analyze(env.assembly).stable


def test_the_env_checkers_pass_with_removal_actions():
    import warnings

    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(AssemblyCompleteEnv(grid_size=(12, 12, 12), removal=True))
    env = AssemblyCompleteEnv(grid_size=(12, 12, 12), removal=True)  # the default task: a table on three legs
    env.reset(seed=0)
    mask = env.action_masks()
    assert mask.shape == (env.action_space.n,) and mask[env.layout.n:].sum() == int(_removal_bits(env).sum())


def test_an_env_with_a_brick_taken_off_pickles_and_goes_on():
    import pickle

    asm = cantilever(6, grid=GRID)
    env = _env(asm)
    env.step(removal_action(env, asm[len(asm) - 1]))
    copy = pickle.loads(pickle.dumps(env))
    assert copy.removed == env.removed and (copy.action_masks() == env.action_masks()).all()
    actions, rewards = copy.candidate_rewards()
    _, r, *_ = copy.step(int(actions[int(np.argmax(rewards))]))
    assert np.isfinite(r)
