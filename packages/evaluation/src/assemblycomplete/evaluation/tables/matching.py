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
RECOGNIZER_RUN = "recognizer alone"
"""The run of the rows ranked by the recognizer's posterior alone (no registration decides them)."""
_ORDER = ("fused: blend", RECOGNIZER_RUN, "geometric: blend", "fused: partial S_com", "geometric: partial S_com",
          "fused: S_com", "geometric: S_com")
"""Runs in this order (by their label's start: the default matcher first), then any other."""


def _run_order(run: str) -> tuple:
    first = next((i for i, label in enumerate(_ORDER) if run == label or run.startswith(label + ",")), len(_ORDER))
    return (first, "full" in run, run)


def run_label(matcher: str, ranked_by: str, shortlist: int) -> str:
    """A run's column name: the matcher (``fused`` with the recognizer, ``geometric`` without),
    the ranking and the shortlist; the recognizer's posterior alone is :data:`RECOGNIZER_RUN`."""
    if ranked_by == "recognizer":
        return RECOGNIZER_RUN
    return f"{matcher}: {_LABEL.get(ranked_by, ranked_by)}, " + (f"shortlist {shortlist}" if shortlist else "full search")


def _ranking_of(run: str) -> str:
    """The ranking part of a run's label (``blend``, ``partial S_com``, ``S_com``, the recognizer's)."""
    return run.split(", ")[0].split(": ")[-1]
QUERY_SET_TITLES = {"family_out": "family out (library variants, whole family left out)",
                    "cuts": "label-free cuts of library objects (family left out)",
                    "foreign": "foreign models, cut the label-free ways"}
"""How each query set is named in the table."""
TARGETS = {"family_out": 85.0, "cuts": 75.0, "foreign": 75.0}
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


def with_runs(q: pd.DataFrame) -> pd.DataFrame:
    """A copy of the rows with their query set (:func:`_with_query_sets`) and their run's label in
    ``run`` (:func:`run_label`; rows recorded before the matcher was named are ``geometric``)."""
    q = _with_query_sets(q)
    q["shortlist"] = q["shortlist"].fillna(0).astype(int) if "shortlist" in q.columns else 0
    q["ranked_by"] = q["ranked_by"].fillna("s_com") if "ranked_by" in q.columns else "s_com"
    q["matcher"] = q["matcher"].fillna("geometric") if "matcher" in q.columns else "geometric"
    if "top3" not in q.columns:
        q["top3"] = q["correct"]
    q["run"] = [run_label(m, r, k) for m, r, k in zip(q["matcher"], q["ranked_by"], q["shortlist"])]
    return q


def calibration(q: pd.DataFrame, bins: int = 10) -> tuple[float, list[tuple[float, float, int]]]:
    """The expected calibration error of the recognizer's stated probability over the rows of
    :data:`RECOGNIZER_RUN` (``probability`` against ``correct``), and its bins
    (:func:`~assemblycomplete.evaluation.recognition_figures.calibration`)."""
    from ..recognition_figures import calibration as bins_of

    g = q[q["run"] == RECOGNIZER_RUN]
    if not len(g):
        return float("nan"), []
    return bins_of(g["probability"].astype(float).tolist(), g["correct"].astype(bool).tolist(), bins)


CONFUSION_RUNS = ("geometric: blend", RECOGNIZER_RUN, "fused: blend")
"""The runs whose confusion matrices ``matching_confusion.png`` draws (those present, shortlist 8 or any)."""


def matching_figures(sweep_dir: Path, rows: pd.DataFrame, out_dir: Path) -> list[Path]:
    """``matching_confusion.png`` (the geometric matcher, the recognizer alone and the fused
    matcher: true category against the one named, every query) and ``matching_reliability.png``
    (the recognizer's stated probability against how often it is right), where the rows have them."""
    from ..recognition_figures import draw_confusions, draw_reliability

    q = with_runs(rows).drop_duplicates(subset=["run", "query_set", "query"], keep="last")
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    panels = []
    for name in CONFUSION_RUNS:
        runs = sorted({r for r in q["run"] if r == name or r.startswith(name + ", shortlist")}, key=_run_order)
        if runs:
            g = q[q["run"] == runs[0]]
            panels.append((runs[0], list(zip(g["category"].astype(str), g["best_category"].astype(str)))))
    if panels:
        path = out_dir / "matching_confusion.png"
        draw_confusions(path, panels, title=f"Matching benchmark, every query set ({len(panels[0][1])} queries)")
        written.append(path)
    ece, bins = calibration(q)
    if bins:
        path = out_dir / "matching_reliability.png"
        draw_reliability(path, ece, bins, int((q["run"] == RECOGNIZER_RUN).sum()))
        written.append(path)
    return written


