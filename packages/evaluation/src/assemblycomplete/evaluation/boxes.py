"""Bricks and voxels as boxes: centre and size in studs or metres, and their colours.

Both viewers draw a brick as one axis-aligned box. A grid cell is one stud pitch along x and
y and one brick height along z (7.8 mm x 7.8 mm x 9.6 mm), so a brick at minimum corner
``(x, y, z)`` with footprint ``(sx, sy)`` spans ``[x, x + sx] x [y, y + sy]`` studs and
``[z, z + 1]`` brick heights. :func:`brick_boxes` gives its centre and size either in
``"studs"`` (one unit = one stud pitch, so a brick is ``9.6 / 7.8`` units tall: the real
proportions) or in ``"metres"``. Colours follow the 2-D renderer of the geometry package
(:data:`assemblycomplete.geometry.render.TYPE_COLOURS`), so a brick type has one colour in
every picture the project makes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from assemblycomplete.geometry import Brick
from assemblycomplete.geometry.render import HEIGHT_RATIO, TYPE_COLOURS

__all__ = [
    "BRICK_HEIGHT_M",
    "STUD_PITCH_M",
    "UNITS",
    "brick_boxes",
    "cell_boxes",
    "score_rgba",
    "type_rgba",
]

STUD_PITCH_M = 0.0078
"""Stud pitch in metres (the grid's x and y step)."""
BRICK_HEIGHT_M = 0.0096
"""Brick height in metres (the grid's z step)."""

UNITS = {"studs": (1.0, 1.0, HEIGHT_RATIO), "metres": (STUD_PITCH_M, STUD_PITCH_M, BRICK_HEIGHT_M)}
"""Length of one grid step along (x, y, z) in each unit."""


def _scale(unit: str) -> np.ndarray:
    try:
        return np.array(UNITS[unit], dtype=np.float64)
    except KeyError:
        raise ValueError(f"unknown unit {unit!r} (known: {', '.join(UNITS)})") from None


def brick_boxes(bricks: Sequence[Brick], unit: str = "studs") -> tuple[np.ndarray, np.ndarray]:
    """``(centres, sizes)``, two ``(n, 3)`` float arrays: the box of each brick in ``unit``."""
    scale = _scale(unit)
    if not bricks:
        return np.zeros((0, 3)), np.zeros((0, 3))
    lo = np.array([(b.x, b.y, b.z) for b in bricks], dtype=np.float64)
    ext = np.array([(*b.footprint, 1) for b in bricks], dtype=np.float64)
    return (lo + ext / 2.0) * scale, ext * scale


def cell_boxes(cells: np.ndarray, unit: str = "studs") -> tuple[np.ndarray, np.ndarray]:
    """``(centres, size)`` of unit voxels at integer ``cells`` (``(n, 3)``): one size for all."""
    scale = _scale(unit)
    cells = np.asarray(cells, dtype=np.float64).reshape(-1, 3)
    return (cells + 0.5) * scale, scale.copy()


def _hex_rgba(colour: str, alpha: float) -> tuple[float, float, float, float]:
    h = colour.lstrip("#")
    return (int(h[0:2], 16) / 255.0, int(h[2:4], 16) / 255.0, int(h[4:6], 16) / 255.0, float(alpha))


def type_rgba(bricks: Iterable[Brick], alpha: float = 1.0) -> np.ndarray:
    """``(n, 4)`` RGBA in [0, 1]: each brick coloured by its type (grey for an unknown one)."""
    rows = [_hex_rgba(TYPE_COLOURS.get(b.type, "#888888"), alpha) for b in bricks]
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


COLLAPSE_RGBA = (1.0, 0.0, 1.0, 1.0)
"""Magenta: a brick whose score reached 1 (it collapses)."""


def score_rgba(scores: Sequence[float]) -> np.ndarray:
    """``(n, 4)`` RGBA for stability scores in [0, 1): green (0, no pull needed) through yellow
    to red (near the pull limit); magenta for a score >= 1 or not finite (the brick collapses)."""
    s = np.asarray(scores, dtype=np.float64).reshape(-1)
    out = np.empty((len(s), 4))
    ok = np.isfinite(s) & (s < 1.0)
    t = np.clip(np.where(ok, s, 0.0), 0.0, 1.0)
    out[:, 0] = np.minimum(1.0, 2.0 * t)  # red rises over the first half
    out[:, 1] = np.minimum(1.0, 2.0 * (1.0 - t))  # green falls over the second half
    out[:, 2] = 0.0
    out[:, 3] = 1.0
    out[~ok] = COLLAPSE_RGBA
    return out
