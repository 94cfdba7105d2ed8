"""The action space: one flat index per placement ``(brick, ori, x, y, z)``.

Index order is C order over ``(brick, ori, x, y, z)``: brick is the catalogue index of
:data:`assemblycomplete.geometry.bricks.CATALOGUE` (1x1, 1x2, 1x4, 1x6, 1x8, 2x2, 2x4, 2x6),
``ori`` 0 (short side along x) or 1 (long side along x), ``(x, y, z)`` the brick's minimum
corner. The whole grid is indexed, so on the 48^3 workspace there are
``8 * 2 * 48 * 48 * 48 = 1,769,472`` actions, the paper's count; placements that leave the
grid, and the ``ori = 1`` copies of the square bricks, exist in the index and are always masked.

A *channel* is one ``(brick, ori)`` pair, ``channel = 2 * brick + ori``; a mask or a logit map
over the action space is an array ``(16, X, Y, Z)`` whose C-order flattening is the action index.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from assemblycomplete.geometry import Brick
from assemblycomplete.geometry.bricks import CATALOGUE

N_BRICKS = len(CATALOGUE)
"""Inventory brick types (the paper's 8)."""
N_ORI = 2
N_CHANNELS = N_BRICKS * N_ORI

FOOTPRINTS = np.array([[bt.footprint(o) for o in range(N_ORI)] for bt in CATALOGUE], dtype=np.int64)
"""``FOOTPRINTS[brick, ori] = (extent along x, extent along y)``."""

CHANNEL_FOOTPRINTS = FOOTPRINTS.reshape(N_CHANNELS, 2)
"""Footprint of each channel ``2 * brick + ori``."""

def _duplicates() -> np.ndarray:
    dup = np.zeros(N_CHANNELS, dtype=bool)
    for b, bt in enumerate(CATALOGUE):
        if bt.square:
            dup[2 * b + 1] = True
    return dup


DUPLICATE_CHANNELS = _duplicates()
"""Channels that repeat another placement (the ``ori = 1`` copy of a square brick): always masked."""


@dataclass(frozen=True)
class Placement:
    """One decoded action."""

    brick: int
    """Catalogue index (``CATALOGUE[brick].name`` is its name)."""
    ori: int
    x: int
    y: int
    z: int

    @property
    def channel(self) -> int:
        return N_ORI * self.brick + self.ori

    @property
    def type(self) -> str:
        return CATALOGUE[self.brick].name

    @property
    def footprint(self) -> tuple[int, int]:
        fx, fy = FOOTPRINTS[self.brick, self.ori]
        return int(fx), int(fy)

    def as_brick(self) -> Brick:
        return Brick(self.type, self.x, self.y, self.z, 0 if CATALOGUE[self.brick].square else self.ori)

    def describe(self) -> str:
        return f"{self.type} ori {self.ori} at ({self.x}, {self.y}, {self.z})"


class ActionSpace:
    """Encode and decode flat action indices on a grid of ``shape = (X, Y, Z)``."""

    def __init__(self, shape) -> None:
        self.shape: tuple[int, int, int] = tuple(int(s) for s in shape)  # type: ignore[assignment]
        if len(self.shape) != 3 or min(self.shape) <= 0:
            raise ValueError(f"grid shape must be three positive integers, got {shape!r}")
        self.mask_shape: tuple[int, int, int, int] = (N_CHANNELS, *self.shape)
        self.n: int = int(np.prod(self.mask_shape))

    def __repr__(self) -> str:
        return f"ActionSpace({self.shape}, n={self.n})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ActionSpace) and other.shape == self.shape

    def encode(self, brick: int, ori: int, x: int, y: int, z: int) -> int:
        """Flat index of a placement (every part must be inside its range)."""
        X, Y, Z = self.shape
        if not (0 <= brick < N_BRICKS and 0 <= ori < N_ORI and 0 <= x < X and 0 <= y < Y and 0 <= z < Z):
            raise ValueError(f"placement ({brick}, {ori}, {x}, {y}, {z}) is outside the action space {self.mask_shape}")
        return int(np.ravel_multi_index((N_ORI * brick + ori, x, y, z), self.mask_shape))

    def encode_brick(self, brick: Brick) -> int:
        """Flat index of a placed :class:`Brick` (square bricks: ``ori = 0``)."""
        from assemblycomplete.geometry.bricks import INDEX

        return self.encode(INDEX[brick.type], brick.ori, brick.x, brick.y, brick.z)

    def decode(self, action) -> Placement:
        """The placement of a flat index (``ValueError`` outside ``[0, n)``)."""
        a = _as_index(action)
        if not 0 <= a < self.n:
            raise ValueError(f"action {action!r} is outside the action space [0, {self.n})")
        c, x, y, z = np.unravel_index(a, self.mask_shape)
        return Placement(int(c) // N_ORI, int(c) % N_ORI, int(x), int(y), int(z))


def _as_index(action) -> int:
    arr = np.asarray(action)
    if arr.shape not in ((), (1,)) or arr.dtype.kind not in "iu":
        raise ValueError(f"an action must be one integer index, got {action!r}")
    return int(arr.reshape(()))