def matching_markdown(q: pd.DataFrame) -> list[str]:
    """The matching benchmark: top-1 / top-3 per query set and run (ranking, shortlist), the cut
    kinds, the categories, the coarse pass, and every miss."""
    q = with_runs(q)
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
            if len(g) and _ranking_of(r) != "S_com":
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
    lines += _shortlist_lines(q, order)
    ece, bins = calibration(q)
    if bins:
        n = int((q["run"] == RECOGNIZER_RUN).sum())
        lines += ["", f"The recognizer's stated probability of its best category against how often it is right "
                  f"({n} queries, bins of 0.1; figure `matching_reliability.png`): expected calibration error "
                  f"**{ece:.3f}** (target 0.05).", "",
                  "| Stated probability (mean) | Right | Queries |", "|---|---|---|"]
        lines += [f"| {p:.2f} | {100.0 * a:.1f} % | {c} |" for p, a, c in bins]
    if "recognizer_fold" in q.columns and q["recognizer_fold"].notna().any():
        folds = q[q["recognizer_fold"].notna()].drop_duplicates("query")
        lines += ["", f"Recognised by the k-fold model that never saw their family: {len(folds)} queries "
                  f"({', '.join(f'{k} {v}' for k, v in folds['query_set'].value_counts().sort_index().items())}); "
                  "the foreign queries by the committed model."]
    if "recognizer_sha256" in q.columns and q["recognizer_sha256"].notna().any():
        digests = sorted(set(q["recognizer_sha256"].dropna()))
        lines += ["", "Recognizer checkpoints (sha256): " + ", ".join(f"`{d[:16]}`" for d in digests) + "."]
    lines += ["", f"Every miss ({first}): query, what was taken away, the best reference, its score, and the rank of the",
              "query's category among the fully registered objects (- : not among them):", "",
              "| Variant | Query | Taken away | Best | Score | Rank |", "|---|---|---|---|---|---|"]
    miss = q[(q["run"] == first) & ~q["correct"].astype(bool)]
    for _, r in miss.sort_values(["query_set", "query"]).iterrows():
        rank = "-" if pd.isna(r.get("rank_of_category")) else int(r["rank_of_category"])
        best = f"{r['best']} ({r['best_category']})" if isinstance(r.get("best"), str) else r["best_category"]
        lines.append(f"| {r['query_set']} | {r['query']} | {r.get('how', '')} | {best} | "
                     f"{r['score']:.3f} | {rank} |")
    lines.append("")
    return lines


MATCHING = Table(
    name="matching",
    frame=matching_frame,
    markdown=matching_markdown,
    packages=("assemblycomplete-geometry", "assemblycomplete-inference", "open3d", "numpy", "scipy"),
    csv_drop=("seconds", "registered_scores", "coarse_scores", "probabilities"),
    description="the matching benchmark: top-1 / top-3 category accuracy per query set and matcher (geometric, "
                "recognizer alone, fused) and ranking",
    figures=matching_figures,
)
"""The matching benchmark table, from a multirun of ``experiments/match_accuracy.py``."""



def _shortlist_lines(q: pd.DataFrame, order: list[str]) -> list[str]:
    """Per run: the objects registered in full, the library, how often the query's category was
    among the registered objects (the shortlist the run used), the median seconds per query."""
    lines = ["", "The coarse pass and the time per query (median over the queries of each run):", "",
             "| Run | Registered in full | Library | Category in the shortlist | Seconds per query |",
             "|---|---|---|---|---|"]
    for r in order:
        g = q[q["run"] == r]
        inlist = "-"
        if r != RECOGNIZER_RUN and (g["shortlist"] > 0).any():
            inlist = _pct(g["rank_of_category"].notna())
        lines.append(f"| {r} | {g['registered'].median():.0f} | {g['candidates'].median():.0f} | {inlist} | "
                     f"{g['seconds'].median():.2f} |")
    return lines
