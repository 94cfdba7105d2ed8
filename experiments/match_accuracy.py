"""Hydra entry point: the matching benchmark (beyond the paper).

    .venv/bin/python experiments/match_accuracy.py experiment=matching

Each job (:func:`assemblycomplete.protocols.matching_job.matching_job`) matches every
``matching.shards``-th query (offset ``matching.shard``) of the benchmark's query sets
``matching.query_sets`` (:mod:`assemblycomplete.protocols.matching`: ``family_out``, ``cuts``,
``foreign``) against the library's complete objects, ranked by ``matcher.ranking`` (``blend``,
``partial`` or the paper's ``s_com``; a ``blend`` job also reports its matches ranked by
``partial``, which shares its alignments) after the coarse pass keeps ``matcher.shortlist``
objects (0: every object is registered), and writes ``metrics.json`` (one row per query) into
its Hydra output directory. The ``experiment=matching`` preset sweeps both rankings x the shards
through joblib and its collector callback writes ``results/tables/matching.md``.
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
@hydra_job("match_accuracy")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float:
    from assemblycomplete.protocols.matching_job import matching_job

    m = matching_job(cfg)
    log.info("shard %d/%d, ranked by %s, shortlist %s: top-1 category accuracy %.1f%% over %d queries",
             m["shard"], m["shards"], m["ranking"], m["shortlist"] or "all", 100 * m["accuracy"], m["queries"])
    return m["accuracy"]


if __name__ == "__main__":
    main()
