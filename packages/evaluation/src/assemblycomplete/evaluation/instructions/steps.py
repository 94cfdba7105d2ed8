"""Building steps: which bricks each page of the instructions adds.

The bricks of a model come in build order; the first ``n_given`` of them are the given
structure (the input a completion started from), the starting picture of the instructions.
The added bricks are grouped into steps:

- ``bricks_per_step=None`` (the default): **a layer at a time**. A step adds every brick of one
  layer that can go on now: the lowest layer among the bricks that would hold on to something
  already built (the baseplate, or a brick directly below or above them), all such bricks of that
  layer. So a step never shows a brick floating in the air; a brick that hangs below a later one
  waits for it and goes on in a later step of its layer. A model built bottom up gets one step
  per layer.
- ``bricks_per_step=N``: the added bricks in build order, N per step (the last may have fewer).

Either way every brick is in exactly one step and the steps are in an order in which each
brick holds on to something placed before (or together with) it, because the build order
itself has that property (each brick is hooked when it is placed).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from assemblycomplete.geometry import Assembly, Brick

__all__ = ["plan_steps"]


def _touches(occ: np.ndarray, b: Brick) -> bool:
    """Whether ``b`` stands on the baseplate or has a filled cell directly below or above it."""
    if b.z == 0:
        return True
    xs, ys, z = b.slices
    below = occ[xs, ys, z - 1].any()
    above = z + 1 < occ.shape[2] and occ[xs, ys, z + 1].any()
    return bool(below or above)


def plan_steps(assembly: Assembly, n_given: int, bricks_per_step: int | None = None) -> list[list[int]]:
    """The steps of ``assembly`` after its first ``n_given`` bricks: a list of build-order
    brick indices per step, each step's indices ascending (see the module docstring)."""
    n = len(assembly)
    if not 0 <= n_given <= n:
        raise ValueError(f"n_given must be from 0 to {n}, got {n_given}")
    added = list(range(n_given, n))
    if bricks_per_step is not None:
        if bricks_per_step < 1:
            raise ValueError(f"bricks_per_step must be at least 1, got {bricks_per_step}")
        return [added[i : i + bricks_per_step] for i in range(0, len(added), bricks_per_step)]
    bricks: Sequence[Brick] = assembly.bricks
    occ = np.zeros(assembly.grid_size, dtype=bool)
    for b in bricks[:n_given]:
        occ[b.slices] = True
    remaining = added
    steps: list[list[int]] = []
    while remaining:
        ready = [i for i in remaining if _touches(occ, bricks[i])]
        if not ready:  # not a valid build order (a floating brick): take the next brick as it comes
            ready = remaining[:1]
        z = min(bricks[i].z for i in ready)
        step = [i for i in ready if bricks[i].z == z]
        for i in step:
            occ[bricks[i].slices] = True
        taken = set(step)
        remaining = [i for i in remaining if i not in taken]
        steps.append(step)
    return steps
