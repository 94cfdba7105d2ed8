"""The environment's gymnasium action space, its error for a masked action, and the candidate set.

- :class:`ValidActionSpace` is the ``Discrete(16 * X * Y * Z)`` space of
  :class:`~.environment.AssemblyCompleteEnv` whose ``sample()`` draws a valid action (the
  flat index layout itself is :class:`.actions.ActionSpace`).
- :class:`InvalidActionError` is what ``step`` raises for a masked action, naming the first
  mask rule it breaks (:data:`.masks.MASK_RULES`).
- :class:`Candidates` is the set of actions that pass mask rules 1-5 in one state, with their
  exact scores, and which of them every other rule lets through.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from gymnasium import spaces


class MaskedEnv(Protocol):
    """What :class:`ValidActionSpace` needs of its environment (:class:`~.environment.AssemblyCompleteEnv`)."""

    def action_masks(self) -> np.ndarray: ...

    def start_mask(self) -> np.ndarray: ...


class InvalidActionError(ValueError):
    """``step`` was given an action that the mask rules out; ``rule`` names the first mask rule it breaks."""

    def __init__(self, action: int, rule: str, detail: str) -> None:
        self.action = action
        self.rule = rule
        super().__init__(f"action {action} breaks the {rule} rule: {detail}")


class ValidActionSpace(spaces.Discrete):
    """``Discrete(n)`` whose ``sample()`` without a mask draws a valid action of the environment
    it belongs to: uniformly among the actions valid now that were also valid when the episode
    began, or, if there are none, among all actions valid now.

    Preferring actions valid at the episode's start makes a sample drawn before a seeded
    ``reset`` still valid after it, which gymnasium's step-determinism check relies on (it
    samples, resets, steps). With an explicit ``mask`` or ``probability`` it is plain
    ``Discrete.sample``; pickled or copied on its own it forgets the environment and behaves
    as ``Discrete``. Agents draw from ``env.action_masks()`` directly."""

    def __init__(self, n: int, env: MaskedEnv | None = None, seed: int | None = None) -> None:
        super().__init__(n, seed=seed)
        self._env = env

    def attach(self, env: MaskedEnv) -> None:
        """Belong to ``env`` (after the env was unpickled)."""
        self._env = env

    def sample(self, mask: np.ndarray | None = None, probability: np.ndarray | None = None) -> np.int64:
        if mask is None and probability is None and self._env is not None:
            valid = self._env.action_masks()
            if valid.any():
                both = valid & self._env.start_mask()
                return super().sample(mask=(both if both.any() else valid).astype(np.int8))
        return super().sample(mask=mask, probability=probability)

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_env"] = None
        return state

    def __eq__(self, other: object) -> bool:
        return isinstance(other, spaces.Discrete) and self.n == other.n and self.start == other.start


class Candidates:
    """The actions that pass mask rules 1-5 in the current state, with their exact ``S_com`` and
    target overlap after placement (ascending action order)."""

    __slots__ = ("actions", "s_com", "intersection", "ok")

    def __init__(self, actions: np.ndarray, s_com: np.ndarray, intersection: np.ndarray) -> None:
        self.actions = actions
        self.s_com = s_com
        self.intersection = intersection
        self.ok = np.ones(len(actions), dtype=bool)
        """Passes every mask rule that is applied (similarity, stability, refusals)."""

    @classmethod
    def none(cls) -> Candidates:
        """No candidate (the target is covered)."""
        empty = np.zeros(0, dtype=np.int64)
        return cls(empty, np.zeros(0), empty.copy())

    def position(self, action: int) -> int | None:
        """Where ``action`` is among the candidates, or None if it fails mask rules 1-5."""
        pos = int(np.searchsorted(self.actions, action))
        if pos < len(self.actions) and self.actions[pos] == action:
            return pos
        return None


__all__ = ["Candidates", "InvalidActionError", "MaskedEnv", "ValidActionSpace"]
