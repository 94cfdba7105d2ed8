"""One job of the agents-under-inventory experiment (``experiments/inventory.py
experiment=inventory``): the completion benchmark's queries completed by each agent under tight
inventories, judged against the withheld original.

Per query (``inventory.shard::inventory.shards`` of ``inventory.query_sets``, the matching
benchmark's queries with their originals, :func:`.completion_truth.truth_queries`):

1. the greedy agent completes it with unlimited bricks (``env.inventory``'s default), which says
   what greedy would use;
2. the inventories (:func:`tight_inventories`): ``unlimited`` (the default), ``missing_part`` (the
   exact bricks of the part the query lacks: the original's bricks less the query's, per type,
   and none of any other type), ``greedy_70`` (70 % of each type greedy used, rounded down),
   ``one_type_missing`` (what greedy used, without the type it used most; ties: catalogue order);
3. every agent of ``inventory.agents`` (a name -> its ``agent`` config node) completes the query
   under each inventory: one row each, with the S_com and IoU to the original, the bricks added
   and left over.
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter
from pathlib import Path
from typing import Any

from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.geometry.bricks import CATALOGUE
from omegaconf import DictConfig, OmegaConf, open_dict

from .completion_truth import TruthQuery, run_config, truth_queries, write_query
from .completion_truth_job import check_query_sets, check_shard

log = logging.getLogger(__name__)

INVENTORIES = ("unlimited", "missing_part", "greedy_70", "one_type_missing")
"""The inventories of every query, in table order."""
SHARE = 0.7
"""``greedy_70``: the share of greedy's bricks of each type."""
METRICS = ("truth_s_com", "truth_iou", "truth_initial_s_com", "truth_initial_iou", "final_s_com", "bricks_added",
           "ended", "timed_out", "reference", "agent")

__all__ = ["INVENTORIES", "inventory_job", "tight_inventories"]


def _counts(bricks) -> dict[str, int]:
    n = Counter(b.type for b in bricks)
    return {bt.name: n[bt.name] for bt in CATALOGUE}


def tight_inventories(missing: dict[str, int], greedy_used: dict[str, int]) -> dict[str, dict[str, int] | None]:
    """The inventories of one query (module docstring); ``unlimited`` is None (the env's default)."""
    most = max(CATALOGUE, key=lambda bt: (greedy_used[bt.name], -CATALOGUE.index(bt))).name
    return {
        "unlimited": None,
        "missing_part": dict(missing),
        "greedy_70": {k: math.floor(SHARE * v) for k, v in greedy_used.items()},
        "one_type_missing": {k: (0 if k == most else v) for k, v in greedy_used.items()},
    }


def _run(cfg: DictConfig, tq: TruthQuery, files, agent_node: Any, inventory: dict[str, int] | None):
    from assemblycomplete.pipeline.complete import run_completion

    run = run_config(cfg, tq, files, {})
    with open_dict(run):
        run.agent = OmegaConf.create(OmegaConf.to_container(agent_node, resolve=True))
        if inventory is not None:
            run.env.inventory = dict(inventory)
    return run_completion(run)


def _row(tq: TruthQuery, agent: str, name: str, inventory: dict[str, int] | None, result, wall: float) -> dict:
    m = result.metrics
    used = _counts(result.final.bricks[len(result.input):])
    row = {"query": tq.query.name, "query_set": tq.query.query_set, "category": tq.query.category,
           "agent_name": agent, "inventory": name, "error": None, "seconds_wall": wall,
           "inventory_counts": inventory, "bricks_available": None if inventory is None else sum(inventory.values()),
           "bricks_left": None if inventory is None else sum(inventory.values()) - sum(used.values()),
           "used": used}
    row.update({k: m.get(k) for k in METRICS})
    return row


def run_queries(cfg: DictConfig, out_dir: Path) -> list[dict[str, Any]]:
    """Every row of the job's shard (module docstring)."""
    from assemblycomplete.pipeline.complete_config import instantiate

    ic = cfg.inventory
    shard, shards = check_shard(ic.shard, ic.shards)
    sets = check_query_sets(ic.query_sets)
    library = list(instantiate(cfg.library, "library", include_incomplete=True))
    rows = []
    for tq in truth_queries(library, sets, seed=int(cfg.seed), shard=shard, shards=shards):
        files = write_query(tq, out_dir)
        try:
            base = _run(cfg, tq, files, ic.agents.greedy, None)
        except AssemblyError as exc:
            rows.append({"query": tq.query.name, "query_set": tq.query.query_set, "error": str(exc)})
            continue
        original, given = _counts(tq.original.bricks), _counts(tq.assembly.bricks)
        missing = {k: max(0, original[k] - given[k]) for k in original}
        invs = tight_inventories(missing, _counts(base.final.bricks[len(base.input):]))
        for name, inv in invs.items():
            for agent, node in ic.agents.items():
                t0 = time.perf_counter()
                result = base if (agent == "greedy" and inv is None) else _run(cfg, tq, files, node, inv)
                rows.append(_row(tq, str(agent), name, inv, result, time.perf_counter() - t0))
                r = rows[-1]
                log.info("%s [%s, %s]: IoU to the original %.3f, S_com %.3f, +%d bricks, %s left", r["query"], name,
                         agent, r["truth_iou"] or 0.0, r["truth_s_com"] or 0.0, r["bricks_added"], r["bricks_left"])
    return rows


def inventory_job(cfg: DictConfig) -> dict[str, Any]:
    """One job: :func:`run_queries` in the job's output folder; writes and returns its metrics."""
    from assemblycomplete.core.provenance import provenance

    from .jobs import job_context, job_fields, write_metrics

    t0 = time.perf_counter()
    prov = provenance()
    job = job_context()
    rows = run_queries(cfg, Path(job.output_dir))
    metrics = {
        "table": "inventory",
        "shard": int(cfg.inventory.shard),
        "shards": int(cfg.inventory.shards),
        "query_sets": check_query_sets(cfg.inventory.query_sets),
        "agents": list(cfg.inventory.agents),
        "inventories": list(INVENTORIES),
        "rows": len(rows),
        "errors": sum(r.get("error") is not None for r in rows),
        "seconds": time.perf_counter() - t0,
        "choices": job.choices,
        **job_fields(job, prov),
        "per_query": rows,
    }
    write_metrics(job.output_dir, metrics)
    return metrics
