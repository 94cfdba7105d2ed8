"""Hydra entry point: the agents under tight inventories, judged against the withheld original.

    .venv/bin/python experiments/inventory.py experiment=inventory

Each job (:func:`assemblycomplete.protocols.inventory_job.inventory_job`) takes every
``inventory.shards``-th query (offset ``inventory.shard``) of the matching benchmark's foreign and
label-free (cut) query sets, completes each with greedy and unlimited bricks, then with every agent
of ``inventory.agents`` under each inventory (unlimited, the exact bricks of the missing part,
70 % of what greedy used, greedy's bricks without their most used type), and writes
``metrics.json`` (one row per query, inventory and agent). The preset sweeps the shards and its
collector callback writes ``results/tables/inventory.md``.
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
@hydra_job("inventory")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float | None:
    from assemblycomplete.protocols.inventory_job import inventory_job

    m = inventory_job(cfg)
    log.info("shard %d/%d: %d rows, %d errors, %.0f s", m["shard"], m["shards"], m["rows"], m["errors"], m["seconds"])
    return None


if __name__ == "__main__":
    main()
