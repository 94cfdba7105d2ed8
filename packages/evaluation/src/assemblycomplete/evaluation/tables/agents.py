"""The agents compared: PPO (argmax and sampled) vs greedy vs random (beyond the paper).

Each job of the multirun (``experiments/complete.py experiment=agents``) completes one input
with one agent run (the lazy stability mode). Deterministic agents run once; the random agent
and the sampling PPO policy run with three seeds, shown as mean ± standard deviation (over the
seeds, population). The inputs are the paper's five objects (the chair is the one the policy
was trained on) and five categories it never saw.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .builder import Column, Table, rows_markdown
from .completion import COMPLETION_DETAIL, COMPLETION_PACKAGES, completion_frame, rank
from .table1 import CASES as TABLE1_CASES

__all__ = ["AGENTS_TABLE", "CASES", "TRAINED_ON", "agents_frame", "agents_markdown"]

CASES = {
    **TABLE1_CASES,
    "stool_incomplete": "Stool",
    "sofa_incomplete": "Sofa",
    "bed_incomplete": "Bed",
    "tower_incomplete": "Tower",
    "boat_incomplete": "Boat",
}
"""Inputs in table order, with their row names: the paper's objects, then unseen categories."""
PAPER_OBJECTS = tuple(TABLE1_CASES.values())
TRAINED_ON = "chair_paper_no_backrest"
"""The one input the PPO policy was trained on (its category is the only one it saw)."""

AGENTS = ("greedy", "ppo", "ppo_sampled", "random")
METRICS = {
    "final_s_com": "S_com to the reference",
    "truth_s_com": "S_com to the ground truth",
    "truth_iou": "IoU to the ground truth",
    "bricks_added": "Bricks added",
    "seconds_completion": "Seconds (completion)",
}


def _summary(values: pd.Series) -> tuple[float | None, float | None]:
    v = pd.to_numeric(values, errors="coerce").dropna()
    if v.empty:
        return None, None
    return float(v.mean()), float(v.std(ddof=0)) if len(v) > 1 else None


def agents_frame(sweep_dir: Path) -> pd.DataFrame:
    """One row per (input, agent): runs, and for each metric its mean and spread over the seeds."""
    jobs = completion_frame(sweep_dir, list(CASES))
    rows = []
    for (case, agent), g in jobs.groupby(["case", "agent"], sort=False):
        name = CASES.get(case, case)
        row = {
            "object": name,
            "case": case,
            "seen": case == TRAINED_ON,
            "paper_object": name in PAPER_OBJECTS,
            "agent": agent,
            "runs": len(g),
            "seeds": ",".join(str(int(s)) for s in g["seed"].dropna()),
            "reference": ", ".join(dict.fromkeys(g["reference"].astype(str))),
            "stable_runs": int(g["stable"].astype(bool).sum()),
            "timed_out_runs": int(g["timed_out"].astype(bool).sum()),
            "refusals_mean": float(pd.to_numeric(g["refusals"], errors="coerce").mean()),
        }
        for key in METRICS:
            mean, spread = _summary(g[key])
            row[f"{key}_mean"], row[f"{key}_spread"] = mean, spread
        rows.append(row)
    out = pd.DataFrame(rows)
    out["_c"] = rank(out["case"], list(CASES))
    out["_a"] = rank(out["agent"], AGENTS)
    return out.sort_values(["_c", "case", "_a", "agent"]).drop(columns=["_c", "_a"]).reset_index(drop=True)


def _cell(key: str, pct: bool):
    def fmt(row) -> str:
        mean, spread = row[f"{key}_mean"], row[f"{key}_spread"]
        if mean is None or (isinstance(mean, float) and np.isnan(mean)):
            return "-"
        scale = 100.0 if pct else 1.0
        text = f"{scale * mean:.1f}" if (pct or key.startswith("seconds")) else f"{mean:.0f}"
        if spread is not None and not (isinstance(spread, float) and np.isnan(spread)):
            text += f" ± {scale * spread:.1f}"
        return text + (" %" if pct else "")
    return fmt


def _overall(t: pd.DataFrame) -> list[str]:
    """Per agent, the mean over the inputs of each input's mean, for the paper's objects and the unseen ones."""
    lines = ["| Agent | Inputs | S_com to the reference | S_com to the ground truth | IoU to the ground truth | Stable |",
             "|---|---|---|---|---|---|"]
    for agent in [a for a in AGENTS if a in set(t["agent"])]:
        for label, sel in (("the paper's five", t["paper_object"]), ("unseen categories", ~t["paper_object"])):
            g = t[(t["agent"] == agent) & sel]
            if g.empty:
                continue
            cells = [f"{100 * pd.to_numeric(g[f'{k}_mean'], errors='coerce').mean():.1f} %"
                     for k in ("final_s_com", "truth_s_com", "truth_iou")]
            lines.append(f"| {agent} | {label} ({len(g)}) | " + " | ".join(cells)
                         + f" | {int(g['stable_runs'].sum())}/{int(g['runs'].sum())} |")
    return lines


def agents_markdown(t: pd.DataFrame) -> list[str]:
    t = t.assign(
        _obj=t.apply(lambda r: r["object"] + (" (trained on)" if r["seen"] else "") +
                     ("" if r["paper_object"] or r["seen"] else " (unseen)"), axis=1),
        _stable=t.apply(lambda r: f"{r['stable_runs']}/{r['runs']}", axis=1),
        **{f"_{k}": t.apply(_cell(k, pct=k not in ("bricks_added", "seconds_completion")), axis=1) for k in METRICS},
    )
    cols = [Column("_obj", "Input"), Column("agent", "Agent"), Column("reference", "Matched reference"),
            *[Column(f"_{k}", title) for k, title in METRICS.items()], Column("_stable", "Stable")]
    return [
        "# Agents compared: PPO vs greedy vs random",
        "",
        "Each input is matched against the whole library and completed with the lazy stability rule.",
        "greedy and ppo (the trained policy's argmax) run once; random and ppo_sampled (the policy",
        "sampling its actions) over three seeds: mean ± standard deviation over the seeds. Similarities",
        "in percent; the ground truth is the complete original each input was cut from. The PPO policy",
        "was trained on the chair only (`results/checkpoints/ppo_chair/`).",
        "",
        *rows_markdown(t, cols),
        "",
        "Mean over the inputs:",
        "",
        *_overall(t),
        "",
    ]


AGENTS_TABLE = Table(
    name="agents",
    frame=agents_frame,
    markdown=agents_markdown,
    packages=(*COMPLETION_PACKAGES, "torch", "stable-baselines3", "sb3-contrib"),
    detail=COMPLETION_DETAIL,
    csv_drop=("seconds_completion_mean", "seconds_completion_spread"),
    description="PPO (argmax, sampled) vs greedy vs random on the paper's objects and unseen categories",
)
"""The agents comparison, from a multirun of ``experiments/complete.py experiment=agents``."""
