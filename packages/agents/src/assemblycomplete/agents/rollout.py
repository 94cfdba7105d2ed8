"""Run one episode of an agent in the completion environment, step by step."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .base import Agent


@dataclass
class StepRecord:
    """One placed brick (refused tries are counted in ``refused``, not recorded)."""

    index: int
    action: int
    brick: Any
    reward: float
    s_com: float
    overlap: float
    valid_actions: int
    """Valid actions in the state the brick was chosen in."""
    stability_max_score: float | None
    refused: int
    """Actions refused (would not stand) before this one was accepted."""
    seconds: dict[str, float]
    """Per stage: ``policy`` (the agent's choices), and the environment's ``masks``,
    ``similarity``, ``stability``, ``step``."""

    def as_dict(self) -> dict[str, Any]:
        b = self.brick
        return {
            "index": self.index,
            "action": self.action,
            "brick": {"type": b.type, "x": b.x, "y": b.y, "z": b.z, "ori": b.ori},
            "reward": self.reward,
            "s_com": self.s_com,
            "overlap": self.overlap,
            "valid_actions": self.valid_actions,
            "stability_max_score": self.stability_max_score,
            "refused": self.refused,
            "seconds": dict(self.seconds),
        }


@dataclass
class EpisodeResult:
    steps: list[StepRecord] = field(default_factory=list)
    terminated: bool = False
    truncated: bool = False
    total_reward: float = 0.0
    refusals: int = 0
    seconds: float = 0.0
    """Wall clock of the whole episode."""


def run_episode(
    env,
    agent: Agent,
    *,
    seed: int | None = None,
    reset: bool = True,
    on_step: Callable[[StepRecord], None] | None = None,
) -> EpisodeResult:
    """Let ``agent`` complete ``env``'s task until the episode ends.

    A refused step (the lazy stability rule found the chosen placement would not stand) leaves
    the state unchanged and masks that action, so the agent simply chooses again: that makes
    the lazy rule exact for argmax and sampling agents. ``on_step`` is called after every placed
    brick (logging, progress)."""
    t_start = time.perf_counter()
    if reset:
        obs, info = env.reset(seed=seed)
    else:
        obs = env.unwrapped.observation()
    agent.reset(seed)
    result = EpisodeResult()
    mask = env.action_masks()
    if not mask.any():
        result.terminated = True
        result.seconds = time.perf_counter() - t_start
        return result
    refused, policy_s, extra = 0, 0.0, {}
    while True:
        t0 = time.perf_counter()
        action = agent.act(obs, mask, env)
        policy_s += time.perf_counter() - t0
        valid = int(mask.sum())
        obs, reward, terminated, truncated, info = env.step(action)
        secs = info["seconds"]
        if info["refused"]:
            refused += 1
            for k, v in secs.items():
                extra[k] = extra.get(k, 0.0) + v
        else:
            seconds = {k: v + extra.get(k, 0.0) for k, v in secs.items()}
            for k, v in extra.items():
                seconds.setdefault(k, v)
            seconds["policy"] = policy_s
            rec = StepRecord(
                index=len(result.steps),
                action=int(action),
                brick=env.unwrapped.assembly[-1],
                reward=float(reward),
                s_com=float(info["s_com"]),
                overlap=float(info["overlap"]),
                valid_actions=valid,
                stability_max_score=info["stability_max_score"],
                refused=refused,
                seconds=seconds,
            )
            result.steps.append(rec)
            result.total_reward += float(reward)
            result.refusals += refused
            refused, policy_s, extra = 0, 0.0, {}
            if on_step is not None:
                on_step(rec)
        if terminated or truncated:
            result.terminated, result.truncated = bool(terminated), bool(truncated)
            result.refusals += refused
            break
        mask = env.action_masks()
    result.seconds = time.perf_counter() - t_start
    return result
