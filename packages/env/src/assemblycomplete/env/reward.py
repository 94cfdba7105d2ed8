"""The reward of one placement.

``potential`` (default): the difference of the potential ``Phi(V) = c |V ∩ T| / |T| + d S_com(V, T)``
before and after the step. Potential-based shaping keeps the return of an episode equal to
``Phi(final) - Phi(initial)`` whatever the order of the bricks, so the agent is paid for what
the finished structure achieves, and every term is on the same [0, 1] scale.

``paper``: the paper's literal ``r = c |V' ∩ T| + d S_com(V', T)`` of the state after the
step, with the overlap counted in voxels (so with ``c = d = 1`` the overlap dominates).
"""

from __future__ import annotations

import numpy as np

from .config import REWARDS


class Reward:
    """``r(S_com before, overlap before, S_com after, overlap after)``; overlaps in voxels."""

    def __init__(self, kind: str = "potential", c: float = 1.0, d: float = 1.0) -> None:
        if kind not in REWARDS:
            raise ValueError(f"reward must be one of {', '.join(REWARDS)}, got {kind!r}")
        self.kind = kind
        self.c = float(c)
        self.d = float(d)

    def __call__(self, s_before: float, inter_before: int, s_after: float, inter_after: int, target_count: int) -> float:
        return float(self.batch(s_before, inter_before, np.array([s_after]), np.array([inter_after]), target_count)[0])

    def batch(self, s_before: float, inter_before: int, s_after: np.ndarray, inter_after: np.ndarray,
              target_count: int) -> np.ndarray:
        """The reward of many candidate steps from one state."""
        s_after = np.asarray(s_after, dtype=np.float64)
        inter_after = np.asarray(inter_after, dtype=np.float64)
        if self.kind == "paper":
            return self.c * inter_after + self.d * s_after
        return self.c * (inter_after - inter_before) / target_count + self.d * (s_after - s_before)
