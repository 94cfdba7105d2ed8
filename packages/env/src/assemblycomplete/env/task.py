"""What one episode completes: the input bricks and the target grid on one workspace."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from assemblycomplete.geometry import Assembly, Brick


@dataclass
class CompletionTask:
    """An incomplete structure and the target it should come to resemble, on one grid."""

    initial: Assembly
    """The bricks already there (the input), on the workspace grid."""
    target: np.ndarray
    """The target (the aligned reference) as a bool grid of the workspace's shape."""
    name: str = "task"
    """A label for logs and errors."""
    truth: np.ndarray | None = None
    """The complete original, where known (bool grid of the same shape), for evaluation only."""

    def __post_init__(self) -> None:
        self.target = np.asarray(self.target, dtype=bool)
        shape = tuple(self.initial.grid_size)
        if self.target.shape != shape:
            raise ValueError(
                f"task {self.name!r}: the target grid {self.target.shape} is not the input's grid {shape}"
            )
        if not self.target.any():
            raise ValueError(f"task {self.name!r}: the target is empty")
        if self.truth is not None:
            self.truth = np.asarray(self.truth, dtype=bool)
            if self.truth.shape != shape:
                raise ValueError(f"task {self.name!r}: the ground truth grid {self.truth.shape} is not {shape}")

    @property
    def grid_size(self) -> tuple[int, int, int]:
        return tuple(self.initial.grid_size)  # type: ignore[return-value]


def default_task(grid_size=(12, 12, 12)) -> CompletionTask:
    """A small built-in task (the environment's default, for smoke tests): a 6 x 4 table of
    height 4 whose top and one leg are missing, centred on the grid."""
    X, Y, Z = (int(v) for v in grid_size)
    if X < 8 or Y < 6 or Z < 5:
        raise ValueError(f"the default task needs a grid of at least 8x6x5, got {X}x{Y}x{Z}")
    x0, y0 = (X - 6) // 2, (Y - 4) // 2
    legs = [(x0, y0), (x0 + 5, y0), (x0, y0 + 3), (x0 + 5, y0 + 3)]
    target = np.zeros((X, Y, Z), dtype=bool)
    for lx, ly in legs:
        target[lx, ly, 0:3] = True
    target[x0 : x0 + 6, y0 : y0 + 4, 3] = True
    bricks = [Brick("1x1", lx, ly, z) for lx, ly in legs[:3] for z in range(3)]
    initial = Assembly((X, Y, Z), bricks, name="table_three_legs")
    return CompletionTask(initial, target, name="default_table", truth=target.copy())
