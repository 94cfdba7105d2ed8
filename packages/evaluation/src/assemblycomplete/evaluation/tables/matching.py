"""The matching benchmark: is the category of an unfinished model named?

Each job of the multirun (``experiments/match_accuracy.py``) matches a shard of the benchmark's
queries (``src/assemblycomplete/protocols/matching.py``: ``family_out``, ``cuts``, ``foreign``) with one
ranking (a ``blend`` job also under ``partial``) and records one row per query and ranking in ``per_query``: ``query``, ``query_set``, ``category``,
``how`` (what was taken away), ``ranked_by`` (``blend``, ``partial`` or ``s_com``), ``shortlist`` (0: full
search), ``best``, ``best_category``, ``score``, ``s_com``, ``correct`` (top-1), ``top3``,
``rank_of_category``, ``coarse_rank_of_category``, ``registered``, ``candidates`` and
``seconds``. The table gives top-1 and top-3 per query set and run (ranking, shortlist), the
targets, the cut kinds, the categories, the coarse pass and every miss. Rows recorded before the
query sets had their name say ``variant`` (the committed run records): the table reads them as
``query_set``; the ``.csv`` keeps the column name the rows carry.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .builder import Table, collect_rows

__all__ = ["MATCHING", "QUERY_SET_TITLES", "TARGETS", "matching_frame", "matching_markdown"]


def matching_frame(sweep_dir: Path) -> pd.DataFrame:
    """The per-query rows of every matching job, by query (stable: job order within a query)."""
    return collect_rows(sweep_dir, "per_query").sort_values("query", kind="stable").reset_index(drop=True)


_LABEL = {"blend": "blend", "partial": "partial S_com", "s_com": "S_com"}
"""How each ranking is named in the table (blend: sqrt(S_com x partial S_com), the default)."""
_ORDER = tuple(_LABEL.values())
"""Runs in this order (by their label's start), then any other."""


def _run_order(run: str) -> tuple:
    first = next((i for i, label in enumerate(_ORDER) if run.startswith(label + ",")), len(_ORDER))
    return (first, "full" in run, run)
QUERY_SET_TITLES = {"family_out": "family out (library variants, whole family left out)",
                    "cuts": "label-free cuts of library objects (family left out)",
                    "foreign": "foreign models, cut the label-free ways"}
"""How each query set is named in the table."""
TARGETS = {"family_out": 85.0, "foreign": 75.0}
"""Top-1 targets in percent."""


def _pct(x: pd.Series) -> str:
    return f"{100.0 * x.astype(bool).mean():.1f} % ({int(x.astype(bool).sum())})" if len(x) else "-"


def _with_query_sets(q: pd.DataFrame) -> pd.DataFrame:
    """A copy of the rows with their query set in ``query_set``: rows that name it ``variant``
    (recorded before the rename) are read as such, rows with neither are ``family_out`` (the
    benchmark's only set at first)."""
    q = q.copy()
    legacy = q["variant"] if "variant" in q.columns else pd.Series("family_out", index=q.index)
    q["query_set"] = q["query_set"].fillna(legacy) if "query_set" in q.columns else legacy
    return q.drop(columns=["variant"], errors="ignore")


def matching_markdown(q: pd.DataFrame) -> list[str]:
    """The matching benchmark: top-1 / top-3 per query set and run (ranking, shortlist), the cut
    kinds, the categories, the coarse pass, and every miss."""
    q = _with_query_sets(q)
    q["shortlist"] = q["shortlist"].fillna(0).astype(int) if "shortlist" in q.columns else 0
    q["ranked_by"] = q["ranked_by"].fillna("s_com") if "ranked_by" in q.columns else "s_com"
    if "top3" not in q.columns:
        q["top3"] = q["correct"]
    q["run"] = [f"{_LABEL.get(r, r)}, " + (f"shortlist {k}" if k else "full search")
                for r, k in zip(q["ranked_by"], q["shortlist"])]
    q = q.drop_duplicates(subset=["run", "query_set", "query"], keep="last")
    order = sorted(set(q["run"]), key=_run_order)
    sets = set(q["query_set"])
    query_sets = [v for v in QUERY_SET_TITLES if v in sets] + sorted(sets - set(QUERY_SET_TITLES))
    lines = ["# Library matching: is the unfinished model's category named?", "",
             "Top-1: the best-ranked library object has the query's category; top-3: one of the three",
             "best-ranked objects has it. Queries and protocol: `src/assemblycomplete/protocols/matching.py`,",
             "docs/inference.md (\"Matching benchmark\").", ""]
    lines += ["| Variant | Queries | " + " | ".join(f"{r}: top-1 | top-3" for r in order) + " |",
              "|---|---|" + "---|---|" * len(order)]
    for v in query_sets:
        cells = []
        for r in order:
            g = q[(q["run"] == r) & (q["query_set"] == v)]
            cells.append(f"**{_pct(g['correct'])}** | {_pct(g['top3'])}")
        count = max(int(((q["run"] == r) & (q["query_set"] == v)).sum()) for r in order)
        lines.append(f"| {QUERY_SET_TITLES.get(v, v)} | {count} | " + " | ".join(cells) + " |")
    lines += [""]
    for v, target in TARGETS.items():
        for r in order:
            g = q[(q["run"] == r) & (q["query_set"] == v)]
            if len(g) and not r.startswith("S_com,"):
                got = 100.0 * g["correct"].astype(bool).mean()
                verdict = "met" if got >= target else f"missed by {target - got:.1f} points"
                lines.append(f"- {v}, {r}: top-1 {got:.1f} % against the target {target:.0f} %: {verdict}.")
    lines += ["", "By cut kind (label-free cuts and foreign models), top-1:", "",
              "| Cut | " + " | ".join(f"{v}: " + " / ".join(r.split(",")[0] for r in order) for v in
                                    [v for v in ("cuts", "foreign") if v in query_sets]) + " |",
              "|---|" + "---|" * len([v for v in ("cuts", "foreign") if v in query_sets])]
    q["cut"] = q["how"].fillna("").str.split().str[0] if "how" in q.columns else ""
    for kind in ("top", "side", "oblique", "chunk"):
        cells = []
        for v in (v for v in ("cuts", "foreign") if v in query_sets):
            parts = []
            for r in order:
                g = q[(q["run"] == r) & (q["query_set"] == v) & (q["cut"] == kind)]
                parts.append(_pct(g["correct"]))
            cells.append(" / ".join(parts))
        lines.append(f"| {kind} | " + " | ".join(cells) + " |")
    first = order[0]
    lines += ["", f"By category, top-1 ({first}):", "",
              "| Category | " + " | ".join(query_sets) + " |", "|---|" + "---|" * len(query_sets)]
    for cat in sorted(set(q["category"])):
        cells = []
        for v in query_sets:
            g = q[(q["run"] == first) & (q["query_set"] == v) & (q["category"] == cat)]
            cells.append(f"{int(g['correct'].astype(bool).sum())} / {len(g)}" if len(g) else "-")
        lines.append(f"| {cat} | " + " | ".join(cells) + " |")
    lines += ["", "The coarse pass and the time per query (median over the queries of each run):", "",
              "| Run | Registered in full | Library | Category in the shortlist | Seconds per query |",
              "|---|---|---|---|---|"]
    for r in order:
        g = q[q["run"] == r]
        inlist = "-"
        if "coarse_rank_of_category" in g.columns and (g["shortlist"] > 0).any():
            k = int(g["shortlist"].iloc[0])
            inlist = _pct(g["coarse_rank_of_category"].fillna(10**6) <= k)
        lines.append(f"| {r} | {g['registered'].median():.0f} | {g['candidates'].median():.0f} | {inlist} | "
                     f"{g['seconds'].median():.2f} |")
    lines += ["", f"Every miss ({first}): query, what was taken away, the best reference, its score, and the rank of the",
              "query's category among the fully registered objects (- : not among them):", "",
              "| Variant | Query | Taken away | Best | Score | Rank |", "|---|---|---|---|---|---|"]
    miss = q[(q["run"] == first) & ~q["correct"].astype(bool)]
    for _, r in miss.sort_values(["query_set", "query"]).iterrows():
        rank = "-" if pd.isna(r.get("rank_of_category")) else int(r["rank_of_category"])
        lines.append(f"| {r['query_set']} | {r['query']} | {r.get('how', '')} | {r['best']} ({r['best_category']}) | "
                     f"{r['score']:.3f} | {rank} |")
    lines.append("")
    return lines


MATCHING = Table(
    name="matching",
    frame=matching_frame,
    markdown=matching_markdown,
    packages=("assemblycomplete-geometry", "assemblycomplete-inference", "open3d", "numpy", "scipy"),
    csv_drop=("seconds", "registered_scores", "coarse_scores"),
    description="the matching benchmark: top-1 / top-3 category accuracy per query set and ranking",
)
"""The matching benchmark table, from a multirun of ``experiments/match_accuracy.py``."""
