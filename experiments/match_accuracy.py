"""Hydra entry point: the matching benchmark (beyond the paper).

    .venv/bin/python experiments/match_accuracy.py experiment=matching

Each job matches every ``matching.shards``-th query (offset ``matching.shard``) of the benchmark
variants ``matching.variants`` (``experiments/matching_benchmark.py``: ``family_out``,
``cuts``, ``foreign``) against the library's complete objects, ranked by ``matcher.ranking``
(``blend``, ``partial`` or the paper's ``s_com``; a ``blend`` job also reports its
matches ranked by ``partial``, which shares its alignments) after the coarse pass keeps ``matcher.shortlist``
objects (0: every object is registered), and writes ``metrics.json`` (one row per query)
into its Hydra output directory. The ``experiment=matching`` preset sweeps both rankings x the
shards through joblib and its collector callback writes ``results/tables/matching.md``.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path

import _signals  # noqa: F401 - before hydra and NumPy: blocks the stop signals before any thread starts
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
    sys.path.insert(0, str(Path(__file__).resolve().parent))  # the benchmark beside this file (also in joblib workers)
    import matching_benchmark as mb

    t0 = time.perf_counter()
    prov = provenance()  # at the start: the code and environment this job runs with
    matcher = instantiate(cfg.matcher)
    library = list(instantiate(cfg.library))
    rows = []
    for variant in cfg.matching.variants:
        qs = mb.queries(variant, library, seed=cfg.seed)
        rows += mb.run(matcher, library, qs, shard=cfg.matching.shard, shards=cfg.matching.shards)
    own = [r for r in rows if r["ranked_by"] == matcher.ranking]  # rows also come under the ranking sharing its alignments
    acc = sum(r["correct"] for r in own) / len(own) if own else 0.0
    hc = HydraConfig.get()
    choices = {k: v for k, v in hc.runtime.choices.items() if not k.startswith("hydra")}
    metrics = {
        "table": "matching",
        "shard": cfg.matching.shard,
        "shards": cfg.matching.shards,
        "variants": list(cfg.matching.variants),
        "ranking": matcher.ranking,
        "shortlist": matcher.shortlist,
        "rankings": list(mb.rankings_of(matcher)),
        "queries": len(own),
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
    log.info("shard %d/%d, ranked by %s, shortlist %s: top-1 category accuracy %.1f%% over %d queries",
             cfg.matching.shard, cfg.matching.shards, matcher.ranking, matcher.shortlist or "all", 100 * acc, len(own))
    return acc


if __name__ == "__main__":
    main()
