"""Voxel shapes with a semantic part and a named feature per voxel.

A generator describes an object as boxes of voxels, each box labelled with a part
(``"legs"``, ``"seat"``, ...) and a feature (``"leg_front_left"``, ``"seat"``, ...): a
feature is a piece of one part that can be removed on its own (one leg of four). Later
boxes overwrite earlier ones where they overlap; :meth:`Shape.carve` empties voxels
(door and window openings). :func:`~.legolize.legolize` turns a shape into bricks.
"""

from __future__ import annotations

import numpy as np


class Shape:
    """A voxel grid of part and feature labels (0 = empty), built from boxes."""

    def __init__(self, size: tuple[int, int, int]) -> None:
        sx, sy, sz = (int(v) for v in size)
        if min(sx, sy, sz) <= 0:
            raise ValueError(f"shape size must be positive, got {(sx, sy, sz)}")
        self.size = (sx, sy, sz)
        self.part = np.zeros(self.size, dtype=np.int16)
        self.feature = np.zeros(self.size, dtype=np.int16)
        self.part_names: list[str] = []
        self.feature_names: list[str] = []
        self.feature_part: dict[str, str] = {}

    def _id(self, names: list[str], name: str) -> int:
        if name not in names:
            names.append(name)
        return names.index(name) + 1

    def box(
        self,
        part: str,
        x: tuple[int, int],
        y: tuple[int, int],
        z: tuple[int, int],
        *,
        feature: str | None = None,
    ) -> None:
        """Fill ``[x0, x1) x [y0, y1) x [z0, z1)`` (clipped to the shape) with ``part``."""
        feature = feature or part
        if self.feature_part.setdefault(feature, part) != part:
            raise ValueError(f"feature {feature!r} belongs to part {self.feature_part[feature]!r}, not {part!r}")
        sl = self._slices(x, y, z)
        if sl is None:
            return
        self.part[sl] = self._id(self.part_names, part)
        self.feature[sl] = self._id(self.feature_names, feature)

    def mask(self, part: str, mask: np.ndarray, *, feature: str | None = None) -> None:
        """Label every voxel where the boolean ``mask`` (shape-sized) is True."""
        feature = feature or part
        if self.feature_part.setdefault(feature, part) != part:
            raise ValueError(f"feature {feature!r} belongs to part {self.feature_part[feature]!r}, not {part!r}")
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != self.size:
            raise ValueError(f"mask shape {mask.shape} differs from the shape size {self.size}")
        self.part[mask] = self._id(self.part_names, part)
        self.feature[mask] = self._id(self.feature_names, feature)

    def carve(self, x: tuple[int, int], y: tuple[int, int], z: tuple[int, int]) -> None:
        """Empty ``[x0, x1) x [y0, y1) x [z0, z1)`` (openings: doors, windows, arches)."""
        sl = self._slices(x, y, z)
        if sl is None:
            return
        self.part[sl] = 0
        self.feature[sl] = 0

    def _slices(self, x, y, z) -> tuple[slice, slice, slice] | None:
        out = []
        for (a, b), n in zip((x, y, z), self.size):
            a, b = max(0, int(a)), min(n, int(b))
            if a >= b:
                return None
            out.append(slice(a, b))
        return tuple(out)  # type: ignore[return-value]

    @property
    def occupancy(self) -> np.ndarray:
        return self.part > 0
