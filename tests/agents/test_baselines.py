"""The agent interface: random and greedy, and the episode runner."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.agents import Agent, GreedyAgent, NoValidAction, RandomAgent, run_episode
from assemblycomplete.env import AssemblyCompleteEnv


def test_agents_implement_the_interface():
    for agent in (RandomAgent(0), GreedyAgent()):
        assert isinstance(agent, Agent)


def test_greedy_takes_the_largest_reward_lowest_index_on_ties():
    env = AssemblyCompleteEnv(grid_size=(12, 12, 12))
    obs, _ = env.reset()
    acts, rew = env.candidate_rewards()
    a = GreedyAgent().act(obs, env.action_masks(), env)
    assert a == int(acts[np.flatnonzero(rew == rew.max()).min()])


def test_random_is_uniform_over_valid_and_seeded():
    env = AssemblyCompleteEnv(grid_size=(12, 12, 12))
    obs, _ = env.reset()
    mask = env.action_masks()
    draws = [RandomAgent(s).act(obs, mask, env) for s in range(300)]
    assert all(mask[d] for d in draws)
    assert len(set(draws)) > 0.5 * min(300, mask.sum())
    assert RandomAgent(5).act(obs, mask) == RandomAgent(5).act(obs, mask)
    with pytest.raises(NoValidAction):
        RandomAgent(0).act(obs, np.zeros_like(mask))


def test_run_episode_records_every_placed_brick():
    env = AssemblyCompleteEnv(grid_size=(12, 12, 12), stability="lazy")
    seen = []
    res = run_episode(env, GreedyAgent(), on_step=seen.append)
    assert len(res.steps) == len(seen) == len(env.added) and res.terminated
    assert [s.index for s in res.steps] == list(range(len(res.steps)))
    rec = res.steps[0].as_dict()
    assert set(rec) >= {"index", "action", "brick", "reward", "s_com", "overlap", "valid_actions",
                        "stability_max_score", "refused", "seconds"}
    assert "policy" in rec["seconds"] and rec["stability_max_score"] is not None
    assert sum(s.reward for s in res.steps) == pytest.approx(res.total_reward)


def test_run_episode_works_on_an_env_made_by_gymnasium():
    """gymnasium.make wraps the env (its wrappers forward only the gymnasium API): the rollout
    and the agents reach the env's own methods through ``unwrapped``."""
    import gymnasium as gym
    from assemblycomplete.env import ENV_ID

    plain = run_episode(AssemblyCompleteEnv(grid_size=(12, 12, 12)), GreedyAgent(), seed=0)
    wrapped = run_episode(gym.make(ENV_ID, grid_size=(12, 12, 12)), GreedyAgent(), seed=0)
    assert [s.action for s in wrapped.steps] == [s.action for s in plain.steps] and plain.steps
