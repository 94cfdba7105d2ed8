"""The repair benchmark: inputs that do not stand, completed with repair off and on.

Each job of the multirun (``experiments/repair.py``) completes a shard of the benchmark's
queries (``src/assemblycomplete/protocols/repair_queries.py``: the label-free and foreign cuts
of the matching benchmark that do not stand, random build-order prefixes of library objects that
do not stand) twice, ``complete.repair=false`` and ``true``, and records one row per query in
``by_query`` (``src/assemblycomplete/protocols/repair_job.py``: the query, the bricks that
collapse in it; per completion whether the result stands, its collapsing bricks, IoU and
``S_com`` to the original, seconds; the repair's method, the bricks taken off and put back, why
nothing was taken off, the analyses and seconds it spent). The table gives per query set the
share of results that stand without and with repair, the bricks that collapse, are taken off
and put back, the similarity to the original, the time; the project's targets, met or missed;
how the repairs ended; then every query.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .builder import Table, load_jobs
from .completion import COMPLETION_PACKAGES, QUERY_JOB_DETAIL

__all__ = ["REPAIR", "TARGETS", "repair_frame", "repair_markdown", "repair_summary"]

SETS = ("cuts", "foreign", "prefixes")
"""The query sets in table order (others follow by name)."""
TARGETS = {"stands": 0.95, "time_share": 0.20}
"""The project's targets with repair on: at least 95 % of the inputs that do not stand end as a
standing structure; on average no more bricks taken off than collapse in the input; the repair
adds at most 20 % to the completion's time (its seconds over those of the run without repair,
averaged over the queries)."""
SECONDS = ("off_seconds_total", "on_seconds_total", "repair_seconds")


def repair_frame(sweep_dir) -> pd.DataFrame:
    """The rows of every job's ``by_query`` (the last one of a query seen twice), by query set
    and query."""
    rows = []
    for name, data in load_jobs(sweep_dir):
        by_query = data.get("by_query")
        if not isinstance(by_query, dict):
            raise ValueError(f"{sweep_dir}: job {name} has no by_query rows (not a repair multirun?)")
        rows.extend(by_query.values())
    if not rows:
        raise FileNotFoundError(f"{sweep_dir}: no repair rows in */metrics.json")
    frame = pd.DataFrame(rows).drop_duplicates(subset=["query_set", "query"], keep="last")
    for run in ("off", "on"):  # a result not analysed in the time limit: its collapsing bricks are unknown
        unknown = frame[f"{run}_stable"].isna()
        frame[f"{run}_collapsing"] = frame[f"{run}_collapsing"].astype(object).where(~unknown, None)
    order = {s: i for i, s in enumerate(SETS)}
    key = frame["query_set"].map(lambda s: (order.get(s, len(SETS)), s))
    return frame.assign(_k=key).sort_values(["_k", "query"], kind="stable").drop(columns="_k").reset_index(drop=True)


def _true(values: pd.Series) -> pd.Series:
    return values.map(lambda v: isinstance(v, (bool, np.bool_)) and bool(v))


def _mean(values: pd.Series) -> float | None:
    v = pd.to_numeric(values, errors="coerce").dropna()
    return float(v.mean()) if len(v) else None


def repair_summary(g: pd.DataFrame) -> dict[str, float | int | None]:
    """The figures of a group of rows (queries that ran both ways; ``errors``: those that did not)."""
    ran = g[g["off_error"].isna() & g["on_error"].isna()]
    share = pd.to_numeric(ran["repair_seconds"], errors="coerce") / pd.to_numeric(ran["off_seconds_total"], errors="coerce")
    out: dict[str, float | int | None] = {
        "queries": len(g), "errors": len(g) - len(ran),
        "stands_off_n": int(_true(ran["off_stable"]).sum()), "stands_on_n": int(_true(ran["on_stable"]).sum()),
        "removal_n": int((ran["repair_method"] == "removal").sum()),
        "time_share": _mean(share),
        "seconds_off": float(pd.to_numeric(ran["off_seconds_total"]).median()) if len(ran) else None,
    }
    both = ran[ran["off_stable"].notna() & ran["on_stable"].notna()]  # (the results' collapses: where both analysed)
    out.update(analysed_n=len(both), off_collapsing=_mean(both["off_collapsing"]), on_collapsing=_mean(both["on_collapsing"]))
    for key in ("collapsing_input", "repair_removed", "repair_put_back",
                "repair_not_put_back", "truth_initial_iou", "off_truth_iou", "on_truth_iou", "truth_initial_s_com",
                "off_truth_s_com", "on_truth_s_com", "repair_seconds"):
        out[key] = _mean(ran[key])
    return out


def _pct(n: int, d: int) -> str:
    return "-" if not d else f"{100.0 * n / d:.1f} %"


def _num(v: float | None, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def _sets(rows: pd.DataFrame) -> list[str]:
    present = set(rows["query_set"])
    return [s for s in SETS if s in present] + sorted(present - set(SETS))


def _summary_line(label: str, m: dict) -> str:
    n = m["queries"] - m["errors"]
    share = "-" if m["time_share"] is None else f"{100 * m['time_share']:.1f} %"
    return (f"| {label} | {m['queries']} | {_pct(m['stands_off_n'], n)} | {_pct(m['stands_on_n'], n)} | "
            f"{_num(m['collapsing_input'])} | {_num(m['off_collapsing'])} → {_num(m['on_collapsing'])} ({m['analysed_n']}) | "
            f"{_num(m['repair_removed'])} | {_num(m['repair_put_back'])} | {_num(m['repair_not_put_back'])} | "
            f"{_num(m['truth_initial_iou'], 3)} → {_num(m['off_truth_iou'], 3)} / {_num(m['on_truth_iou'], 3)} | "
            f"{_num(m['truth_initial_s_com'], 3)} → {_num(m['off_truth_s_com'], 3)} / {_num(m['on_truth_s_com'], 3)} | "
            f"{_num(m['seconds_off'], 1)} | {_num(m['repair_seconds'])} ({share}) | "
            f"{m['errors']} |")


def _summary_lines(rows: pd.DataFrame) -> list[str]:
    lines = ["| Query set | Queries | Result stands: off | on | Collapsing in the input (mean) | "
             "Collapsing in the result: off → on (queries with both analysed) | Taken off | Put back | Not put back | "
             "IoU to the original: query → off / on | S_com to the original: query → off / on | "
             "Seconds, off (median) | Repair's seconds (mean; share of off) | Errors |",
             "|---|" + "---|" * 13]
    sets = _sets(rows)
    for s in sets:
        lines.append(_summary_line(s, repair_summary(rows[rows["query_set"] == s])))
    if len(sets) > 1:
        lines.append(_summary_line("all", repair_summary(rows)))
    return lines


def _target_lines(rows: pd.DataFrame) -> list[str]:
    m = repair_summary(rows)
    n = m["queries"] - m["errors"]
    stands = m["stands_on_n"]
    need = TARGETS["stands"]
    stand_cell = f"{stands} of {n} ({_pct(stands, n)}): " + ("met" if n and 100 * stands >= round(100 * need) * n
                                                            else "missed")
    removed, collapse = m["repair_removed"], m["collapsing_input"]
    back = "" if m["repair_not_put_back"] is None else f" ({m['repair_not_put_back']:.2f} not put back)"
    removed_cell = ("-" if removed is None or collapse is None else
                    f"{removed:.2f} taken off{back}, {collapse:.2f} collapse: " + ("met" if removed <= collapse else "missed"))
    share = m["time_share"]
    time_cell = "-" if share is None else f"{100 * share:.1f} %: " + ("met" if share <= TARGETS["time_share"] else "missed")
    return ["| Target (repair on, every query) | Result |", "|---|---|",
            f"| ≥ 95 % of the inputs end standing | {stand_cell} |",
            f"| On average no more bricks taken off than collapse in the input | {removed_cell} |",
            f"| The repair adds ≤ 20 % to the completion's time (mean of its seconds over the run's without repair) | {time_cell} |"]


def _ending_lines(rows: pd.DataFrame) -> list[str]:
    ran = rows[rows["off_error"].isna() & rows["on_error"].isna()]
    lines = ["| How the repair ended | Queries | Result stands |", "|---|---|---|"]
    reasons = ran["repair_reason"].fillna("").map(str)
    removal = ran["repair_method"] == "removal"
    missing = pd.to_numeric(ran["repair_not_put_back"], errors="coerce").fillna(0) > 0
    groups = [("the completion's own bricks (supports the target holds; nothing taken off)",
               (ran["repair_method"] == "additions") & (reasons == "")),
              ("columns added under the collapse (nothing taken off)", ran["repair_method"] == "supports"),
              ("bricks taken off, completed, every one put back", removal & ~missing),
              ("bricks taken off, completed, some not put back", removal & missing)]
    groups += [(f"nothing taken off: {r}", (ran["repair_method"] == "additions") & (reasons == r))
               for r in sorted(set(reasons) - {""})]
    for label, sel in groups:
        g = ran[sel]
        if len(g):
            lines.append(f"| {label} | {len(g)} | {int(_true(g['on_stable']).sum())} |")
    return lines


def _cost_lines(rows: pd.DataFrame) -> list[str]:
    """What the edits cost, on the queries repaired by columns and by taking bricks off: the bound,
    the bricks added and moved, the similarity to the original with repair off and on."""
    lines = ["What the edits cost (means over the queries repaired each way; the bound: the bricks that collapse or "
             "hang on them):", "",
             "| Repaired by | Queries | Collapse | Columns' bricks | Bound | Taken off | Put back | Not put back | "
             "IoU to the original: off → on (change) | S_com to the original: off → on (change) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    ran = rows[rows["off_error"].isna() & rows["on_error"].isna()]
    for method, label in (("supports", "columns"), ("removal", "taking bricks off")):
        g = ran[ran["repair_method"] == method]
        if not len(g):
            continue
        m = {k: _mean(g[k]) if k in g else None for k in (
            "collapsing_input", "repair_supports", "repair_bound", "repair_removed", "repair_put_back",
            "repair_not_put_back", "off_truth_iou", "on_truth_iou", "off_truth_s_com", "on_truth_s_com")}
        d_iou = None if m["on_truth_iou"] is None or m["off_truth_iou"] is None else m["on_truth_iou"] - m["off_truth_iou"]
        d_s = None if m["on_truth_s_com"] is None or m["off_truth_s_com"] is None else m["on_truth_s_com"] - m["off_truth_s_com"]
        lines.append(
            f"| {label} | {len(g)} | {_num(m['collapsing_input'])} | {_num(m['repair_supports'])} | "
            f"{_num(m['repair_bound'])} | {_num(m['repair_removed'])} | {_num(m['repair_put_back'])} | "
            f"{_num(m['repair_not_put_back'])} | {_num(m['off_truth_iou'], 3)} → {_num(m['on_truth_iou'], 3)} "
            f"({_signed(d_iou)}) | {_num(m['off_truth_s_com'], 3)} → {_num(m['on_truth_s_com'], 3)} ({_signed(d_s)}) |")
    return lines + [""] if len(lines) > 4 else []


def _signed(v: float | None) -> str:
    return "-" if v is None else f"{v:+.3f}"


def _cell(v, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return "-"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v).replace("|", "/")


def _n(v) -> str:
    """A count (a column holding a missing value reads as floats: 9.0 is 9)."""
    if isinstance(v, float) and not np.isnan(v) and v.is_integer():
        return str(int(v))
    return _cell(v)


def _query_lines(rows: pd.DataFrame) -> list[str]:
    lines = ["| Query | Set | How | Bricks | Collapse | Off: stands (collapsing) | On: stands (collapsing) | "
             "Method | Columns' bricks / off / back | IoU query → off / on | S_com query → off / on | Seconds off | Repair s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in rows.iterrows():
        if r["off_error"] is not None or r["on_error"] is not None:
            lines.append(f"| {r['query']} | {r['query_set']} | {_cell(r['how'])} | {r['bricks_given']} | error: "
                         f"{_cell(r['off_error'] or r['on_error'])} |" + " |" * 8)
            continue
        lines.append(
            f"| {r['query']} | {r['query_set']} | {_cell(r['how'])} | {r['bricks_given']} | {_n(r['collapsing_input'])} | "
            f"{_cell(r['off_stable'])} ({_n(r['off_collapsing'])}) | {_cell(r['on_stable'])} ({_n(r['on_collapsing'])}) | "
            f"{_cell(r['repair_method'])} | {_n(r.get('repair_supports'))} / {_n(r['repair_removed'])} / "
            f"{_n(r['repair_put_back'])} | "
            f"{_cell(r['truth_initial_iou'])} → {_cell(r['off_truth_iou'])} / {_cell(r['on_truth_iou'])} | "
            f"{_cell(r['truth_initial_s_com'])} → {_cell(r['off_truth_s_com'])} / {_cell(r['on_truth_s_com'])} | "
            f"{_cell(r['off_seconds_total'], 1)} | {_cell(r['repair_seconds'], 2)} |")
    return lines


def repair_markdown(rows: pd.DataFrame) -> list[str]:
    """The table (see the module docstring)."""
    return [
        "# Repair of inputs that do not stand",
        "",
        "Inputs whose one-shot stability analysis finds bricks that collapse: the label-free cuts and the foreign",
        "cuts of the matching benchmark that do not stand, and random build-order prefixes of library objects that",
        "do not stand (seeded). Each completed end to end (`assemblycomplete complete`: the best library match, the",
        "query's family left out, greedy agent, lazy stability mode) with repair off (`--no-repair`, the paper's",
        "behaviour: only bricks are added) and on (the default: the completion's own supports first, else columns",
        "under the collapse, else a few bricks taken off, never more than collapse or hang on them, then put back;",
        "docs/completion.md, \"Inputs that do not stand\"), and compared",
        "with the complete original. Means are over the queries that ran both ways. A result stands when its",
        "one-shot stability analysis says so. Protocol: `src/assemblycomplete/protocols/repair_queries.py`,",
        "`repair_job.py`.",
        "",
        *_summary_lines(rows),
        "",
        "The targets:",
        "",
        *_target_lines(rows),
        "",
        *_ending_lines(rows),
        "",
        *_cost_lines(rows),
        "Every query (IoU and S_com to the original; off / on):",
        "",
        *_query_lines(rows),
        "",
    ]


REPAIR = Table(
    name="repair",
    frame=repair_frame,
    markdown=repair_markdown,
    packages=COMPLETION_PACKAGES,
    detail=QUERY_JOB_DETAIL,
    csv_drop=SECONDS,
    description="inputs that do not stand, completed with repair off and on: standing, bricks moved, IoU and S_com",
)
"""From a multirun of ``experiments/repair.py experiment=repair``."""
