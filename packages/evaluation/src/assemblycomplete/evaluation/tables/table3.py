"""Paper Table 3: the stability mask against none — similarity and time, under a time limit.

Each job of the multirun (``experiments/complete.py experiment=table3``) completes one input
with one stability mode (``off``; ``lazy``: check the chosen brick; ``exact``: check every
candidate, the paper's mask) under ``complete.time_limit`` seconds; a job past the limit is a
timeout, shown with the limit (and the similarity reached by then). Time is the inference
(matching) plus the completion, as the paper counts it; the completion alone beside it. The
paper's "stability mask" figures stand beside both of our stability modes (``lazy`` and
``exact`` give the same structure for the greedy agent), its "no stability mask" figures
beside ``off``.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .builder import Column, Table, grid_markdown, rows_markdown
from .completion import (
    COMPLETION_DETAIL,
    COMPLETION_PACKAGES,
    STABILITY_ORDER,
    completion_frame,
    fmt_seconds,
    pct,
)

__all__ = ["CASES", "PAPER_TABLE3", "TABLE3", "table3_frame", "table3_markdown"]

CASES = {
    "chair_tiny_no_backrest": "Tiny chair",
    "temple_paper_no_roof": "Temple",
    "bench_no_backrest": "Bench",
    "chair_big_half": "Big chair",
}
"""The library's Table 3 inputs, in the paper's order, and the paper's row names."""

PAPER_TABLE3 = {  # object: {mask: (similarity %, seconds) or None for the paper's cross (did not finish)}
    "Tiny chair": {"mask": (100.0, 158.4), "none": (100.0, 11.99), "bricks": 17},
    "Temple": {"mask": (95.9, 772.1), "none": (95.9, 20.92), "bricks": 54},
    "Bench": {"mask": None, "none": (94.9, 353.38), "bricks": 184},
    "Big chair": {"mask": None, "none": (89.6, 3412.95), "bricks": 587},
}


def _paper(obj: str, mode: str) -> tuple[float | None, float | None, bool]:
    """(similarity %, seconds, the paper's cross) for one object and one of our rules."""
    p = PAPER_TABLE3.get(obj)
    if p is None:
        return None, None, False
    fig = p["none"] if mode == "off" else p["mask"]
    if fig is None:
        return None, None, True
    return fig[0], fig[1], False


def table3_frame(sweep_dir: Path) -> pd.DataFrame:
    """One row per job: object, agent, rule, similarity (ours, the paper's), time (inference +
    completion, completion alone, the paper's), timeout and limit, per-stage seconds."""
    jobs = completion_frame(sweep_dir, list(CASES))
    rows = []
    for _, r in jobs.iterrows():
        obj = CASES.get(r["case"], r["case"])
        mode = r["stability_mode"]
        p_sim, p_sec, p_cross = _paper(obj, mode)
        rows.append({
            "object": obj,
            "case": r["case"],
            "agent": r["agent"],
            "stability_mode": mode,
            "reference": r["reference"],
            "reference_bricks": r["reference_bricks"],
            "paper_bricks": PAPER_TABLE3.get(obj, {}).get("bricks"),
            "timed_out": bool(r["timed_out"]),
            "time_limit": r["time_limit"],
            "final_s_com_pct": pct(r["final_s_com"]),
            "truth_s_com_pct": pct(r["truth_s_com"]),
            "paper_s_com_pct": p_sim,
            "seconds": round(float(r["seconds_match"]) + float(r["seconds_completion"]), 2),
            "seconds_completion": round(float(r["seconds_completion"]), 2),
            "paper_seconds": p_sec,
            "paper_timeout": p_cross,
            "bricks_added": int(r["bricks_added"]),
            "refusals": r["refusals"],
            "stable": bool(r["stable"]),
            **{k: round(float(r[k]), 3) for k in ("seconds_match", "seconds_setup", "seconds_masks",
                                                  "seconds_similarity", "seconds_stability", "seconds_policy",
                                                  "seconds_analysis")},
        })
    return pd.DataFrame(rows)


def _paper_cell(r, what: str) -> str:
    if r.paper_timeout:
        return "✗"
    v = r.paper_s_com_pct if what == "sim" else r.paper_seconds
    if v is None or pd.isna(v):
        return "-"
    return f"{v:.1f} %" if what == "sim" else f"{v:g} s"


def _limit(r) -> str:
    return f"timeout ({float(r.time_limit):g} s)"


