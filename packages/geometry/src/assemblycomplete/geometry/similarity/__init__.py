"""Shape similarity of voxel sets (paper eq. 2-3), made exact: one-shot and brick by brick.

- :mod:`.grids`: voxel sets as grids (input handling, padding, bounding boxes);
- :mod:`.metrics`: the one-shot metrics (``D_CD``, ``CC``, ``rho``, ``S_comp``, ``S_dens``,
  ``S_feat``, ``S_com``, IoU, coverage, the full report);
- :mod:`.incremental`: :class:`IncrementalSimilarity`, ``S_com`` kept up to date brick by brick
  and exact for whole batches of candidates (the action mask's engine), with the vectorized
  kernels of :mod:`.kernels`;
- :mod:`.oracle`: the plain oracles (straight from the definitions) the fast paths are checked
  against.

Definitions, empty-set conventions and the benchmark: ``docs/similarity.md``.
"""

from .grids import as_grid, pad_to_common
from .incremental import IncrementalSimilarity, brick_cells
from .metrics import (
    REPORT_KEYS,
    chamfer_distance,
    connected_components,
    coverage,
    density,
    iou,
    s_com,
    s_com_from_terms,
    s_comp,
    s_dens,
    s_feat,
    s_feat_from,
    similarity_report,
)

__all__ = [
    "REPORT_KEYS",
    "IncrementalSimilarity",
    "as_grid",
    "brick_cells",
    "chamfer_distance",
    "connected_components",
    "coverage",
    "density",
    "iou",
    "pad_to_common",
    "s_com",
    "s_com_from_terms",
    "s_comp",
    "s_dens",
    "s_feat",
    "s_feat_from",
    "similarity_report",
]
