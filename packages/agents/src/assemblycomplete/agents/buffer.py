"""A rollout buffer that stores the action masks as index lists.

sb3-contrib's ``MaskableDictRolloutBuffer`` keeps every mask as float32 ``(n_steps, n_envs,
n_actions)``: 7 MB per environment step at 1,769,472 actions (7.25 GB for 256 steps x 4
environments). :class:`CompactMaskableDictRolloutBuffer` keeps, per step and environment, the
sorted int32 indices of the valid actions (a few thousand: tens of KB) and hands minibatches
their masks as :class:`~.distribution.ValidSets`, which :class:`~.policy.VoxelMaskablePolicy`
reads directly. Observations keep their own dtypes (the uint8 grid stays uint8).
Pass it to MaskablePPO as ``rollout_buffer_class``.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
from sb3_contrib.common.maskable.buffers import MaskableDictRolloutBuffer, MaskableDictRolloutBufferSamples
from stable_baselines3.common.buffers import DictRolloutBuffer

from .distribution import ValidSets


class CompactMaskableDictRolloutBuffer(MaskableDictRolloutBuffer):
    def reset(self) -> None:
        self.mask_lists: list[list[np.ndarray | None]] = [[None] * self.n_envs for _ in range(self.buffer_size)]
        self._flat_masks: list[np.ndarray] | None = None
        DictRolloutBuffer.reset(self)  # (not MaskableDictRolloutBuffer.reset: no dense float masks)

    def add(self, *args, action_masks: np.ndarray | ValidSets | None = None, **kwargs) -> None:
        if action_masks is None:
            raise ValueError("the compact mask buffer needs the action masks of every step")
        if isinstance(action_masks, ValidSets):
            lists = [action_masks.indices[action_masks.offsets[i] : action_masks.offsets[i + 1]]
                     for i in range(action_masks.batch)]
        else:
            m = np.asarray(action_masks).reshape(self.n_envs, -1)
            lists = [np.flatnonzero(row) for row in m.astype(bool, copy=False)]
        if len(lists) != self.n_envs:
            raise ValueError(f"{len(lists)} masks for {self.n_envs} environments")
        self.mask_lists[self.pos] = [v.astype(np.int32) for v in lists]
        DictRolloutBuffer.add(self, *args, **kwargs)

    def nbytes_masks(self) -> int:
        """Bytes held by the stored masks."""
        return sum(v.nbytes for row in self.mask_lists for v in row if v is not None)

    def get(self, batch_size: int | None = None) -> Generator[MaskableDictRolloutBufferSamples, None, None]:  # type: ignore[override]
        assert self.full, ""
        indices = np.random.permutation(self.buffer_size * self.n_envs)
        if not self.generator_ready:
            for key, obs in self.observations.items():
                self.observations[key] = self.swap_and_flatten(obs)
            for tensor in ("actions", "values", "log_probs", "advantages", "returns"):
                self.__dict__[tensor] = self.swap_and_flatten(self.__dict__[tensor])
            # the same (env, step) -> env * buffer_size + step order as swap_and_flatten
            self._flat_masks = [self.mask_lists[s][e] for e in range(self.n_envs) for s in range(self.buffer_size)]
            self.generator_ready = True
        if batch_size is None:
            batch_size = self.buffer_size * self.n_envs
        start = 0
        while start < self.buffer_size * self.n_envs:
            yield self._get_samples(indices[start : start + batch_size])
            start += batch_size

    def _get_samples(self, batch_inds: np.ndarray, env=None) -> MaskableDictRolloutBufferSamples:  # type: ignore[override]
        assert self._flat_masks is not None
        return MaskableDictRolloutBufferSamples(
            observations={key: self.to_torch(obs[batch_inds]) for key, obs in self.observations.items()},
            actions=self.to_torch(self.actions[batch_inds].astype(np.float32, copy=False)),
            old_values=self.to_torch(self.values[batch_inds].flatten()),
            old_log_prob=self.to_torch(self.log_probs[batch_inds].flatten()),
            advantages=self.to_torch(self.advantages[batch_inds].flatten()),
            returns=self.to_torch(self.returns[batch_inds].flatten()),
            action_masks=ValidSets.from_lists([self._flat_masks[i] for i in batch_inds]),  # type: ignore[arg-type]
        )
