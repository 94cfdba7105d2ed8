"""The greedy episode the env tests replay: the best immediate reward each step (the lowest
action index on ties), refused steps skipped; returns the accepted actions in order."""

from __future__ import annotations

import numpy as np


def greedy_episode(env, **reset) -> list[int]:
    env.reset(**reset)
    seq = []
    while True:
        acts, rew = env.candidate_rewards()
        if len(acts) == 0:
            break
        a = int(acts[np.flatnonzero(rew == rew.max()).min()])
        _, _, term, trunc, info = env.step(a)
        if not info["refused"]:
            seq.append(a)
        if term or trunc:
            break
    return seq
