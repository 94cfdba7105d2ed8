"""The episodes of a staged completion merged into one record.

A completion may run in stages (:mod:`.target_plan`): first towards what the evidence agrees
on, then on towards the best fitted target. Each stage is its own episode in its own
environment, starting from what the one before built; :func:`merge_episodes` makes one
:class:`~assemblycomplete.agents.EpisodeResult` of them, as if one episode had placed every
brick: the steps numbered on, the rewards, refusals and seconds summed, the end of the last.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

__all__ = ["merge_episodes"]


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
