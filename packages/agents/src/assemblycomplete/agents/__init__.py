"""Completion agents behind one interface (``act(obs, mask, env) -> action``): the ``random``
and ``greedy`` baselines, the episode runner and its wall-clock limit."""

from .base import Agent, NoValidAction, valid_indices
from .baselines import GreedyAgent, RandomAgent
from .rollout import EpisodeResult, StepRecord, run_episode
from .timeout import TimeLimitExceeded, time_limit

AGENTS = ("greedy", "random", "ppo")
"""The agent names the command line and the configs accept."""

__all__ = [
    "AGENTS",
    "Agent",
    "EpisodeResult",
    "GreedyAgent",
    "NoValidAction",
    "RandomAgent",
    "StepRecord",
    "TimeLimitExceeded",
    "run_episode",
    "time_limit",
    "valid_indices",
]
