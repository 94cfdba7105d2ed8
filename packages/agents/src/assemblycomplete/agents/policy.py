"""The PPO policy: sb3-contrib's ``MaskableActorCriticPolicy`` with a fully convolutional actor.

:class:`VoxelMaskablePolicy` runs :class:`~.network.VoxelPolicyNet` only on a crop of the
workspace: the bounding box of the observation's allowed-region channel (every valid action's
corner lies inside it: the boundary rule), padded by ``pad`` cells of context, the union over
the batch. Its logits are in the action index's ``(brick, ori, x, y, z)`` order on that box;
the distribution (:class:`~.distribution.ValidActionCategorical`) reads only the valid
actions' logits, so nothing of size 1.77 M is ever built. The critic pools the same features.

The masks it takes are either bool arrays (what MaskablePPO's rollout collection passes) or
:class:`~.distribution.ValidSets` (what :class:`~.buffer.CompactMaskableDictRolloutBuffer`
stores); without a mask it refuses to choose (every action outside the crop would be
undefined), but values need none.

**Removal actions** (``env.removal``: ``Discrete(17 * X * Y * Z)``): the actor head has one
channel per action channel, :func:`head_channels` of the action space when the policy is built
(16, or 17), kept in ``net_kwargs["channels"]`` so a saved policy reloads with its own head.
With 17 channels the crop box covers the allowed region and every occupied cell (each input
brick's anchor cell, so every valid removal has its logit), and channel 16 is read like the
others: action ``16 * X * Y * Z + ravel(x, y, z)`` is the logit ``[16, x, y, z]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from .distribution import ValidActionCategorical, ValidSets
from .network import HEAD_CHANNELS, VoxelPolicyNet


class PassThroughExtractor(BaseFeaturesExtractor):
    """Hands the preprocessed observation dict on unchanged (the network crops it itself)."""

    def __init__(self, observation_space: spaces.Dict) -> None:
        super().__init__(observation_space, features_dim=1)

    def forward(self, observations: dict[str, th.Tensor]) -> dict[str, th.Tensor]:  # type: ignore[override]
        return observations


def allowed_box(allowed: th.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """Inclusive-exclusive bounding box ``(lo, hi)`` of the union over the batch of ``allowed``
    (``(B, X, Y, Z)``); the whole grid if it is empty."""
    union = (allowed > 0.5).any(dim=0)
    shape = np.array(union.shape)
    if not bool(union.any()):
        return np.zeros(3, np.int64), shape
    lo, hi = [], []
    for axis in range(3):
        other = tuple(a for a in range(3) if a != axis)
        idx = th.nonzero(union.any(dim=other)).flatten()
        lo.append(int(idx[0]))
        hi.append(int(idx[-1]) + 1)
    return np.array(lo), np.array(hi)


def allowed_boxes(allowed: th.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """Each state's inclusive-exclusive bounding box of ``allowed`` (``(B, X, Y, Z)``): ``lo`` and
    ``hi`` of shape ``(B, 3)``, from two passes over the batch (numpy: several times faster than
    torch's ``any`` over inner axes); the whole grid for an empty state."""
    arr = allowed.detach().cpu().numpy()
    occ = arr.view(bool) if arr.dtype == np.uint8 else arr > 0.5  # (the observation's 0/1 bytes)
    b = occ.shape[0]
    shape = np.array(occ.shape[1:])
    lo, hi = np.zeros((b, 3), np.int64), np.tile(shape, (b, 1))
    xy = occ.any(axis=3)
    profiles = (xy.any(axis=2), xy.any(axis=1), occ.any(axis=(1, 2)))  # (B, extent) per axis
    for axis, prof in enumerate(profiles):
        has = prof.any(axis=1)
        lo[has, axis] = prof[has].argmax(axis=1)
        hi[has, axis] = prof.shape[1] - prof[has][:, ::-1].argmax(axis=1)
    return lo, hi


def head_channels(observation_space: spaces.Dict, action_space: spaces.Discrete) -> int:
    """The actor head's channel count for ``action_space`` (``Discrete(n)``: ``n // cells`` for the
    observation grid's ``cells``): 16 (placements) or 17 (and removals); anything else is refused."""
    cells = int(np.prod(observation_space["grid"].shape[1:]))
    n = int(action_space.n)
    if n % cells or n // cells not in HEAD_CHANNELS:
        raise ValueError(f"the action space Discrete({n}) is not {HEAD_CHANNELS[0]} or {HEAD_CHANNELS[1]} channels of "
                         f"the observation grid's {cells} cells")
    return n // cells


class VoxelMaskablePolicy(MaskableActorCriticPolicy):
    """``MaskableActorCriticPolicy`` whose actor is :class:`VoxelPolicyNet` (see the module)."""

    def __init__(self, observation_space: spaces.Dict, action_space: spaces.Discrete, lr_schedule, *,
                 net_kwargs: dict[str, Any] | None = None, pad: int = 5, **kwargs: Any) -> None:
        if not isinstance(observation_space, spaces.Dict) or "grid" not in observation_space.spaces:
            raise ValueError("VoxelMaskablePolicy needs the completion environment's Dict observation (grid, inventory)")
        self.net_kwargs = dict(net_kwargs or {})
        channels = head_channels(observation_space, action_space)
        if self.net_kwargs.setdefault("channels", channels) != channels:
            raise ValueError(f"net_kwargs asks for an actor head of {self.net_kwargs['channels']} channels; the action "
                             f"space Discrete({action_space.n}) has {channels}")
        self.pad = int(pad)
        kwargs["features_extractor_class"] = PassThroughExtractor
        kwargs["ortho_init"] = False  # the network initialises its own Conv3d layers
        kwargs.pop("net_arch", None)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    # --- construction -------------------------------------------------------------------
    def _build(self, lr_schedule) -> None:
        inv_space = self.observation_space["inventory"]
        cap = float(np.max(inv_space.high)) if np.isfinite(inv_space.high).all() else 1000.0
        kwargs = {"inventory_cap": cap, **self.net_kwargs}
        self.net = VoxelPolicyNet(**kwargs)
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(net_kwargs=self.net_kwargs, pad=self.pad)
        data.pop("net_arch", None)
        return data

    @property
    def n_channels(self) -> int:
        """The actor head's channels: 16 (placements) or 17 (and removals)."""
        return int(self.net.channels)

    # --- the network on the crop ------------------------------------------------------------
    def run_network(self, obs: dict[str, th.Tensor]) -> tuple[th.Tensor, th.Tensor, np.ndarray, np.ndarray]:
        """``(logits on the corner box (B, channels, bx, by, bz), values (B,), lo, hi)``: the corner
        box is the allowed region's bounding box ``[lo, hi)`` (with removals, that of the allowed
        region and the occupied cells)."""
        grid = obs["grid"]
        shape = np.array(grid.shape[2:])
        region = grid[:, 2] if self.n_channels == HEAD_CHANNELS[0] else th.maximum(grid[:, 0], grid[:, 2])
        los, his = allowed_boxes(region)
        lo, hi = los.min(axis=0), his.max(axis=0)
        # the crop starts on an even cell (the stride-2 layer then samples the cells it samples on
        # the whole grid) and reaches `pad` cells beyond the box: with `pad` at least the
        # network's receptive radius, the logits in the box are the whole-grid network's, exactly
        in_lo = np.maximum(lo - self.pad, 0) // 2 * 2
        in_hi = np.minimum(hi + self.pad, shape)
        # crop first, then convert (the raw grid is uint8; only the crop becomes float)
        crop = {"grid": grid[:, :, in_lo[0] : in_hi[0], in_lo[1] : in_hi[1], in_lo[2] : in_hi[2]],
                "inventory": obs["inventory"]}
        feats = self.extract_features(crop)
        own = list(zip(los - in_lo, his - in_lo))  # each state's box, for the critic
        logits, values = self.net(feats["grid"], feats["inventory"], boxes=own)
        a, b = lo - in_lo, hi - in_lo
        return logits[:, :, a[0] : b[0], a[1] : b[1], a[2] : b[2]], values, lo, hi

    def distribution(self, logits: th.Tensor, lo: np.ndarray, hi: np.ndarray, masks, grid_shape
                     ) -> ValidActionCategorical:
        """The distribution over each state's valid actions from the corner-box logits."""
        if masks is None:
            raise ValueError("VoxelMaskablePolicy chooses among the valid actions only: pass action_masks")
        sets = ValidSets.coerce(masks)
        b = logits.shape[0]
        if sets.batch != b:
            raise ValueError(f"{sets.batch} action masks for {b} observations")
        nc = self.n_channels
        cells = int(np.prod(grid_shape))
        if len(sets.indices) and int(sets.indices.max()) >= nc * cells:
            raise ValueError(f"action {int(sets.indices.max())} lies beyond the policy's {nc} channels of {cells} "
                             f"cells (a removal action, env.removal, needs a head of {HEAD_CHANNELS[1]} channels)")
        c, x, y, z = np.unravel_index(sets.indices, (nc, *grid_shape))
        ext = hi - lo
        rel = np.stack([x - lo[0], y - lo[1], z - lo[2]])
        if len(sets.indices) and ((rel < 0).any() or (rel >= ext[:, None]).any()):
            raise ValueError("a valid action lies outside the policy's box (mask and observation disagree)")
        per_state = nc * int(np.prod(ext))
        local = np.ravel_multi_index((c, rel[0], rel[1], rel[2]), (nc, *ext)) + sets.segment_ids() * per_state
        flat = logits.reshape(-1)
        return ValidActionCategorical(flat[th.as_tensor(local, device=flat.device)], sets)

    def _dist_values(self, obs, action_masks) -> tuple[ValidActionCategorical, th.Tensor]:
        logits, values, lo, hi = self.run_network(obs)
        grid_shape = tuple(obs["grid"].shape[2:])
        return self.distribution(logits, lo, hi, action_masks, grid_shape), values

    # --- the MaskableActorCriticPolicy interface -----------------------------------------------
    def forward(self, obs, deterministic: bool = False, action_masks=None):  # type: ignore[override]
        dist, values = self._dist_values(obs, action_masks)
        actions = dist.get_actions(deterministic=deterministic)
        return actions, values.unsqueeze(-1), dist.log_prob(actions)

    def evaluate_actions(self, obs, actions: th.Tensor, action_masks=None):  # type: ignore[override]
        dist, values = self._dist_values(obs, action_masks)
        return values.unsqueeze(-1), dist.log_prob(actions), dist.entropy()

    def get_distribution(self, obs, action_masks=None) -> ValidActionCategorical:  # type: ignore[override]
        return self._dist_values(obs, action_masks)[0]

    def predict_values(self, obs) -> th.Tensor:  # type: ignore[override]
        return self.run_network(obs)[1].unsqueeze(-1)

    def _predict(self, observation, deterministic: bool = False, action_masks=None) -> th.Tensor:  # type: ignore[override]
        return self.get_distribution(observation, action_masks).get_actions(deterministic=deterministic)
