"""Completion agents behind one interface (``act(obs, mask, env) -> action``): the ``random``
and ``greedy`` baselines and the episode runner."""

from .base import Agent, NoValidAction, valid_indices
from .baselines import GreedyAgent, RandomAgent
from .rollout import EpisodeResult, StepRecord, run_episode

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
    "run_episode",
    "valid_indices",
]
