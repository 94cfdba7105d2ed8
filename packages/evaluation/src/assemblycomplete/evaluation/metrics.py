"""The metrics of a finished episode, under stable names (the columns of the completion tables).

:func:`episode_metrics` compares the final structure with the target grid (the aligned
reference) and, where the complete original is known, with the ground truth; it also
compares the initial (input) structure with both, counts bricks and sums the per-stage
seconds of the steps. Every similarity number comes from
:func:`assemblycomplete.geometry.similarity.similarity_report` (``S_com``, IoU, coverage:
one definition in the project). :func:`log_metrics` does the same from an episode log alone.

Keys (:data:`METRIC_KEYS`; None where a value is unknown: no ground truth, grids instead of
bricks, no steps given):

- ``initial_s_com``, ``final_s_com``: ``S_com`` of the input / final structure to the target;
- ``initial_iou``, ``iou``, ``initial_coverage``, ``coverage``: voxel IoU and coverage (share
  of the target filled) of the input / final structure;
- ``initial_truth_s_com``, ``truth_s_com``, ``initial_truth_iou``, ``truth_iou``: the same
  against the ground truth;
- ``bricks_given``, ``bricks_added``: input bricks, bricks the episode placed;
- ``steps``, ``refused``: ``/step`` records, and unstable actions refused before them;
- ``seconds_masks``, ``seconds_similarity``, ``seconds_policy``, ``seconds_stability``,
  ``seconds_step``: each stage's seconds summed over the steps.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.similarity import as_grid, similarity_report

from .records import STAGES, decode_bricks

if TYPE_CHECKING:
    from .episode_log import EpisodeLog

__all__ = ["METRIC_KEYS", "episode_metrics", "log_metrics", "stage_seconds"]

METRIC_KEYS: tuple[str, ...] = (
    "initial_s_com",
    "final_s_com",
    "initial_iou",
    "iou",
    "initial_coverage",
    "coverage",
    "initial_truth_s_com",
    "truth_s_com",
    "initial_truth_iou",
    "truth_iou",
    "bricks_given",
    "bricks_added",
    "steps",
    "refused",
    *(f"seconds_{s}" for s in STAGES),
)
"""The keys of :func:`episode_metrics`, in order."""


def _is_bricks(v: object) -> bool:
    if isinstance(v, np.ndarray):
        return False
    return isinstance(v, (list, tuple)) and (not v or isinstance(v[0], (Brick, Mapping)))


def _extent(v: object, what: str) -> np.ndarray:
    """The smallest grid shape holding ``v`` (bricks, grid or cells)."""
    if _is_bricks(v):
        bricks = decode_bricks(list(v), what)  # type: ignore[arg-type]
        if not bricks:
            return np.ones(3, np.int64)
        return np.max([(b.x + b.footprint[0], b.y + b.footprint[1], b.z + 1) for b in bricks], axis=0)
    return np.array(as_grid(v).shape, dtype=np.int64)


def _grid(v: object, shape: tuple[int, int, int], what: str) -> np.ndarray:
    if _is_bricks(v):
        return Assembly(shape, decode_bricks(list(v), what)).occupancy  # type: ignore[arg-type]
    g = as_grid(v)
    if any(a > b for a, b in zip(g.shape, shape)):
        raise ValueError(f"{what}: a grid of shape {g.shape} does not fit the {shape} grid")
    if g.shape != shape:
        g = np.pad(g, [(0, s - n) for s, n in zip(shape, g.shape)])
    return g


def stage_seconds(steps: Iterable[Mapping[str, Any]]) -> dict[str, float]:
    """Each stage's seconds (:data:`.records.STAGES`) summed over ``steps`` (missing ones count 0)."""
    total = dict.fromkeys(STAGES, 0.0)
    for s in steps:
        for k, v in (s.get("seconds") or {}).items():
            if k in total and v is not None:
                total[k] += float(v)
    return total


def episode_metrics(final, target, initial, truth=None, *, steps: Sequence[Mapping[str, Any]] | None = None,
                    grid_size: Sequence[int] | None = None, alpha: float = 0.5, beta: float = 0.5) -> dict[str, Any]:
    """The metrics of a finished episode (keys :data:`METRIC_KEYS`).

    ``final`` and ``initial``: bricks (:class:`Brick` or brick records) or occupancy (a boolean
    grid or ``(n, 3)`` cells); ``target`` and ``truth`` (optional): occupancy. ``grid_size``
    defaults to the smallest grid holding everything; grids smaller than it are padded
    (coordinates keep their origin). ``steps``: the ``/step`` records, for the step count,
    the refusals and the per-stage seconds. The final structure must contain the initial one.
    """
    parts = {"final": final, "target": target, "initial": initial}
    if truth is not None:
        parts["truth"] = truth
    if grid_size is None:
        shape = tuple(int(v) for v in np.max([_extent(v, k) for k, v in parts.items()], axis=0))
    else:
        shape = tuple(int(v) for v in grid_size)
    grids = {k: _grid(v, shape, k) for k, v in parts.items()}  # type: ignore[arg-type]
    if (grids["initial"] & ~grids["final"]).any():
        raise ValueError("the final structure does not contain every cell of the initial one")
    out: dict[str, Any] = dict.fromkeys(METRIC_KEYS)
    for when in ("initial", "final"):
        ref = similarity_report(grids[when], grids["target"], alpha=alpha, beta=beta)
        pre = "initial_" if when == "initial" else ""
        out[f"{when}_s_com"] = ref["s_com"]
        out[f"{pre}iou"] = ref["iou"]
        out[f"{pre}coverage"] = ref["coverage"]
        if "truth" in grids:
            tru = similarity_report(grids[when], grids["truth"], alpha=alpha, beta=beta)
            out[f"{pre}truth_s_com"] = tru["s_com"]
            out[f"{pre}truth_iou"] = tru["iou"]
    if _is_bricks(final) and _is_bricks(initial):
        out["bricks_given"] = len(initial)
        out["bricks_added"] = len(final) - len(initial)
    if steps is not None:
        out["steps"] = len(steps)
        out["refused"] = int(sum(int(s.get("refused") or 0) for s in steps))
        out.update({f"seconds_{k}": v for k, v in stage_seconds(steps).items()})
    return out


def log_metrics(log: EpisodeLog, *, alpha: float = 0.5, beta: float = 0.5) -> dict[str, Any]:
    """:func:`episode_metrics` of an episode log alone (the final bricks of its result, or its
    input and steps where it has none)."""
    return episode_metrics(log.final_bricks, log.target_cells, log.input_bricks, log.truth_cells,
                           steps=log.steps, grid_size=log.grid_size, alpha=alpha, beta=beta)
