"""What the completion tables share: the row one completion job records, and how to show it.

Each job of a completion multirun (``experiments/complete.py``) writes, beside the pipeline's
nested figures, one flat row under the names of :data:`JOB_KEYS` into its ``metrics.json``;
:func:`completion_frame` collects those rows (one per job) in a stable order (the table's
cases in the paper's order, then the agents, then the stability rules). The table modules
(``table1``, ``table3``, ``missing_features``, ``ablation``) pick their columns from it and put
the paper's figures beside ours.

Similarities are shown in percent (as the paper does); ``S_com`` against the matched
reference (the paper's figure) and, where the complete original is known (the library's
incomplete variants record it), against that ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from .builder import Column, collect_jobs

__all__ = [
    "AGENT_ORDER",
    "COMPLETION_DETAIL",
    "COMPLETION_PACKAGES",
    "JOB_KEYS",
    "REWARD_ORDER",
    "STABILITY_ORDER",
    "STAGE_COLUMNS",
    "STAGE_KEYS",
    "completion_frame",
    "fmt_pct",
    "fmt_seconds",
    "fmt_stable",
    "pct",
    "rank",
]

JOB_KEYS: tuple[str, ...] = (
    "case",                  # the input's name (a library variant, or the input file's stem)
    "features_removed",      # the features the library variant was cut without ("backrest, seat:0.5"), or None
    "agent",                 # greedy | random | ppo | ppo_sampled
    "seed",                  # the run's seed (the random and sampling agents draw from it)
    "stability_mode",        # env.stability: off | lazy | exact
    "env_tol",               # env.tol: the boundary rule's tolerance (cells)
    "env_similarity_mask",   # env.similarity_mask
    "env_reward",            # env.reward: potential | paper
    "reference",             # the matched (or named) reference
    "reference_category",
    "reference_source",      # match | library | file
    "reference_bricks",      # bricks of the reference library object (None for a target file)
    "truth_bricks",          # bricks of the ground truth (None where unknown)
    "match_cached",          # the match was read from the sweep's match cache
    "initial_s_com",         # S_com(input, aligned reference)
    "final_s_com",           # S_com(result, aligned reference)
    "initial_iou",
    "iou",
    "coverage",
    "truth_known",
    "truth_initial_s_com",   # S_com(input, ground truth)
    "truth_s_com",           # S_com(result, ground truth)
    "truth_initial_iou",
    "truth_iou",
    "bricks_given",
    "bricks_added",
    "steps",
    "refusals",              # unstable placements refused by the lazy stability rule
    "terminated",
    "truncated",
    "timed_out",             # stopped by complete.time_limit
    "time_limit",            # complete.time_limit (s) or None
    "stable",                # the result's one-shot stability verdict
    "max_score",
    "input_stable",
    "seconds_match",         # matching (for a cached match: as measured when it was computed)
    "seconds_setup",         # the environment's first state (its masks)
    "seconds_episode",       # the episode
    "seconds_completion",    # set-up + episode: the completion alone
    "seconds_analysis",      # the result's one-shot stability analysis
    "seconds_total",         # the whole run (the match as charged)
    "seconds_masks",         # per stage, summed over the steps: rules 1-5
    "seconds_similarity",    # rule 6 (exact S_com of every candidate) and the state update
    "seconds_stability",     # stability LP checks (lazy or exact rule)
    "seconds_policy",        # the agent's choices
    "seconds_step",          # the environment's step calls
    "episode_log",           # the job's MCAP episode log, relative to the job folder
)
"""The flat row of one completion job (``metrics.json``), with what each key holds."""

COMPLETION_PACKAGES = ("assemblycomplete-geometry", "assemblycomplete-inference", "assemblycomplete-env",
                       "assemblycomplete-agents", "open3d", "numpy", "scipy", "highspy")
"""The distributions whose versions shape a completion table (its footer lists them)."""
COMPLETION_DETAIL = " (each job's episode log in `<job>/completion/episode.mcap`)"

AGENT_ORDER = ("greedy", "random", "ppo", "ppo_sampled")
STABILITY_ORDER = ("off", "lazy", "exact")
REWARD_ORDER = ("potential", "paper")
STAGE_KEYS = ("seconds_match", "seconds_masks", "seconds_similarity", "seconds_stability", "seconds_policy")


def pct(v: Any) -> float | None:
    """A fraction in percent, one decimal (None stays None)."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return None
    return round(100.0 * float(v), 1)


def fmt_pct(v: Any) -> str:
    return f"{float(v):.1f} %"


def fmt_seconds(v: Any) -> str:
    v = float(v)
    return f"{v:.2f}" if v < 100 else f"{v:.1f}"


def fmt_stable(v: Any) -> str:
    return "✓" if bool(v) else "✗"


STAGE_COLUMNS: tuple[Column, ...] = (
    Column("seconds_match", "Matching", fmt_seconds),
    Column("seconds_masks", "Masks (rules 1-5)", fmt_seconds),
    Column("seconds_similarity", "Similarity rule", fmt_seconds),
    Column("seconds_stability", "Stability checks", fmt_seconds),
    Column("seconds_policy", "Policy", fmt_seconds),
    Column("seconds_analysis", "Final analysis", fmt_seconds),
    Column("seconds_total", "Total", fmt_seconds),
)
"""Per-stage seconds of a run (the markdown columns every completion table shows)."""


def rank(values: pd.Series, order: Sequence[str]) -> pd.Series:
    """Each value's place in ``order`` (values not in it after all of them)."""
    known = {v: i for i, v in enumerate(order)}
    return values.map(lambda v: known.get(v, len(known)))


def completion_frame(sweep_dir: str | Path, cases: Sequence[str] = ()) -> pd.DataFrame:
    """One row per completion job of ``sweep_dir`` (:data:`JOB_KEYS`, plus ``job``), ordered by
    ``cases`` (then other cases by name), agent, stability rule, tolerance, similarity rule (on
    first) and reward (potential first). ``ValueError`` if a job lacks the completion row (not a completion sweep)."""
    jobs = collect_jobs(sweep_dir)
    missing = [k for k in ("case", "agent", "final_s_com", "seconds_total") if k not in jobs.columns]
    if missing:
        raise ValueError(f"{sweep_dir}: the jobs' metrics.json lack {', '.join(missing)} (not a completion multirun?)")
    for k in JOB_KEYS:
        if k not in jobs.columns:
            jobs[k] = None
    jobs = jobs[[*JOB_KEYS, "job"]].copy()
    jobs["_c"] = rank(jobs["case"], list(cases))
    jobs["_a"] = rank(jobs["agent"], AGENT_ORDER)
    jobs["_s"] = rank(jobs["stability_mode"], STABILITY_ORDER)
    jobs["_m"] = ~jobs["env_similarity_mask"].astype(bool)
    jobs["_r"] = rank(jobs["env_reward"], REWARD_ORDER)
    keys = ["_c", "case", "_a", "agent", "seed", "_s", "env_tol", "_m", "_r", "env_reward", "job"]
    return jobs.sort_values(keys, kind="stable").drop(columns=["_c", "_a", "_s", "_m", "_r"]).reset_index(drop=True)
