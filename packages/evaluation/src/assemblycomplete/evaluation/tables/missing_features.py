"""The paper's "multiple missing features" figure: one chair with 1-4 features removed.

Each job of the multirun (``experiments/complete.py experiment=missing_features``) completes
``chair_missing_N`` (the library's chair without N features) with one agent. The paper shows
the four inputs and the four finished chairs and says the quality "slightly decreases" as more
is removed, without figures; ours: the final similarity per case (to the matched reference and
to the ground truth) as a table, a bar chart, and a contact sheet of inputs and results.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .builder import Column, Table, rows_markdown
from .completion import COMPLETION_DETAIL, COMPLETION_PACKAGES, completion_frame, fmt_pct, fmt_stable, pct

__all__ = ["CASES", "MISSING_FEATURES", "missing_features_figures", "missing_features_frame",
           "missing_features_markdown"]

CASES = ("chair_missing_1", "chair_missing_2", "chair_missing_3", "chair_missing_4")


def _count(case: str, removed) -> int | None:
    if isinstance(removed, str) and removed:
        return len([f for f in removed.split(",") if f.strip()])
    tail = str(case).rsplit("_", 1)[-1]
    return int(tail) if tail.isdigit() else None


def missing_features_frame(sweep_dir: Path) -> pd.DataFrame:
    """One row per job: features removed (count and names), agent, reference, S_com before and
    after (to the reference and to the ground truth), IoU to the truth, bricks, stability."""
    jobs = completion_frame(sweep_dir, list(CASES))
    rows = []
    for _, r in jobs.iterrows():
        rows.append({
            "case": r["case"],
            "features": _count(r["case"], r["features_removed"]),
            "removed": r["features_removed"],
            "agent": r["agent"],
            "stability_mode": r["stability_mode"],
            "reference": r["reference"],
            "initial_s_com_pct": pct(r["initial_s_com"]),
            "final_s_com_pct": pct(r["final_s_com"]),
            "truth_initial_s_com_pct": pct(r["truth_initial_s_com"]),
            "truth_s_com_pct": pct(r["truth_s_com"]),
            "truth_iou_pct": pct(r["truth_iou"]),
            "bricks_given": int(r["bricks_given"]),
            "bricks_added": int(r["bricks_added"]),
            "truth_bricks": r["truth_bricks"],
            "stable": bool(r["stable"]),
            "seconds_total": round(float(r["seconds_total"]), 2),
            "episode_log": None if r["episode_log"] is None else f"{r['job']}/{r['episode_log']}",
        })
    return pd.DataFrame(rows)


def missing_features_markdown(t: pd.DataFrame) -> list[str]:
    modes = ", ".join(sorted(set(t["stability_mode"])))
    return [
        "# Multiple missing features: one chair with 1-4 features removed",
        "",
        "The paper's figure shows the inputs and results only; its text says the quality \"slightly",
        "decreases\" as more features are removed. Ours: S_com (percent) to the matched reference and",
        f"to the ground truth (the complete chair), before -> after. Stability rule: {modes}.",
        "",
        *rows_markdown(t, [
            Column("features", "Features removed"), Column("removed", "Which"), Column("agent", "Agent"),
            Column("reference", "Matched reference"),
            Column("initial_s_com_pct", "Initial S_com", fmt_pct), Column("final_s_com_pct", "Final S_com", fmt_pct),
            Column("truth_initial_s_com_pct", "Initial S_com to truth", fmt_pct),
            Column("truth_s_com_pct", "Final S_com to truth", fmt_pct),
            Column("truth_iou_pct", "Final IoU to truth", fmt_pct),
            Column("bricks_added", "Added"), Column("stable", "Stable", fmt_stable),
            Column("seconds_total", "Seconds"),
        ]),
        "",
        "Figures: `missing_features.png` (final similarity per case), `missing_features_sheet.png`",
        "(inputs above, finished chairs below).",
        "",
    ]


def missing_features_figures(sweep_dir: Path, t: pd.DataFrame, out_dir: Path) -> list[Path]:
    """The bar chart of the similarity per case and the contact sheet (first agent)."""
    from ..figures import before_after_sheet, similarity_bars

    out_dir = Path(out_dir)
    bars = out_dir / "missing_features.png"
    similarity_bars(t, bars, x="features", xlabel="features removed",
                    title="One chair, 1-4 features removed: final similarity")
    first = t[t["agent"] == t["agent"].iloc[0]]
    panels = [(f"{int(r.features)} feature{'s' if r.features != 1 else ''} removed",
               Path(sweep_dir) / r.episode_log if r.episode_log else None) for r in first.itertuples()]
    sheet = out_dir / "missing_features_sheet.png"
    before_after_sheet(panels, sheet, suptitle=f"Inputs (top) and finished chairs (bottom), {first['agent'].iloc[0]} agent")
    return [bars, sheet]


MISSING_FEATURES = Table(
    name="missing_features",
    frame=missing_features_frame,
    markdown=missing_features_markdown,
    packages=COMPLETION_PACKAGES,
    detail=COMPLETION_DETAIL,
    description="the paper's multiple-missing-features figure: final similarity per case, contact sheet",
    figures=missing_features_figures,
)
"""From a multirun of ``experiments/complete.py experiment=missing_features``."""
