"""Run one episode of an agent in the completion environment, step by step."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .base import Agent
from .timeout import Limit, TimeLimitExceeded
from .timeout import time_limit as _time_limit


@dataclass
class StepRecord:
    """One placed brick, or with the environment's removal actions one brick taken off
    (``kind``); refused tries are counted in ``refused``, not recorded."""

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
    kind: str = "place"
    """``place``, or ``remove`` (``brick`` was taken off)."""

    def as_dict(self) -> dict[str, Any]:
        """The ``/step`` record (``kind`` only for a removal: placements' records are as ever)."""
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
            **({"kind": self.kind} if self.kind != "place" else {}),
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
    timed_out: bool = False
    """The episode was stopped by ``run_episode``'s ``time_limit`` (neither terminated nor
    truncated). ``steps`` are then the record of what was built: the environment may have been
    stopped inside a step, holding one more brick than ``steps``, and must be reset before reuse."""
    time_limit: float | None = None
    """The wall-clock limit the episode ran under (None: none)."""


def run_episode(
    env,
    agent: Agent,
    *,
    seed: int | None = None,
    reset: bool = True,
    on_step: Callable[[StepRecord], None] | None = None,
    time_limit: float | None = None,
) -> EpisodeResult:
    """Let ``agent`` complete ``env``'s task until the episode ends.

    A refused step (the lazy stability mode found the chosen placement would not stand) leaves
    the state unchanged and masks that action, so the agent simply chooses again: that makes
    the lazy rule exact for argmax and sampling agents. ``on_step`` is called after every placed
    brick (logging, progress).

    ``time_limit`` (seconds of wall clock, None: none) stops the episode when it passes, even
    inside a long step (:mod:`.timeout`): the result is then ``timed_out``, and its ``steps``
    are what was built (the step that was cut is not among them)."""
    t_start = time.perf_counter()
    result = EpisodeResult(time_limit=None if time_limit is None else float(time_limit))
    from assemblycomplete.geometry.stability.highs import SolveTimeLimit, solve_deadline

    try:  # (the timer cannot cut an LP solve, a C call: the solver's own limit does)
        with _time_limit(time_limit) as limit, solve_deadline(time_limit):
            _run(env, agent, seed, reset, on_step, result, limit)
    except (TimeLimitExceeded, SolveTimeLimit):  # (an episode that ended as the limit passed did not time out)
        result.timed_out = not (result.terminated or result.truncated)
    result.seconds = time.perf_counter() - t_start
    return result


def _run(env, agent: Agent, seed: int | None, reset: bool, on_step: Callable[[StepRecord], None] | None,
         result: EpisodeResult, limit: Limit) -> None:
    if reset:
        obs, info = env.reset(seed=seed)
    else:
        obs = env.unwrapped.observation()
    agent.reset(seed)
    inner = env.unwrapped  # (the env may come wrapped from gymnasium.make; the masks are the env's own)
    mask = inner.action_masks()
    if not mask.any():
        result.terminated = True
        return
    refused, policy_s, extra = 0, 0.0, {}
    while True:
        if limit.expired():
            result.timed_out = True
            result.refusals += refused
            return
        t0 = time.perf_counter()
        action = agent.act(obs, mask, inner)
        policy_s += time.perf_counter() - t0
        valid = int(mask.sum())
        obs, reward, terminated, truncated, info = env.step(action)
        limit.hold()  # the step's bookkeeping and the on_step hook (a log record) are never cut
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
            removed = info.get("removed")
            rec = StepRecord(
                index=len(result.steps),
                action=int(action),
                brick=inner.assembly[-1] if removed is None else removed,
                reward=float(reward),
                s_com=float(info["s_com"]),
                overlap=float(info["overlap"]),
                valid_actions=valid,
                stability_max_score=info["stability_max_score"],
                refused=refused,
                seconds=seconds,
                kind="place" if removed is None else "remove",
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
        limit.release()
        mask = inner.action_masks()
