"""Hydra entry point: leave-one-out library matching accuracy (beyond the paper).

    .venv/bin/python experiments/match_accuracy.py experiment=matching

Each job matches every ``matching.shards``-th incomplete variant of the library (offset
``matching.shard``) against the complete objects, its own complete original left out,
ranked by ``matcher.ranking`` (``partial`` or the paper's ``s_com``), and writes
``metrics.json`` (one row per query) into its Hydra output directory. The
``experiment=matching`` preset sweeps both rankings x the shards through joblib and its
collector callback writes ``results/tables/matching.md``.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import hydra
from assemblycomplete.geometry.atomic import atomic_write_text  # first: pins the BLAS kernels (geometry.blas)
from assemblycomplete.geometry.provenance import provenance
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig

from assemblycomplete.pipeline.tracking import hydra_job

log = logging.getLogger(__name__)


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
@hydra_job("match_accuracy")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float:
    from assemblycomplete.inference.matching import leave_one_out

    t0 = time.perf_counter()
    prov = provenance()  # at the start: the code and environment this job runs with
    matcher = instantiate(cfg.matcher)
    library = list(instantiate(cfg.library))
    rows = leave_one_out(matcher, library, shard=cfg.matching.shard, shards=cfg.matching.shards)
    acc = sum(r["correct"] for r in rows) / len(rows) if rows else 0.0
    hc = HydraConfig.get()
    choices = {k: v for k, v in hc.runtime.choices.items() if not k.startswith("hydra")}
    metrics = {
        "table": "matching",
        "shard": cfg.matching.shard,
        "shards": cfg.matching.shards,
        "ranking": matcher.ranking,
        "queries": len(rows),
        "accuracy": acc,
        "seconds": time.perf_counter() - t0,
        "choices": choices,
        "overrides": list(hc.overrides.task),
        "provenance": prov,
        "git_revision": prov["revision"],
        "per_query": rows,
    }
    out = Path(hc.runtime.output_dir)
    atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    log.info("shard %d/%d, ranked by %s: top-1 category accuracy %.1f%% over %d queries", cfg.matching.shard,
             cfg.matching.shards, matcher.ranking, 100 * acc, len(rows))
    return acc


if __name__ == "__main__":
    main()
