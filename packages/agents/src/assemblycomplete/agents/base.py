"""The agent interface every completion agent implements (random, greedy, PPO).

``act(obs, mask, env) -> action``: ``obs`` the environment's observation, ``mask`` the bool
vector of valid actions (``env.action_masks()``), ``env`` the
:class:`~assemblycomplete.env.AssemblyCompleteEnv` itself (agents may ask it for more, e.g.
the exact reward of every candidate). The action returned must be valid under ``mask``.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


class NoValidAction(RuntimeError):
    """``act`` was called with a mask that allows nothing."""


@runtime_checkable
class Agent(Protocol):
    name: str
    """Short name used in logs and tables (``random``, ``greedy``, ``ppo``)."""

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode (``seed`` reseeds any randomness)."""

    def act(self, obs: Any, mask: np.ndarray, env: Any) -> int:
        """A valid action for the current state."""


def valid_indices(mask: np.ndarray) -> np.ndarray:
    """The valid actions of ``mask`` (ascending); :class:`NoValidAction` if there are none."""
    idx = np.flatnonzero(np.asarray(mask, dtype=bool))
    if len(idx) == 0:
        raise NoValidAction("no valid action: the episode is over")
    return idx
