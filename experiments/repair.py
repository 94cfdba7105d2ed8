"""Hydra entry point: the repair benchmark, inputs that do not stand completed with repair off and on.

    .venv/bin/python experiments/repair.py experiment=repair

Each job (:func:`assemblycomplete.protocols.repair_job.repair_job`) takes every
``repair_bench.shards``-th query (offset ``repair_bench.shard``) of each query set of
:mod:`assemblycomplete.protocols.repair_queries` (the unstable label-free and foreign cuts of
the matching benchmark, random build-order prefixes of library objects that do not stand),
writes each with its complete original into ``queries/`` of its Hydra output directory,
completes it end to end with ``complete.repair=false`` and then ``true`` and writes
``metrics.json`` (one row per query). The ``experiment=repair`` preset sweeps the shards through
joblib and its collector callback writes ``results/tables/repair.md``.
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
@hydra_job("repair")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float | None:
    from assemblycomplete.protocols.repair_job import repair_job

    m = repair_job(cfg)
    log.info("shard %d/%d: %d queries that do not stand; the result stands on %d without repair, %d with it, %.0f s",
             m["shard"], m["shards"], m["queries"], m["stands_off"], m["stands_on"], m["seconds"])
    return m["stands_on"] / m["queries"] if m["queries"] else None


if __name__ == "__main__":
    main()
