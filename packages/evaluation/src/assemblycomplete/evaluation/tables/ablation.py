"""Beyond the paper: an ablation of the action masks and the reward on the Table 1 objects.

Each job of the multirun (``experiments/complete.py experiment=ablation_masks``) completes one
of the five Table 1 inputs with one setting of the boundary tolerance (``env.tol``), the
similarity rule (``env.similarity_mask``) and the reward (``env.reward``). The match does not
depend on these options: the sweep computes it once per input (its match cache). The table
shows, per setting, the final ``S_com`` to the matched reference and to the ground truth for
each object, and a summary (means, stable results, bricks added, episode seconds).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .builder import Column, Table, grid_markdown, rows_markdown
from .completion import (
    AGENT_ORDER,
    COMPLETION_DETAIL,
    COMPLETION_PACKAGES,
    REWARD_ORDER,
    completion_frame,
    fmt_pct,
    fmt_seconds,
    pct,
    rank,
)
from .table1 import CASES

__all__ = ["ABLATION_MASKS", "ablation_frame", "ablation_markdown"]


def ablation_frame(sweep_dir: Path) -> pd.DataFrame:
    """One row per job: object, agent, the three options, S_com and IoU (reference, truth),
    bricks added, stability, steps and seconds."""
    jobs = completion_frame(sweep_dir, list(CASES))
    rows = []
    for _, r in jobs.iterrows():
        rows.append({
            "object": CASES.get(r["case"], r["case"]),
            "case": r["case"],
            "agent": r["agent"],
            "stability_mode": r["stability_mode"],
            "tol": int(r["env_tol"]),
            "similarity_mask": bool(r["env_similarity_mask"]),
            "reward": r["env_reward"],
            "reference": r["reference"],
            "initial_s_com_pct": pct(r["initial_s_com"]),
            "final_s_com_pct": pct(r["final_s_com"]),
            "iou_pct": pct(r["iou"]),
            "truth_s_com_pct": pct(r["truth_s_com"]),
            "truth_iou_pct": pct(r["truth_iou"]),
            "bricks_added": int(r["bricks_added"]),
            "truncated": bool(r["truncated"]),
            "stable": bool(r["stable"]),
            "seconds_episode": round(float(r["seconds_episode"]), 2),
            "match_cached": bool(r["match_cached"]),
        })
    return pd.DataFrame(rows)


def _setting(key: tuple) -> str:
    agent, tol, sim, reward = key
    return f"{agent}, tol {tol}, similarity {'on' if sim else 'off'}, reward {reward}"


def ablation_markdown(t: pd.DataFrame) -> list[str]:
    keys = ["agent", "tol", "similarity_mask", "reward"]
    order = t.assign(_a=rank(t["agent"], AGENT_ORDER), _r=rank(t["reward"], REWARD_ORDER))
    order = order.sort_values(["_a", "agent", "tol", "similarity_mask", "_r", "reward"],
                              ascending=[True, True, True, False, True, True], kind="stable")
    settings = list(dict.fromkeys(tuple(r) for r in order[keys].itertuples(index=False)))
    objects = list(dict.fromkeys(t["object"]))
    cells = {(tuple(r[k] for k in keys), r["object"]): r for _, r in t.iterrows()}
    modes = ", ".join(sorted(set(t["stability_mode"])))

    def grid(col: str) -> list[str]:
        def cell(s, o):
            if o == "mean":
                vals = [cells[(s, oo)][col] for oo in objects if (s, oo) in cells and cells[(s, oo)][col] is not None]
                return "-" if not vals else f"**{sum(vals) / len(vals):.1f} %**"
            r = cells.get((s, o))
            return "-" if r is None or r[col] is None or pd.isna(r[col]) else f"{r[col]:.1f} %"

        return grid_markdown("Setting", settings, [*objects, "mean"], cell, row_title=_setting,
                             column_title=lambda o: "Mean" if o == "mean" else o)

    g = t.groupby(keys, sort=False)
    summary = g.agg(
        final_s_com_pct=("final_s_com_pct", "mean"), truth_s_com_pct=("truth_s_com_pct", "mean"),
        truth_iou_pct=("truth_iou_pct", "mean"), stable=("stable", "sum"), runs=("stable", "size"),
        bricks_added=("bricks_added", "sum"), truncated=("truncated", "sum"), seconds=("seconds_episode", "sum"),
    ).reset_index()
    summary["_order"] = summary[keys].apply(lambda r: settings.index(tuple(r)), axis=1)
    summary = summary.sort_values("_order")
    summary["_setting"] = summary[keys].apply(lambda r: _setting(tuple(r)), axis=1)
    summary["_stable"] = summary["stable"].astype(int).astype(str) + " of " + summary["runs"].astype(str)
    return [
        "# Ablation: boundary tolerance x similarity rule x reward",
        "",
        "Beyond the paper. The five Table 1 inputs, each matched once against the whole library (the",
        "match does not depend on these options), completed under every setting of the boundary",
        "tolerance (env.tol, cells), the similarity rule (env.similarity_mask: a brick must raise",
        "S_com) and the reward (env.reward: potential = Phi(s') - Phi(s), paper = the paper's literal",
        f"form). Stability rule: {modes} (the result's stability is analysed either way).",
        "",
        "Final S_com to the matched reference:",
        "",
        *grid("final_s_com_pct"),
        "",
        "Final S_com to the ground truth (the complete original):",
        "",
        *grid("truth_s_com_pct"),
        "",
        "Summary per setting (means over the objects; stable results; bricks added and episodes",
        "truncated at env.max_steps, summed; episode seconds, summed):",
        "",
        *rows_markdown(summary, [
            Column("_setting", "Setting"),
            Column("final_s_com_pct", "S_com to reference", fmt_pct),
            Column("truth_s_com_pct", "S_com to truth", fmt_pct),
            Column("truth_iou_pct", "IoU to truth", fmt_pct),
            Column("_stable", "Stable"),
            Column("bricks_added", "Bricks added"),
            Column("truncated", "Truncated"),
            Column("seconds", "Episode s", fmt_seconds),
        ]),
        "",
    ]


ABLATION_MASKS = Table(
    name="ablation_masks",
    frame=ablation_frame,
    markdown=ablation_markdown,
    packages=COMPLETION_PACKAGES,
    detail=COMPLETION_DETAIL,
    description="ablation: boundary tolerance x similarity rule x reward on the Table 1 objects",
)
"""From a multirun of ``experiments/complete.py experiment=ablation_masks``."""
