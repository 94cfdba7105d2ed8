"""The recognizer's network: a small 3-D CNN from the normalised grid to an embedding and category logits.

Three convolution blocks (3x3x3 convolution, batch norm, ReLU, 2x max pooling) halve the grid
three times, a fourth convolution widens it, and the features are pooled over the grid (mean and
max). :meth:`RecognizerNet.embed` runs them on the eight turns and mirrors of the grid
(:data:`.frame.D4`), projects each with the shape features (a small MLP) and averages the eight
embeddings, so the embedding, and the logits one linear layer computes from it, are the same for every turn and mirror of the input
(``symmetric=False`` runs one grid only: what training does, on randomly turned grids).
"""

from __future__ import annotations

import torch
from torch import nn

from .frame import D4, FEATURES


def _block(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv3d(c_in, c_out, 3, padding=1), nn.BatchNorm3d(c_out), nn.ReLU(), nn.MaxPool3d(2))


def d4_torch(x: torch.Tensor, k: int, mirror: bool) -> torch.Tensor:
    """:func:`.frame.d4` on a ``(batch, channel, X, Y, Z)`` tensor."""
    if mirror:
        x = torch.flip(x, dims=(2,))
    return torch.rot90(x, k, dims=(2, 3))


class RecognizerNet(nn.Module):
    """Grid ``(batch, 1, R, R, R)`` and shape features ``(batch, FEATURES)`` -> embedding and logits."""

    def __init__(self, categories: int, width: int = 16, embedding: int = 64) -> None:
        super().__init__()
        if categories < 2:
            raise ValueError(f"the recognizer needs at least 2 categories, got {categories}")
        w = int(width)
        self.trunk = nn.Sequential(_block(1, w), _block(w, 2 * w), _block(2 * w, 4 * w),
                                   nn.Conv3d(4 * w, 8 * w, 3, padding=1), nn.ReLU())
        self.project = nn.Sequential(nn.Linear(16 * w + FEATURES, 2 * embedding), nn.ReLU(),
                                     nn.Linear(2 * embedding, embedding))
        self.head = nn.Linear(embedding, categories)

    def features(self, grid: torch.Tensor) -> torch.Tensor:
        h = self.trunk(grid)
        return torch.cat([h.mean(dim=(2, 3, 4)), h.amax(dim=(2, 3, 4))], dim=1)

    def embed(self, grid: torch.Tensor, shape: torch.Tensor, *, symmetric: bool = True) -> torch.Tensor:
        """The embedding (before normalisation), averaged over :data:`.frame.D4` when ``symmetric``."""
        if not symmetric:
            return self.project(torch.cat([self.features(grid), shape], dim=1))
        b = grid.shape[0]
        stack = torch.cat([d4_torch(grid, k, m) for k, m in D4], dim=0)
        e = self.project(torch.cat([self.features(stack), shape.repeat(len(D4), 1)], dim=1))
        return e.view(len(D4), b, -1).mean(dim=0)

    def forward(self, grid: torch.Tensor, shape: torch.Tensor, *, symmetric: bool = True):
        e = self.embed(grid, shape, symmetric=symmetric)
        return e, self.head(e)
