"""Paper Table 1: initial and final similarity and stability of five completed structures.

Each job of the multirun (``experiments/complete.py experiment=table1``) completes one of the
library's paper inputs with one agent, matched against the whole library; the table shows
``S_com`` to the matched reference before and after, and whether the result stands, beside
the paper's figures; then the same against the ground truth (the complete original the input
was cut from), and the time per stage. Its figure (:func:`table1_figures`) is the paper's
Fig. 4: input, matched reference and completed model of each object.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .builder import Column, Table, rows_markdown
from .completion import (
    COMPLETION_DETAIL,
    COMPLETION_PACKAGES,
    STAGE_COLUMNS,
    completion_frame,
    fmt_pct,
    fmt_stable,
    pct,
)

__all__ = ["CASES", "PAPER_TABLE1", "TABLE1", "table1_figures", "table1_frame", "table1_markdown"]

CASES = {
    "plane_no_wings_tail": "Plane",
    "house_unfinished_roof": "House",
    "bench_no_backrest": "Bench",
    "table_missing_leg_top": "Table",
    "chair_paper_no_backrest": "Chair",
}
"""The library's paper inputs, in the paper's order, and the paper's row names."""

PAPER_TABLE1 = {  # initial S_com %, final S_com %, stable
    "Plane": (67.7, 73.2, True),
    "House": (74.7, 77.5, True),
    "Bench": (82.8, 94.9, True),
    "Table": (82.5, 98.8, True),
    "Chair": (77.5, 89.6, False),
}


def table1_frame(sweep_dir: Path) -> pd.DataFrame:
    """One row per job: object, agent, rule, reference, S_com before/after (ours, the paper's),
    stability, the same against the ground truth, bricks and per-stage seconds."""
    jobs = completion_frame(sweep_dir, list(CASES))
    rows = []
    for _, r in jobs.iterrows():
        obj = CASES.get(r["case"], r["case"])
        paper = PAPER_TABLE1.get(obj, (None, None, None))
        rows.append({
            "object": obj,
            "case": r["case"],
            "agent": r["agent"],
            "stability_mode": r["stability_mode"],
            "reference": r["reference"],
            "initial_s_com_pct": pct(r["initial_s_com"]),
            "paper_initial_pct": paper[0],
            "final_s_com_pct": pct(r["final_s_com"]),
            "paper_final_pct": paper[1],
            "stable": bool(r["stable"]),
            "paper_stable": paper[2],
            "truth_initial_s_com_pct": pct(r["truth_initial_s_com"]),
            "truth_s_com_pct": pct(r["truth_s_com"]),
            "truth_initial_iou_pct": pct(r["truth_initial_iou"]),
            "truth_iou_pct": pct(r["truth_iou"]),
            "iou_pct": pct(r["iou"]),
            "bricks_given": int(r["bricks_given"]),
            "bricks_added": int(r["bricks_added"]),
            "truth_bricks": r["truth_bricks"],
            **{k: round(float(r[k]), 3) for k in ("seconds_match", "seconds_masks", "seconds_similarity",
                                                  "seconds_stability", "seconds_policy", "seconds_analysis",
                                                  "seconds_total")},
            "episode_log": None if r["episode_log"] is None else f"{r['job']}/{r['episode_log']}",
        })
    return pd.DataFrame(rows)


def _bricks(r: pd.Series) -> str:
    truth = r.get("truth_bricks")
    tail = "" if truth is None or pd.isna(truth) else f" (original: {int(truth)})"
    return f"{r['bricks_given']} + {r['bricks_added']}{tail}"


def table1_markdown(t: pd.DataFrame) -> list[str]:
    modes = ", ".join(sorted(set(t["stability_mode"])))
    head = [Column("object", "Object"), Column("agent", "Agent")]
    main = rows_markdown(t, [
        *head,
        Column("reference", "Matched reference"),
        Column("initial_s_com_pct", "Initial similarity", fmt_pct, paper="paper_initial_pct"),
        Column("final_s_com_pct", "Final similarity", fmt_pct, paper="paper_final_pct"),
        Column("stable", "Stable", fmt_stable, paper="paper_stable"),
    ])
    t = t.assign(_bricks=t.apply(_bricks, axis=1))
    truth = rows_markdown(t, [
        *head,
        Column("truth_initial_s_com_pct", "Initial S_com", fmt_pct),
        Column("truth_s_com_pct", "Final S_com", fmt_pct),
        Column("truth_initial_iou_pct", "Initial IoU", fmt_pct),
        Column("truth_iou_pct", "Final IoU", fmt_pct),
        Column("iou_pct", "IoU to the reference", fmt_pct),
        Column("_bricks", "Bricks given + added"),
    ])
    stages = rows_markdown(t, [*head, *STAGE_COLUMNS])
    return [
        "# Table 1: similarity and stability of the completed structures",
        "",
        "Ours / the paper's. Similarity is S_com (percent) between the structure and its matched",
        "reference (the best object of the whole library, aligned onto the input), before and after",
        f"the completion; Stable is the StableLego force model's verdict on the result. Stability rule: {modes}.",
        "",
        *main,
        "",
        "Against the ground truth (the complete original each input was cut from; the paper has no such column):",
        "",
        *truth,
        "",
        "Seconds per stage (matching; summed over the steps: masks, similarity rule, stability checks,",
        "policy; then the result's one-shot analysis; total = the whole run):",
        "",
        *stages,
        "",
        "Figure: `fig4_completions.png` in the figures folder (`results/figures/` for the committed table):",
        "input, matched reference and completed model of each object.",
        "",
    ]


def table1_figures(sweep_dir: Path, t: pd.DataFrame, out_dir: Path) -> list[Path]:
    """The paper's Fig. 4 from the jobs' episode logs: one column per object (the first agent
    of each), input / matched reference / completed model."""
    from ..figures import completion_grid

    first = t.drop_duplicates("case", keep="first")
    panels = [(r.object, Path(sweep_dir) / r.episode_log if r.episode_log else None) for r in first.itertuples()]
    agents = ", ".join(dict.fromkeys(first["agent"]))
    path = Path(out_dir) / "fig4_completions.png"
    completion_grid(panels, path, suptitle=f"Input, matched reference and completed model ({agents} agent)")
    return [path]


TABLE1 = Table(
    name="table1",
    frame=table1_frame,
    markdown=table1_markdown,
    packages=COMPLETION_PACKAGES,
    detail=COMPLETION_DETAIL,
    description="paper Table 1: initial and final similarity and stability of five completed structures",
    figures=table1_figures,
)
"""Paper Table 1, from a multirun of ``experiments/complete.py experiment=table1``."""
