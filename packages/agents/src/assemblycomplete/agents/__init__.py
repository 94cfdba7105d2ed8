"""Completion agents behind one interface (``act(obs, mask, env) -> action``): the ``random``
and ``greedy`` baselines, the ``search`` planner (beam search over whole episodes), the ``ppo`` agent (MaskablePPO with a fully convolutional voxel
policy), the episode runner and its wall-clock limit.

The PPO parts (``PPOAgent``, ``PPOConfig``, ``VoxelMaskablePolicy``, ...) import torch, so they
load on first use: running the baselines does not pay for it.
"""

from .base import Agent, NoValidAction, valid_indices
from .baselines import GreedyAgent, RandomAgent
from .rollout import EpisodeResult, StepRecord, run_episode
from .search import SearchAgent
from .timeout import TimeLimitExceeded, time_limit

AGENTS = ("greedy", "random", "ppo", "search")
"""The agent names the command line and the configs accept."""

_LAZY = {
    "PPOAgent": ".ppo",
    "CheckpointError": ".ppo",
    "load_model": ".ppo",
    "PPOConfig": ".configs",
    "train": ".training",
    "VoxelMaskablePolicy": ".policy",
    "CompactMaskableDictRolloutBuffer": ".buffer",
    "ValidActionCategorical": ".distribution",
    "ValidSets": ".distribution",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "AGENTS",
    "Agent",
    "EpisodeResult",
    "GreedyAgent",
    "NoValidAction",
    "RandomAgent",
    "SearchAgent",
    "StepRecord",
    "TimeLimitExceeded",
    "run_episode",
    "time_limit",
    "valid_indices",
    *_LAZY,
]
