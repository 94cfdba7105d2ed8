"""The measurement protocols' defaults (and the object library's) as Hydra config nodes,
written once: in the code.

:func:`register_configs` stores them in Hydra's ``ConfigStore`` (structured configs), so the YAML
files under ``conf/`` hold only the wiring and what differs:

* group ``trial``, option ``table2_protocol``: the keyword defaults of
  :func:`.table2.run_alignment_trials` (the protocol's signature owns them; ``category`` has
  none and is left for the YAML to set); ``conf/trial/table2.yaml`` starts from it;
* group ``library``, option ``load_library``: :func:`assemblycomplete.library.load_library`'s
  ``include_incomplete`` default; ``conf/library/*.yaml`` start from it;
* ``protocols_defaults`` (in ``conf/config.yaml``'s defaults list, before the file itself): the
  ``matching`` section, the matching benchmark's query sets (:data:`.matching.QUERY_SETS`) and
  :func:`.matching.run`'s ``shard`` / ``shards`` defaults; the ``completion_truth`` section, the
  same query sets, :func:`.completion_truth_job.run_shard`'s ``shard`` / ``shards`` defaults, every
  option in turn (``option: null``) and one option, ``default``, that overrides nothing; the
  ``repair_bench`` section, the repair benchmark's query sets (:data:`.repair_queries.REPAIR_SETS`),
  :func:`.repair_queries.repair_queries`' prefix settings and :func:`.repair_job.run_shard`'s
  ``shard`` / ``shards`` defaults.

A Hydra plugin module registers them in every process that composes the config
(``hydra_plugins/assemblycomplete_protocols``, in the root distribution).
"""

from __future__ import annotations

from typing import Any

from assemblycomplete.inference.configs import defaults_of

TRIAL_KEYS = ("count", "factor_ranges", "offset", "remove", "iou_threshold", "library_seed", "cache_dir", "generator")
"""The :func:`.table2.run_alignment_trials` settings the ``trial`` section holds (the aligner is
built from the config, the seed is the top-level ``seed``)."""


def trial_node() -> dict[str, Any]:
    """The ``trial`` section's defaults: a category to set, then the protocol's keyword defaults."""
    from .table2 import run_alignment_trials

    return {"category": "???", **defaults_of(run_alignment_trials, TRIAL_KEYS)}


def library_node() -> dict[str, Any]:
    """The ``library`` section's defaults: :func:`~assemblycomplete.library.load_library` and its
    ``include_incomplete``."""
    from assemblycomplete.library import load_library

    return {"_target_": "assemblycomplete.library.load_library", **defaults_of(load_library, ("include_incomplete",))}


def matching_node() -> dict[str, Any]:
    """The ``matching`` section's defaults: every query set, all the queries (one shard)."""
    from .matching import QUERY_SETS, run

    return {"query_sets": list(QUERY_SETS), **defaults_of(run, ("shard", "shards", "recognizer_folds"))}


def completion_truth_node() -> dict[str, Any]:
    """The ``completion_truth`` section's defaults: every query set, all the queries (one shard),
    every option in turn, and the one option of the defaults (``default``: no overrides)."""
    from .completion_truth_job import run_shard
    from .matching import QUERY_SETS

    return {"query_sets": list(QUERY_SETS), **defaults_of(run_shard, ("shard", "shards", "recognizer_folds")), "option": None,
            "options": {"default": {}}}


def repair_bench_node() -> dict[str, Any]:
    """The ``repair_bench`` section's defaults: every query set, the prefixes' settings, all the
    queries (one shard)."""
    from .repair_job import run_shard
    from .repair_queries import REPAIR_SETS, repair_queries

    return {"query_sets": list(REPAIR_SETS), **defaults_of(repair_queries, ("prefix_every", "prefix_draws")),
            **defaults_of(run_shard, ("shard", "shards", "recognizer_folds"))}


def register_configs() -> None:
    """Store the nodes above in Hydra's ``ConfigStore`` (again: the same nodes)."""
    from hydra.core.config_store import ConfigStore

    store = ConfigStore.instance()
    store.store(group="trial", name="table2_protocol", node=trial_node(), provider="assemblycomplete")
    store.store(group="library", name="load_library", node=library_node(), provider="assemblycomplete")
    store.store(name="protocols_defaults", node={"matching": matching_node(), "completion_truth": completion_truth_node(),
                                                    "repair_bench": repair_bench_node()},
                provider="assemblycomplete")
