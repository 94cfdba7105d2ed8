"""The fully convolutional 3-D network behind the PPO policy.

Input: the observation grid's three channels (current, target, allowed region) on a crop of
the workspace, and the inventory as a conditioning vector (each count over the inventory's
cap, clipped to [0, 1], mapped by a linear layer to a per-channel bias of the first layer's
features: the same as eight constant input channels, at a third of the first layer's cost).
Output: one logit per ``(brick, orientation)`` channel at every voxel of the crop — the action
index's ``(16, X, Y, Z)`` layout restricted to the crop — and one value per state.

Layers (one small encoder-decoder, cheap on a CPU; widths by default 8 and 16 channels): a 3x3x3 convolution at full resolution;
a stride-2 3x3x3 convolution and a 3x3x3 convolution at half resolution (an input cell reaches a logit up to
5 cells away: the context of a leg or a backrest); the half-resolution features upsampled,
joined with the full-resolution ones and mixed by a 1x1x1 convolution (the coarse part mixed
before it is upsampled: the same map, cheaper); a 1x1x1 actor head
with one output per action channel: ``channels`` (16, or 17 where the environment has removal
actions: channel 16 takes off the input brick anchored at the cell). The critic pools (mean and max) both feature maps into a small MLP. No layer
depends on the grid size, so the same weights run on any workspace.
"""

from __future__ import annotations

import numpy as np
import torch as th
import torch.nn.functional as F
from assemblycomplete.env.actions import N_BRICKS, N_CHANNELS
from torch import nn

RECEPTIVE_RADIUS = 5
"""How far (in cells, along an axis) an input cell can reach an output logit: the full-resolution
3x3x3 layer (1), the stride-2 and the half-resolution 3x3x3 layers (4 at full resolution), and the
nearest upsampling (1 more on odd cells)."""

HEAD_CHANNELS = (N_CHANNELS, N_CHANNELS + 1)
"""The actor head's sizes: the 16 placement channels, or those and the removal channel."""


class VoxelPolicyNet(nn.Module):
    def __init__(self, width: int = 8, context: int = 16, critic_hidden: int = 64, inventory_cap: float = 1000.0,
                 channels: int = N_CHANNELS) -> None:
        super().__init__()
        if int(channels) not in HEAD_CHANNELS:
            raise ValueError(f"the actor head has {HEAD_CHANNELS[0]} channels (placements) or {HEAD_CHANNELS[1]} "
                             f"(placements and removals), not {channels!r}")
        self.channels = int(channels)
        self.width = int(width)
        self.context = int(context)
        self.inventory_cap = float(inventory_cap)
        self.enc = nn.Conv3d(3, width, 3, padding=1)
        self.inventory_bias = nn.Linear(N_BRICKS, width)
        self.down = nn.Conv3d(width, context, 3, stride=2, padding=1)
        self.mid = nn.Conv3d(context, context, 3, padding=1)
        self.fuse_fine = nn.Conv3d(width, width, 1)
        self.fuse_coarse = nn.Conv3d(context, width, 1, bias=False)
        self.actor = nn.Conv3d(width, self.channels, 1)
        self.critic = nn.Sequential(
            nn.Linear(2 * (width + context), critic_hidden), nn.Tanh(), nn.Linear(critic_hidden, 1)
        )
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Orthogonal weights (gain sqrt(2) for hidden layers, 0.01 for the actor head so the first
        policy is near uniform over the valid actions, 1 for the value), zero biases."""
        gains = {self.enc: np.sqrt(2), self.down: np.sqrt(2), self.mid: np.sqrt(2), self.fuse_fine: np.sqrt(2),
                 self.fuse_coarse: np.sqrt(2), self.actor: 0.01}
        for module, gain in gains.items():
            nn.init.orthogonal_(module.weight.view(module.weight.shape[0], -1), gain=gain)
            if module.bias is not None:
                nn.init.zeros_(module.bias)
        nn.init.orthogonal_(self.inventory_bias.weight, gain=np.sqrt(2))
        nn.init.zeros_(self.inventory_bias.bias)
        for i, layer in enumerate(m for m in self.critic if isinstance(m, nn.Linear)):
            nn.init.orthogonal_(layer.weight, gain=np.sqrt(2) if i == 0 else 1.0)
            nn.init.zeros_(layer.bias)

    def forward(self, grid: th.Tensor, inventory: th.Tensor, boxes=None) -> tuple[th.Tensor, th.Tensor]:
        """``grid`` ``(B, 3, x, y, z)`` in [0, 1], ``inventory`` ``(B, 8)`` counts ->
        logits ``(B, channels, x, y, z)`` and values ``(B,)``. ``boxes``: per state, the ``(lo, hi)``
        box (in the grid's cells) its critic pools over; default the whole grid."""
        b = grid.shape[0]
        inv = th.clamp(inventory / self.inventory_cap, 0.0, 1.0)
        grid = grid.contiguous(memory_format=th.channels_last_3d)  # oneDNN's fast layout for Conv3d
        h = F.relu(self.enc(grid) + self.inventory_bias(inv).view(b, self.width, 1, 1, 1))
        m = F.relu(self.down(h))
        m = F.relu(self.mid(m))
        # the 1x1 mix of [h, upsampled m], computed as fuse_fine(h) + upsample(fuse_coarse(m)):
        # the same linear map, with the coarse part mixed before it is upsampled (cheaper)
        up = F.interpolate(self.fuse_coarse(m), size=h.shape[2:], mode="nearest")
        f = F.relu(self.fuse_fine(h) + up)
        logits = self.actor(f)
        if boxes is None:
            pooled = th.cat([f.mean(dim=(2, 3, 4)), m.mean(dim=(2, 3, 4)), f.amax(dim=(2, 3, 4)),
                             m.amax(dim=(2, 3, 4))], dim=1)
        else:
            lo, hi = (np.asarray([box[k] for box in boxes], dtype=np.int64) for k in (0, 1))
            fm, mm = _pool(f, lo, hi), _pool(m, lo // 2, (hi + 1) // 2)
            pooled = th.cat([fm[0], mm[0], fm[1], mm[1]], dim=1)
        values = self.critic(pooled).squeeze(-1)
        return logits, values


def _pool(x: th.Tensor, lo: np.ndarray, hi: np.ndarray) -> tuple[th.Tensor, th.Tensor]:
    """Mean and max of ``x`` ``(B, C, X, Y, Z)`` over each state's box ``[lo[i], hi[i])``, as one
    masked reduction (slicing per state costs a full-size gradient buffer per state). ``x`` is a
    ReLU output (>= 0), so zeroing the cells outside the box leaves the max unchanged."""
    masks = []
    for axis in range(3):
        idx = th.arange(x.shape[2 + axis], device=x.device)
        lo_t = th.as_tensor(lo[:, axis], device=x.device)[:, None]
        hi_t = th.as_tensor(hi[:, axis], device=x.device)[:, None]
        masks.append(((idx >= lo_t) & (idx < hi_t)).to(x.dtype))
    mask = masks[0][:, :, None, None] * masks[1][:, None, :, None] * masks[2][:, None, None, :]
    mask = mask[:, None]
    inside = x * mask
    count = mask.sum(dim=(2, 3, 4)).clamp(min=1.0)
    return inside.sum(dim=(2, 3, 4)) / count, inside.amax(dim=(2, 3, 4))
