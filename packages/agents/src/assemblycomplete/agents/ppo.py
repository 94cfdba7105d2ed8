"""The ``ppo`` agent: a trained :class:`~.policy.VoxelMaskablePolicy` behind the agent interface.

``PPOAgent(checkpoint)`` loads a MaskablePPO checkpoint (``.zip`` as ``MaskablePPO.save``
writes it) and picks, among the valid actions, the most likely one (``deterministic=True``,
the default) or a sample. The network is fully convolutional, so a policy trained on one
workspace runs on any other. Its logits are computed once per state: when the lazy stability
rule refuses an action and the agent is asked again in the same state, only the mask changes.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from assemblycomplete.core.limits import read_bytes

from .base import valid_indices
from .configs import PPO_AGENT
from .distribution import ValidSets


class CheckpointError(ValueError):
    """A checkpoint that cannot be used as the PPO agent (names the file)."""


def load_model(path: str | os.PathLike, *, device: str = "auto", env=None):
    """The MaskablePPO model saved at ``path`` (``FileNotFoundError`` if there is none,
    :class:`CheckpointError` if it is not a MaskablePPO checkpoint of this project's policy)."""
    from sb3_contrib import MaskablePPO

    from .policy import VoxelMaskablePolicy

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(2, "no such checkpoint", str(p))
    data = io.BytesIO(read_bytes(p))  # a regular file within the size limit (core.limits)
    if not zipfile.is_zipfile(data):
        raise CheckpointError(f"{p}: not a checkpoint (MaskablePPO.save writes a .zip archive)")
    try:
        model = MaskablePPO.load(data, env=env, device=device)
    except Exception as exc:  # corrupt archive, foreign algorithm, missing policy class ...
        raise CheckpointError(f"{p}: cannot be loaded as a MaskablePPO checkpoint ({type(exc).__name__}: {exc})") from None
    if not isinstance(model.policy, VoxelMaskablePolicy):
        raise CheckpointError(
            f"{p}: its policy is {type(model.policy).__name__}, not this project's VoxelMaskablePolicy"
        )
    return model


def checkpoint_channels(path: str | os.PathLike) -> int:
    """The actor head's channel count of the checkpoint at ``path``: 16 (placements) or 17 (and
    removals, ``env.removal``); the errors of :func:`load_model`."""
    return load_model(path, device="cpu").policy.n_channels


def _to_tensor(obs: dict[str, np.ndarray], device) -> dict[str, th.Tensor]:
    out = {}
    for key, value in obs.items():
        arr = np.asarray(value)
        if key == "grid" and arr.ndim == 4:
            arr = arr[None]
        if key == "inventory" and arr.ndim == 1:
            arr = arr[None]
        out[key] = th.as_tensor(arr, device=device)
    return out


class PPOAgent:
    """The trained policy as an agent (see the module docstring)."""

    def __init__(self, checkpoint: str | os.PathLike | None, *, deterministic: bool = PPO_AGENT.deterministic,
                 device: str = PPO_AGENT.device, seed: int | None = PPO_AGENT.seed,
                 torch_threads: int | None = PPO_AGENT.torch_threads, policy: Any = None) -> None:
        if torch_threads:
            th.set_num_threads(int(torch_threads))
        self.checkpoint = None if checkpoint is None else str(checkpoint)
        if policy is None:
            if checkpoint is None:
                raise ValueError("PPOAgent needs a checkpoint or a policy")
            self.model = load_model(checkpoint, device=device)
            policy = self.model.policy
        else:
            self.model = None
        self.policy = policy
        self.policy.set_training_mode(False)
        self.deterministic = bool(deterministic)
        self.name = "ppo" if self.deterministic else "ppo_sampled"
        """``ppo`` (argmax over the valid actions) or ``ppo_sampled``."""
        self.seed = seed
        self._generator = th.Generator(device=self.policy.device)  # sampling runs where the logits are
        if seed is not None:
            self._generator.manual_seed(int(seed))
        self._cache: tuple[Any, Any] | None = None

    @classmethod
    def from_policy(cls, policy: Any, *, deterministic: bool = True, seed: int | None = 0) -> PPOAgent:
        """An agent acting with a policy in memory (the one being trained, an untrained one);
        leaves torch's thread count alone."""
        return cls(None, deterministic=deterministic, seed=seed, torch_threads=None, policy=policy)

    def reset(self, seed: int | None = None) -> None:
        """A seed restarts the sampling stream from it; ``None`` keeps it going."""
        if seed is not None:
            self.seed = seed
            self._generator.manual_seed(int(seed))
        self._cache = None

    def _state_key(self, env) -> tuple:
        return (id(env), getattr(env, "placed", None), id(getattr(env, "task", None)), len(getattr(env, "assembly", ())))

    def act(self, obs: Any, mask: np.ndarray, env: Any = None) -> int:
        valid = valid_indices(mask)
        key = self._state_key(env) if env is not None else None
        if key is None or self._cache is None or self._cache[0] != key:
            with th.no_grad():
                tensors = _to_tensor(obs, self.policy.device)
                logits, _, lo, hi = self.policy.run_network(tensors)
            self._cache = (key, (logits, lo, hi, tuple(np.asarray(obs["grid"]).shape[-3:])))
        logits, lo, hi, shape = self._cache[1]
        with th.no_grad():
            dist = self.policy.distribution(logits, lo, hi, ValidSets.from_lists([valid]), shape)
            if self.deterministic:
                action = dist.mode()
            else:
                action = dist.sample(generator=self._generator)
        return int(action[0])
