"""Hydra entry point: one alignment job, e.g. one cell of the paper's Table 2.

    .venv/bin/python experiments/align.py trial.category=chair method=ransac_icp
    .venv/bin/python experiments/align.py experiment=table2        # the whole table (multirun)

The job (:func:`assemblycomplete.protocols.table2.alignment_job`) builds the aligner from the
config (``hydra.utils.instantiate``), runs ``trial.count`` alignment trials of
``trial.category`` and writes ``metrics.json`` into its Hydra output directory;
:mod:`assemblycomplete.protocols.collect` turns a multirun directory into a table.
"""

from __future__ import annotations

import logging

import _signals  # noqa: F401 - before hydra and NumPy: blocks the stop signals before any thread starts
import assemblycomplete.core  # noqa: F401 - first: pins the BLAS kernels (core.blas)
import hydra
from omegaconf import DictConfig

from assemblycomplete.pipeline.tracking import hydra_job

log = logging.getLogger(__name__)


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
@hydra_job("align")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float:
    from assemblycomplete.protocols.table2 import alignment_job

    metrics = alignment_job(cfg)
    log.info("%s / %s: success %.0f%% over %d trials", metrics["method"], metrics["category"],
             100 * metrics["success_rate"], metrics["trials"])
    return metrics["success_rate"]


if __name__ == "__main__":
    main()
