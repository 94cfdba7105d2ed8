"""Library matching accuracy (leave-one-out), one column per ranking criterion.

Each job of the multirun (``experiments/match_accuracy.py``) matches a shard of the library's
incomplete variants and records one row per query in ``per_query``: ``query``,
``category``, ``original``, ``best``, ``best_category``, ``s_com``, ``score``, ``correct``,
``rank_of_category`` and ``ranked_by`` (``partial`` or ``s_com``; rows without it were
ranked by the paper's ``S_com``).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .builder import Table, collect_rows, grid_markdown

__all__ = ["CRITERIA", "MATCHING", "matching_frame", "matching_markdown"]

CRITERIA = {
    "partial": "partial S_com (default, beyond the paper)",
    "s_com": "the paper's S_com",
}
"""Ranking criteria, in the order the table shows them."""
_LABEL = {"partial": "partial S_com", "s_com": "S_com"}


def matching_frame(sweep_dir: Path) -> pd.DataFrame:
    """The per-query rows of every matching job, by query (stable: job order within a query)."""
    return collect_rows(sweep_dir, "per_query").sort_values("query", kind="stable").reset_index(drop=True)


def _normalised(q: pd.DataFrame) -> pd.DataFrame:
    q = q.copy()
    q["ranked_by"] = q["ranked_by"].fillna("s_com") if "ranked_by" in q.columns else "s_com"
    if "score" not in q.columns:
        q["score"] = q["s_com"]
    q["score"] = q["score"].fillna(q["s_com"])
    # one row per (ranking, query): a query collected twice (a rerun shard) counts once, the last read
    return q.drop_duplicates(subset=["ranked_by", "query"], keep="last")


def matching_markdown(q: pd.DataFrame) -> list[str]:
    """The leave-one-out table: accuracy per criterion, per category, and every query."""
    q = _normalised(q)
    crits = [c for c in CRITERIA if (q["ranked_by"] == c).any()]
    if not crits:
        raise ValueError(f"no matching rows ranked by a known criterion ({', '.join(CRITERIA)})")
    by = {c: q[q["ranked_by"] == c].set_index("query") for c in crits}
    n = max(len(d) for d in by.values())
    lines = ["# Library matching accuracy (leave-one-out)", "",
             f"Top-1 category accuracy over {n} incomplete variants (target >= 90 %):", ""]
    for c in crits:
        ok = by[c]["correct"].astype(bool)
        lines.append(f"- ranked by {CRITERIA[c]}: **{100.0 * ok.mean():.1f} %** ({int(ok.sum())} of {len(ok)})")
    lines += [
        "",
        "Each variant is matched against every complete library object except its own complete",
        "original; a query counts as correct when the best reference has its category. The paper's",
        "S_com compares the incomplete structure with the whole aligned reference; the partial S_com",
        "with the reference's closest partial build (whole features left out by greedy backward",
        "elimination; the scale search maximises the same score). See docs/inference.md, \"Ranking\".",
        "",
    ]

    def category_cell(cat: str, c: str) -> str:
        if c == "":
            return str(max(int((by[k]["category"] == cat).sum()) for k in crits))
        g = by[c][by[c]["category"] == cat]["correct"].astype(bool)
        return f"{int(g.sum())} ({100.0 * g.mean():.0f} %)" if len(g) else "-"

    lines += grid_markdown("Category", sorted(q["category"].unique()), ["", *crits], category_cell,
                           column_title=lambda c: "Queries" if c == "" else f"Correct ({_LABEL[c]})")

    def query_cells(name: str, c: str) -> str:
        if c == "":
            known = [by[k].loc[name, "original"] for k in crits if name in by[k].index]
            return str(known[-1]) if known else "-"
        if name not in by[c].index:
            return "- | - | -"
        r = by[c].loc[name]
        mark = "" if bool(r["correct"]) else " **(wrong)**"
        rank = "-" if pd.isna(r["rank_of_category"]) else int(r["rank_of_category"])
        return f"{r['best']} ({r['best_category']}){mark} | {r['score']:.3f} | {rank}"

    names = sorted(set().union(*(set(d.index) for d in by.values())))
    grid = grid_markdown("Query", names, ["", *crits], query_cells,
                         column_title=lambda c: "Left out" if c == "" else f"Best by {_LABEL[c]} | Score | Rank")
    grid[1] = "|---|---|" + "---|---|---|" * len(crits)  # three columns per criterion
    lines += ["", "Every query (best reference, its score, and the rank of the query's own category):", "", *grid, ""]
    return lines


MATCHING = Table(
    name="matching",
    frame=matching_frame,
    markdown=matching_markdown,
    packages=("assemblycomplete-geometry", "assemblycomplete-inference", "open3d", "numpy", "scipy"),
    description="leave-one-out library matching accuracy, per ranking criterion",
)
"""The matching accuracy table, from a multirun of ``experiments/match_accuracy.py``."""
