"""The episodes of a staged completion merged into one record.

A completion may run in stages (:mod:`.target_plan`): first towards what the evidence agrees
on, then on towards the best fitted target. Each stage is its own episode in its own
environment, starting from what the one before built; :func:`merge_episodes` makes one
:class:`~assemblycomplete.agents.EpisodeResult` of them, as if one episode had placed every
brick: the steps numbered on, the rewards, refusals and seconds summed, the end of the last.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

__all__ = ["EPISODES_KEPT", "episode_key", "forget_episodes", "kept_episode", "keep_episode", "merge_episodes"]

EPISODES_KEPT = 8
"""Stage episodes kept in memory (the most recent): a process that completes one input with
several options (the completion benchmark) runs a stage whose start, target, environment and
agent equal an earlier option's once, and reads it back for the others."""
_EPISODES: OrderedDict[str, tuple] = OrderedDict()


def episode_key(start, target: np.ndarray, env_cfg: Any, agent_cfg: Any, seed: int) -> str:
    """What a stage's episode depends on (a digest): the start structure (every brick as placed,
    in build order, and the fixed parts), the stage's target grid, the environment's config, the
    agent's config and the seed. The greedy and trained agents are deterministic given these."""
    from .budget import structure_digest

    t = np.ascontiguousarray(target, dtype=bool)
    doc = repr((structure_digest(start), t.shape, hashlib.sha256(np.packbits(t).tobytes()).hexdigest(),
                repr(env_cfg), repr(agent_cfg), int(seed)))
    return hashlib.sha256(doc.encode()).hexdigest()


def kept_episode(key: str) -> tuple | None:
    """``(episode, final, setup_s, episode_s)`` of a stage kept under ``key`` (``final`` a copy), or None."""
    hit = _EPISODES.get(key)
    if hit is None:
        return None
    _EPISODES.move_to_end(key)
    episode, final, setup_s, episode_s = hit
    return episode, final.copy(), setup_s, episode_s


def keep_episode(key: str, episode, final, setup_s: float, episode_s: float) -> None:
    """Keep a finished stage (one cut by the time limit is not kept: it depends on the clock)."""
    if episode.timed_out:
        return
    _EPISODES[key] = (episode, final.copy(), float(setup_s), float(episode_s))
    while len(_EPISODES) > EPISODES_KEPT:
        _EPISODES.popitem(last=False)


def forget_episodes() -> None:
    _EPISODES.clear()


def merge_episodes(episodes: Sequence[Any]):
    """One episode result of the stages' episodes (in order; at least one)."""
    if not episodes:
        raise ValueError("merge_episodes: no episode")
    if len(episodes) == 1:
        return episodes[0]
    last = episodes[-1]
    steps = []
    for ep in episodes:
        steps += [replace(rec, index=len(steps) + i) for i, rec in enumerate(ep.steps)]
    return replace(
        last,
        steps=steps,
        truncated=any(ep.truncated for ep in episodes),
        total_reward=float(sum(ep.total_reward for ep in episodes)),
        refusals=int(sum(ep.refusals for ep in episodes)),
        seconds=float(sum(ep.seconds for ep in episodes)),
        timed_out=any(ep.timed_out for ep in episodes),
    )
