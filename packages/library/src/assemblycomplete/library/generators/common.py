"""Helpers shared by the generators."""

from __future__ import annotations

import math
from typing import Any


def sc(value: float, scale: float, lo: int = 1) -> int:
    """``value * scale`` rounded half up, at least ``lo``."""
    return max(int(lo), int(math.floor(float(value) * float(scale) + 0.5)))


def centred(total: int, width: int) -> tuple[int, int]:
    """The ``[a, a + width)`` interval centred in ``[0, total)``."""
    a = (total - width) // 2
    return (a, a + width)


def spaced(lo: int, hi: int, n: int, width: int) -> list[int]:
    """Start positions of ``n`` blocks of ``width`` spread evenly over ``[lo, hi)``."""
    if n <= 1:
        return [lo + (hi - lo - width) // 2]
    span = hi - lo - width
    return [lo + int(round(i * span / (n - 1))) for i in range(n)]


def check_positive(**values: int) -> None:
    for name, v in values.items():
        if v < 1:
            raise ValueError(f"{name} must be at least 1 after scaling, got {v}")


def slab(thickness: int, width: int, depth: int, leg: int) -> int:
    """Layers of a slab on corner legs: one layer holds only while each of its bricks can
    reach a leg, so wider slabs get (at least) two, the upper layer tying the lower."""
    if min(width, depth) > 2 * leg + 2 or max(width, depth) > 2 * leg + 4:
        return max(2, thickness)
    return max(1, thickness)


def check_style(name: str, value: str, options: tuple[str, ...]) -> None:
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(options)}, got {value!r}")


def ring(shape: Any, part: str, x: tuple[int, int], y: tuple[int, int], z: tuple[int, int], t: int = 1,
         feature: str | None = None) -> None:
    """A rectangular ring of walls ``t`` cells thick round ``x`` x ``y``."""
    (x0, x1), (y0, y1) = x, y
    shape.box(part, (x0, x1), (y0, y0 + t), z, feature=feature)
    shape.box(part, (x0, x1), (y1 - t, y1), z, feature=feature)
    shape.box(part, (x0, x0 + t), (y0, y1), z, feature=feature)
    shape.box(part, (x1 - t, x1), (y0, y1), z, feature=feature)