def _agent_grids(t: pd.DataFrame, objects: list[str], modes: list[str]) -> list[str]:
    """The similarity and time grids (objects x rules) of one agent's runs."""
    cells = {(r.object, r.stability_mode): r for r in t.itertuples(index=False)}

    def title(o: str) -> str:
        r = next((c for (oo, _), c in cells.items() if oo == o), None)
        if r is None:
            return o
        ours, paper = r.reference_bricks, r.paper_bricks
        n = "?" if ours is None or pd.isna(ours) else str(int(ours))
        tail = "" if paper is None or pd.isna(paper) or str(int(paper)) == n else f", paper {int(paper)}"
        return f"{o} ({n}{tail})"

    def sim(o: str, m: str) -> str:
        r = cells.get((o, m))
        if r is None:
            return "-"
        ours = f"{_limit(r)}, {r.final_s_com_pct:.1f} % by then" if r.timed_out else f"{r.final_s_com_pct:.1f} %"
        return f"{ours} / {_paper_cell(r, 'sim')}"

    def sec(o: str, m: str) -> str:
        r = cells.get((o, m))
        if r is None:
            return "-"
        ours = _limit(r) if r.timed_out else f"{fmt_seconds(r.seconds)} ({fmt_seconds(r.seconds_completion)})"
        return f"{ours} / {_paper_cell(r, 'sec')}"

    def column(m: str) -> str:
        return f"stability {m}"

    return [
        "Similarity:", "",
        *grid_markdown("Object", objects, modes, sim, row_title=title, column_title=column),
        "", "Time (s), matching + completion (completion alone):", "",
        *grid_markdown("Object", objects, modes, sec, row_title=title, column_title=column),
        "",
    ]


def table3_markdown(t: pd.DataFrame) -> list[str]:
    modes = [m for m in STABILITY_ORDER if m in set(t["stability_mode"])] + \
        sorted(set(t["stability_mode"]) - set(STABILITY_ORDER))
    objects = list(dict.fromkeys(t["object"]))
    limits = sorted({float(v) for v in t["time_limit"] if v is not None and not pd.isna(v)})
    lines = [
        "# Table 3: stability mask vs none — similarity and time",
        "",
        "Ours / the paper's. Similarity: S_com (percent) of the result to its matched reference.",
        "Time: matching (the inference step) + completion, as the paper counts it; in brackets the",
        "completion alone. Stability rules: off (the paper's \"no stability mask\"), lazy (check the",
        "brick the agent picks, re-pick on failure) and exact (check every candidate: the paper's",
        "mask); the paper's mask figures stand beside both lazy and exact. A run past its time limit",
        "is a timeout (the paper's cross), shown with the similarity it had reached. (n): bricks of the",
        "matched reference (the paper's count in the row title where it differs).",
        "",
        "Time limit per run: " + (", ".join(f"{v:g} s" for v in limits) if limits else "none") + ".",
        "",
    ]
    for agent in dict.fromkeys(t["agent"]):
        lines += [f"Agent: {agent}.", "", *_agent_grids(t[t["agent"] == agent], objects, modes)]
    t = t.assign(_sim=t["truth_s_com_pct"])
    lines += [
        "Per run: S_com to the ground truth (the complete original), bricks added, lazy-rule refusals,",
        "the result's stability, and seconds per stage (summed over the steps; set-up: the first",
        "state's masks):",
        "",
        *rows_markdown(t, [
            Column("object", "Object"), Column("agent", "Agent"), Column("stability_mode", "Rule"),
            Column("timed_out", "Timed out", lambda v: "yes" if v else "no"),
            Column("_sim", "S_com to truth", lambda v: f"{float(v):.1f} %"),
            Column("bricks_added", "Added"), Column("refusals", "Refused"),
            Column("stable", "Stable", lambda v: "✓" if v else "✗"),
            Column("seconds_match", "Matching", fmt_seconds), Column("seconds_setup", "Set-up", fmt_seconds),
            Column("seconds_masks", "Masks", fmt_seconds), Column("seconds_similarity", "Similarity", fmt_seconds),
            Column("seconds_stability", "Stability", fmt_seconds), Column("seconds_policy", "Policy", fmt_seconds),
            Column("seconds_analysis", "Final analysis", fmt_seconds),
        ]),
        "",
    ]
    return lines


TABLE3 = Table(
    name="table3",
    frame=table3_frame,
    markdown=table3_markdown,
    packages=COMPLETION_PACKAGES,
    detail=COMPLETION_DETAIL,
    description="paper Table 3: stability mask vs none, similarity and time under a time limit",
)
"""Paper Table 3, from a multirun of ``experiments/complete.py experiment=table3``."""
