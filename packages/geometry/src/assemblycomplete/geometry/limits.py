"""Size limits for untrusted input, checked before any large allocation.

The defaults allow far more than the 48^3 workspace needs; override them with the
environment variables ``ASSEMBLYCOMPLETE_MAX_GRID`` (cells along one axis) and
``ASSEMBLYCOMPLETE_MAX_BRICKS``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    max_grid: int = 256
    """Largest grid extent along any axis, in cells."""
    max_bricks: int = 100_000
    """Largest number of bricks in one model."""


def max_grid() -> int:
    """``Limits.max_grid`` in force (``ASSEMBLYCOMPLETE_MAX_GRID`` overrides the default)."""
    return int(os.environ.get("ASSEMBLYCOMPLETE_MAX_GRID", Limits.max_grid))


def max_bricks() -> int:
    """``Limits.max_bricks`` in force (``ASSEMBLYCOMPLETE_MAX_BRICKS`` overrides the default); one
    environment lookup, cheap enough for the per-brick path of ``Assembly.add``."""
    return int(os.environ.get("ASSEMBLYCOMPLETE_MAX_BRICKS", Limits.max_bricks))


def current_limits() -> Limits:
    """The limits in force: defaults, overridden by the environment."""
    return Limits(max_grid=max_grid(), max_bricks=max_bricks())
