"""The beam-search agent: deterministic, never behind greedy, ahead of it where the inventory is tight."""

from __future__ import annotations

from pathlib import Path

import pytest
from assemblycomplete.agents import AGENTS, GreedyAgent, SearchAgent, run_episode
from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask
from assemblycomplete.geometry import formats
from assemblycomplete.library import find

REPO = Path(__file__).resolve().parents[2]


def _env(inventory, stability="off"):
    query = formats.load(REPO / "examples" / "chair_no_backrest.ldr")
    target = formats.load(find("chair").path).occupancy
    return AssemblyCompleteEnv(CompletionTask(query, target, name="chair"), stability=stability, inventory=inventory)


@pytest.mark.parametrize("inventory", [1000, {"1x2": 10, "1x4": 1, "2x4": 1}])
def test_search_is_deterministic_and_never_behind_greedy(inventory):
    greedy = run_episode(_env(inventory), GreedyAgent(), seed=0)
    runs = [run_episode(_env(inventory), SearchAgent(width=2, branch=3, horizon=None, commit=None), seed=0)
            for _ in range(2)]
    assert [s.action for s in runs[0].steps] == [s.action for s in runs[1].steps]
    assert runs[0].total_reward >= greedy.total_reward - 1e-12  # (greedy's path is among the candidates)


def test_search_plans_past_greedy_under_a_tight_inventory():
    """6 x 1x2 and 3 x 1x4 for the backrest: greedy spends the 1x4s where they pay at once, the
    beam keeps a path that ends with more of the chair (potential 0.1381 against 0.1327, lazy mode)."""
    inv = {"1x2": 6, "1x4": 3}
    greedy = run_episode(_env(inv, "lazy"), GreedyAgent(), seed=0)
    agent = SearchAgent()
    search = run_episode(_env(inv, "lazy"), agent, seed=0)
    assert search.total_reward > greedy.total_reward + 1e-3
    assert agent.plans >= 1 and all(s.brick.type in inv for s in search.steps)


def test_search_options_are_checked_and_composed():
    assert "search" in AGENTS
    with pytest.raises(ValueError, match="agent.width must be a positive integer"):
        SearchAgent(width=0)
    with pytest.raises(ValueError, match="agent.horizon"):
        SearchAgent(horizon=True)
    from assemblycomplete.pipeline.complete_config import make_agent
    from assemblycomplete.pipeline.hydra_config import compose

    agent = make_agent(compose(["agent=search", "agent.width=3"]))
    assert isinstance(agent, SearchAgent) and (agent.width, agent.branch, agent.horizon, agent.commit) == (3, 4, 6, 3)
