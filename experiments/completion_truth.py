"""Hydra entry point: completions judged against the withheld original (beyond the paper).

    .venv/bin/python experiments/completion_truth.py experiment=completion_truth

Each job (:func:`assemblycomplete.protocols.completion_truth_job.completion_truth_job`) takes every
``completion_truth.shards``-th query (offset ``completion_truth.shard``) of the matching
benchmark's query sets, writes each with its complete original into ``queries/`` of its Hydra
output directory, completes it end to end with every option of ``completion_truth.options`` in
turn (or the one ``completion_truth.option`` names) and writes ``metrics.json`` (one row per
query and option). The ``experiment=completion_truth`` preset sweeps the shards through joblib
and its collector callback writes ``results/tables/completion_truth.md``.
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
@hydra_job("completion_truth")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float | None:
    from assemblycomplete.protocols.completion_truth_job import completion_truth_job

    m = completion_truth_job(cfg)
    rises = "-" if m["truth_iou_rises"] is None else f"{100 * m['truth_iou_rises']:.1f} %"
    log.info("shard %d/%d: %d queries x %d options, IoU to the original rose on %s, %d errors, %.0f s",
             m["shard"], m["shards"], m["queries"], len(m["options"]), rises, m["errors"], m["seconds"])
    return m["truth_iou_gain_mean"]


if __name__ == "__main__":
    main()
