"""What the completion tables share: the row one completion job records, and how to show it.

Each job of a completion multirun (``experiments/complete.py``) writes, beside the pipeline's
nested figures, one flat row (:func:`assemblycomplete.evaluation.metrics.job_row`, under the
names of :data:`~assemblycomplete.evaluation.metrics.JOB_ROW`) into its ``metrics.json``;
:func:`completion_frame` collects those rows (one per job) in a stable order (the table's
cases in the paper's order, then the agents, then the stability modes). The table modules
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

from ..metrics import JOB_KEYS
from .builder import Column, collect_jobs

__all__ = [
    "AGENT_ORDER",
    "COMPLETION_DETAIL",
    "COMPLETION_PACKAGES",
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

COMPLETION_PACKAGES = ("assemblycomplete-geometry", "assemblycomplete-inference", "assemblycomplete-env",
                       "assemblycomplete-agents", "open3d", "numpy", "scipy", "highspy")
"""The distributions whose versions shape a completion table (its footer lists them)."""
COMPLETION_DETAIL = " (each job's episode log in `<job>/completion/episode.mcap`)"
QUERY_JOB_DETAIL = " (each job's queries and originals in `<job>/queries/`, its completions in `<job>/completions/`)"
"""Where the files of a table's queries lie in its multirun (the benchmarks that write each query
and its original into the job folder: the completion benchmark, the repair benchmark)."""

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
    """One row per completion job of ``sweep_dir`` (:data:`~assemblycomplete.evaluation.metrics.JOB_KEYS`, plus ``job``), ordered by
    ``cases`` (then other cases by name), agent, stability mode, tolerance, similarity rule (on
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
