"""The two baselines: ``random`` (uniform over the valid actions) and ``greedy`` (largest
immediate reward)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import NoValidAction, valid_indices


class RandomAgent:
    """Uniform over the valid actions; seeded (``seed`` at construction or ``reset``)."""

    name = "random"

    def __init__(self, seed: int | None = 0) -> None:
        self.seed = seed
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        """A seed restarts the stream from it; ``None`` keeps the stream going (as gymnasium's
        ``reset(seed=None)``: the next episode differs, the run stays reproducible)."""
        if seed is not None:
            self.seed = seed
            self.rng = np.random.default_rng(seed)

    def act(self, obs: Any, mask: np.ndarray, env: Any = None) -> int:
        idx = valid_indices(mask)
        return int(idx[self.rng.integers(len(idx))])


class GreedyAgent:
    """The valid action with the largest immediate reward; ties go to the lowest action index.

    The rewards come from the environment's exact similarity scores of every candidate
    (``env.candidate_rewards()``), so no step is simulated."""

    name = "greedy"

    def reset(self, seed: int | None = None) -> None:
        return None

    def act(self, obs: Any, mask: np.ndarray, env: Any) -> int:
        actions, rewards = env.candidate_rewards()
        mask = np.asarray(mask, dtype=bool)
        keep = mask[actions]
        if not keep.any():
            raise NoValidAction("no valid action: the episode is over")
        actions, rewards = actions[keep], rewards[keep]
        best = np.flatnonzero(rewards == rewards.max())
        return int(actions[best].min())
