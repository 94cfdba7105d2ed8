"""Completions judged against the withheld original: does completing an unfinished model bring
it closer to the model it was cut from?

Each job of the multirun (``experiments/completion_truth.py``) completes a shard of the matching
benchmark's queries (``family_out``, ``cuts``, ``foreign``) end to end with one or more options
(config overrides; the option without any is the default pipeline) and records one row per query
and option in ``per_query`` (``src/assemblycomplete/protocols/completion_truth.py``): the query,
its set, category and cut (``how``), the option, the matched reference, IoU and ``S_com`` of the
query and of the result to the original (``truth_initial_iou``, ``truth_iou``,
``truth_initial_s_com``, ``truth_s_com``), whether the query and the result stand, the seconds,
and ``error`` where the pipeline refused the query. The table gives per option and query set
the share of queries whose similarity to the original rises or falls, the means before and
after, the results that stand, the time; then the project's targets, met or missed; the cut
kinds; the categories (the default option). The figure: IoU to the original before vs after,
one point per query, one panel per option.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .builder import Table, collect_rows
from .completion import COMPLETION_PACKAGES, QUERY_JOB_DETAIL
from .matching import QUERY_SET_TITLES

__all__ = ["COMPLETION_TRUTH", "GAIN_TOL", "TARGETS", "completion_truth_figures", "completion_truth_frame",
           "completion_truth_markdown", "summary"]

GAIN_TOL = 1e-9
"""A change of IoU or ``S_com`` larger than this is a rise (smaller than minus this, a fall):
far above the last bits float arithmetic may differ by between CPUs, far below one brick's effect."""
COLUMNS = ("query", "query_set", "category", "how", "option", "option_overrides", "default", "reference",
           "reference_category", "correct", "target_source", "evidence", "truth_initial_iou", "truth_iou",
           "truth_initial_s_com", "truth_s_com", "bricks_given", "bricks_added", "input_stable", "stable",
           "timed_out", "error", "seconds_match", "seconds_completion", "seconds_total")
"""The row's columns in the table's rows, in this order (other scalar figures of the rows follow)."""
LEFT_OUT = ("excluded", "query_file", "truth_file", "completed_file", "replay", "frame_shift", "collapsing",
            "input_collapsing", "stage_seconds")
"""Row fields not in the table's rows (file names of one job, lists)."""
TARGETS = {"query_sets": ("foreign", "cuts"), "iou_rises": 0.80, "iou_falls": 0.10, "iou_gain": 0.10,
           "s_com_rises": 0.90, "stable_kept": 1.0}
"""The project's targets on the foreign and label-free queries: IoU to the original rises on at
least 80 % and falls on at most 10 %, its mean rises by at least 0.10, ``S_com`` to the
original rises on at least 90 %, every result from a stable input stands."""


def _flag(values: pd.Series) -> pd.Series:
    """True where a value is True (None, NaN and False are not)."""
    return values.map(lambda v: isinstance(v, (bool, np.bool_)) and bool(v))


def completion_truth_frame(sweep_dir: Path) -> pd.DataFrame:
    """The rows of every job (the last one of an option and query seen twice), by option (the
    default first, then in the order met), query set and query; the changes ``iou_change`` and
    ``s_com_change``; the cut kind ``cut`` (the first word of ``how``; None for library variants)."""
    rows = collect_rows(sweep_dir, "per_query")
    missing = [k for k in ("query", "query_set", "option", "truth_iou", "truth_initial_iou") if k not in rows.columns]
    if missing:
        raise ValueError(f"{sweep_dir}: the jobs' per_query rows lack {', '.join(missing)} "
                         "(not a completion_truth multirun?)")
    for k in COLUMNS:
        if k not in rows.columns:
            rows[k] = None
    rows = rows.drop_duplicates(subset=["option", "query_set", "query"], keep="last")
    rows["evidence"] = rows["evidence"].map(_evidence_words)
    rows["iou_change"] = pd.to_numeric(rows["truth_iou"]) - pd.to_numeric(rows["truth_initial_iou"])
    rows["s_com_change"] = pd.to_numeric(rows["truth_s_com"]) - pd.to_numeric(rows["truth_initial_s_com"])
    rows["cut"] = [h.split()[0] if s != "family_out" and isinstance(h, str) and h else None
                   for s, h in zip(rows["query_set"], rows["how"])]
    extra = [c for c in rows.columns if c not in COLUMNS and c not in LEFT_OUT and c not in ("iou_change", "s_com_change", "cut")
             and not rows[c].map(lambda v: isinstance(v, (list, dict))).any()]
    rows = rows[[*COLUMNS[:4], "cut", *COLUMNS[4:16], "iou_change", "s_com_change", *COLUMNS[16:], *extra]]
    options = _options(rows)
    sets = [s for s in QUERY_SET_TITLES if s in set(rows["query_set"])] + sorted(set(rows["query_set"]) - set(QUERY_SET_TITLES))
    key = pd.DataFrame({"o": rows["option"].map(options.index), "s": rows["query_set"].map(sets.index)}, index=rows.index)
    order = key.assign(q=rows["query"]).sort_values(["o", "s", "q"], kind="stable").index
    return rows.loc[order].reset_index(drop=True)


def _options(rows: pd.DataFrame) -> list[str]:
    """The options in table order: those that override nothing (the default pipeline) first."""
    seen = list(dict.fromkeys(rows["option"]))
    default = {o for o, d in zip(rows["option"], _flag(rows["default"])) if d}
    return [o for o in seen if o in default] + [o for o in seen if o not in default]


def summary(g: pd.DataFrame) -> dict[str, float | int | None]:
    """The figures of one group of rows: ``queries``, ``errors``, ``timed_out``; the queries
    whose IoU / ``S_com`` to the original rises or falls (``iou_rises_n``, ...; errors count as
    neither) and their shares of the queries; the means before and after and of the change over
    the queries that ran; the results that stand (``stands``: their share) and the stable inputs
    whose result stands (``stable_kept_n`` of ``stable_inputs``); correct categories; the median
    seconds of a run."""
    ran = g[g["error"].isna()]
    n = len(g)
    out: dict[str, float | int | None] = {"queries": n, "errors": n - len(ran),
                                          "timed_out": int(_flag(ran["timed_out"]).sum())}
    for key, before, after in (("iou", "truth_initial_iou", "truth_iou"),
                               ("s_com", "truth_initial_s_com", "truth_s_com")):
        change = ran[f"{key}_change"]
        out[f"{key}_rises_n"] = int((change > GAIN_TOL).sum())
        out[f"{key}_falls_n"] = int((change < -GAIN_TOL).sum())
        out[f"{key}_before"] = float(pd.to_numeric(ran[before]).mean()) if len(ran) else None
        out[f"{key}_after"] = float(pd.to_numeric(ran[after]).mean()) if len(ran) else None
        out[f"{key}_gain"] = float(change.mean()) if len(ran) else None
    stands, stable_in = _flag(ran["stable"]), _flag(ran["input_stable"])
    out.update(stands_n=int(stands.sum()), stable_inputs=int(stable_in.sum()),
               stable_kept_n=int((stands & stable_in).sum()), correct_n=int(_flag(g["correct"]).sum()))
    for key in ("iou_rises", "iou_falls", "s_com_rises", "s_com_falls", "stands", "correct"):
        out[key] = out[f"{key}_n"] / n if n else None
    out["stable_kept"] = out["stable_kept_n"] / out["stable_inputs"] if out["stable_inputs"] else None
    out["seconds_median"] = float(pd.to_numeric(ran["seconds_total"]).median()) if len(ran) else None
    return out


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100.0 * v:.1f} %"


def _num(v: float | None, signed: bool = False, digits: int = 3) -> str:
    return "-" if v is None else (f"{v:+.{digits}f}" if signed else f"{v:.{digits}f}")


def _is_default(option: str, rows: pd.DataFrame) -> bool:
    """Whether ``option`` overrides nothing (the default pipeline)."""
    return bool(_flag(rows.loc[rows["option"] == option, "default"]).all())


def _overrides(option: str, rows: pd.DataFrame) -> str:
    return str(rows.loc[rows["option"] == option, "option_overrides"].iloc[0] or "")


def _label(option: str, rows: pd.DataFrame) -> str:
    """The option's name in the table: the default in bold, the others with their overrides."""
    return f"**{option}** (the defaults)" if _is_default(option, rows) else f"{option} (`{_overrides(option, rows)}`)"


def _sets(rows: pd.DataFrame) -> list[str]:
    present = set(rows["query_set"])
    return [s for s in QUERY_SET_TITLES if s in present] + sorted(present - set(QUERY_SET_TITLES))


def _main_line(label: str, s: str, m: dict) -> str:
    return (f"| {label} | {s} | {m['queries']} | {_pct(m['iou_rises'])} | {_pct(m['iou_falls'])} | "
            f"{_num(m['iou_before'])} → {_num(m['iou_after'])} ({_num(m['iou_gain'], True)}) | "
            f"{_pct(m['s_com_rises'])} | {_pct(m['s_com_falls'])} | {_num(m['s_com_before'])} → "
            f"{_num(m['s_com_after'])} ({_num(m['s_com_gain'], True)}) | {_pct(m['stands'])} | "
            f"{_pct(m['stable_kept'])} of {m['stable_inputs']} | {_pct(m['correct'])} | {m['errors']} | "
            f"{m['timed_out']} | {_num(m['seconds_median'], digits=1)} |")


def _main_lines(rows: pd.DataFrame, options: list[str], sets: list[str]) -> list[str]:
    lines = ["| Option | Query set | Queries | IoU rises | IoU falls | Mean IoU before → after (change) | "
             "S_com rises | S_com falls | Mean S_com before → after (change) | Result stands | "
             "Stable input: result stands | Correct category | Errors | Timed out | Median s |",
             "|---|---|" + "---|" * 13]
    for option in options:
        mine = rows[rows["option"] == option]
        for s in sets:
            g = mine[mine["query_set"] == s]
            if len(g):
                lines.append(_main_line(_label(option, rows), s, summary(g)))
        if len(sets) > 1:
            lines.append(_main_line(_label(option, rows), "all", summary(mine)))
    return lines


def _at_least(got_n: int, n: int, target: float) -> str:
    """Share ``got_n / n`` against a share it must reach (compared in whole numbers: exact)."""
    if round(100 * target) * n <= 100 * got_n:
        return f"{_pct(got_n / n)}: met"
    return f"{_pct(got_n / n)}: missed by {100 * (target - got_n / n):.1f} points"


def _at_most(got_n: int, n: int, target: float) -> str:
    if 100 * got_n <= round(100 * target) * n:
        return f"{_pct(got_n / n)}: met"
    return f"{_pct(got_n / n)}: missed by {100 * (got_n / n - target):.1f} points"


def _target_lines(rows: pd.DataFrame, options: list[str]) -> list[str]:
    t = TARGETS
    lines = ["| Option | Query set | IoU rises (≥ 80 %) | IoU falls (≤ 10 %) | Mean IoU change (≥ +0.10) | "
             "S_com rises (≥ 90 %) | Stable input: result stands (all) |", "|---|---|---|---|---|---|---|"]
    for option in options:
        for s in t["query_sets"]:
            g = rows[(rows["option"] == option) & (rows["query_set"] == s)]
            if g.empty:
                continue
            m, n = summary(g), len(g)
            gain = m["iou_gain"]
            gain_cell = "-" if gain is None else (f"{gain:+.3f}: met" if gain >= t["iou_gain"]
                                                  else f"{gain:+.3f}: missed by {t['iou_gain'] - gain:.3f}")
            fell = m["stable_inputs"] - m["stable_kept_n"]
            kept_cell = ("no stable input" if not m["stable_inputs"] else
                         f"{m['stable_kept_n']} of {m['stable_inputs']}: " + ("met" if not fell else f"missed by {fell}"))
            lines.append(f"| {_label(option, rows)} | {s} | {_at_least(m['iou_rises_n'], n, t['iou_rises'])} | "
                         f"{_at_most(m['iou_falls_n'], n, t['iou_falls'])} | {gain_cell} | "
                         f"{_at_least(m['s_com_rises_n'], n, t['s_com_rises'])} | {kept_cell} |")
    return lines


def _cell(g: pd.DataFrame) -> str:
    if g.empty:
        return "-"
    m = summary(g)
    return f"{_pct(m['iou_rises'])} / {_pct(m['iou_falls'])} / {_num(m['iou_gain'], True)} ({m['queries']})"


def _cut_lines(rows: pd.DataFrame, options: list[str]) -> list[str]:
    lines = ["| Query set | Cut | " + " | ".join(options) + " |", "|---|---|" + "---|" * len(options)]
    for s in (s for s in ("cuts", "foreign") if s in set(rows["query_set"])):
        for kind in dict.fromkeys(rows.loc[rows["query_set"] == s, "cut"].dropna()):
            cells = [_cell(rows[(rows["option"] == o) & (rows["query_set"] == s) & (rows["cut"] == kind)])
                     for o in options]
            lines.append(f"| {s} | {kind} | " + " | ".join(cells) + " |")
    return lines


def _category_lines(rows: pd.DataFrame, option: str, sets: list[str]) -> list[str]:
    lines = ["| Category | " + " | ".join(sets) + " |", "|---|" + "---|" * len(sets)]
    mine = rows[rows["option"] == option]
    for cat in sorted(set(mine["category"])):
        lines.append(f"| {cat} | " + " | ".join(_cell(mine[(mine["category"] == cat) & (mine["query_set"] == s)])
                                               for s in sets) + " |")
    return lines


def _time_lines(rows: pd.DataFrame, options: list[str]) -> list[str]:
    lines = ["| Option | Runs | Match (median s) | Completion (median s) | Run, the match as charged (median s) | "
             "This benchmark's wall clock (sum, s) |", "|---|---|---|---|---|---|"]
    for option in options:
        g = rows[(rows["option"] == option) & rows["error"].isna()]
        med = [_num(float(pd.to_numeric(g[k]).median()) if len(g) else None, digits=2)
               for k in ("seconds_match", "seconds_completion", "seconds_total")]
        wall = pd.to_numeric(g["seconds_wall"]).sum() if "seconds_wall" in g else float("nan")
        lines.append(f"| {option} | {len(g)} | " + " | ".join(med) + f" | {_num(float(wall), digits=0)} |")
    return lines


def _error_lines(rows: pd.DataFrame) -> list[str]:
    bad = rows[rows["error"].notna()]
    if bad.empty:
        return ["No query was refused by the pipeline."]
    lines = ["Queries the pipeline refused (counted as neither rising nor falling):", "",
             "| Option | Query set | Query | Error |", "|---|---|---|---|"]
    for _, r in bad.iterrows():
        lines.append(f"| {r['option']} | {r['query_set']} | {r['query']} | {str(r['error']).replace('|', '/')} |")
    return lines


def completion_truth_markdown(rows: pd.DataFrame) -> list[str]:
    """The table (see the module docstring)."""
    options, sets = _options(rows), _sets(rows)
    default = [o for o in options if _is_default(o, rows)]
    first = default[0] if default else options[0]
    which = (f"The default pipeline is the option `{first}` (it overrides nothing)." if default else
             f"No option runs the defaults (each overrides something); the breakdowns show `{first}`.")
    return [
        "# Completions judged against the withheld original",
        "",
        "Every query of the matching benchmark (library variants with their family left out, label-free cuts of",
        "library objects with their family left out, foreign models cut the label-free ways), completed end to end",
        "(`assemblycomplete complete`: the best library match as the target, greedy agent, lazy stability mode)",
        "once per option, and compared with the complete original it was cut from, in the query's frame. A",
        f"similarity rises (falls) when it changes by more than {GAIN_TOL:g}; the shares are of all the",
        "queries (a query the pipeline refused counts as neither), the means of those that ran. A result stands",
        "when its one-shot stability analysis says so. " + which,
        "Protocol: `src/assemblycomplete/protocols/completion_truth.py`, docs/evaluation.md.",
        "",
        *_main_lines(rows, options, sets),
        "",
        "The targets on the foreign and label-free queries:",
        "",
        *_target_lines(rows, options),
        "",
        "By cut kind: IoU to the original rises / falls / mean change (queries):",
        "",
        *_cut_lines(rows, options),
        "",
        f"By category ({first}): IoU to the original rises / falls / mean change (queries):",
        "",
        *_category_lines(rows, first, sets),
        "",
        "Seconds per run (match: as computed, also for a match read from the cache; completion: set-up and",
        "episode; the wall clock includes the library's loading and the match cache's lookups):",
        "",
        *_time_lines(rows, options),
        "",
        *_error_lines(rows),
        "",
        "Figure: `completion_truth.png` in the figures folder (`results/figures/` for the committed table): IoU to",
        "the original before and after, one point per query, one panel per option.",
        "",
    ]


SET_COLOURS = {"family_out": "tab:blue", "cuts": "tab:orange", "foreign": "tab:green"}


def completion_truth_figures(sweep_dir: Path, rows: pd.DataFrame, out_dir: Path) -> list[Path]:
    """``completion_truth.png``: IoU to the original before (x) and after (y) per query, coloured
    by query set, one panel per option; points above the diagonal moved towards the original."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from assemblycomplete.geometry.render import save_figure

    options = _options(rows)
    cols = min(3, len(options))
    nrows = -(-len(options) // cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(3.6 * cols, 3.9 * nrows), squeeze=False)
    for ax in axes.flat[len(options):]:
        ax.set_axis_off()
    for ax, option in zip(axes.flat, options):
        g = rows[(rows["option"] == option) & rows["error"].isna()]
        for s in _sets(rows):
            h = g[g["query_set"] == s]
            ax.scatter(pd.to_numeric(h["truth_initial_iou"]), pd.to_numeric(h["truth_iou"]), s=9, alpha=0.6,
                       color=SET_COLOURS.get(s), label=f"{s} ({len(h)})")
        ax.plot([0, 1], [0, 1], color="black", lw=0.8)
        ax.set(xlim=(0, 1), ylim=(0, 1), xlabel="IoU to the original, query")
        ax.set_title(f"{option}\n(the defaults)" if _is_default(option, rows) else f"{option}\n{_overrides(option, rows)}",
                     fontsize=8)
        ax.set_aspect("equal")
        ax.legend(fontsize=7, loc="lower right")
    for row in axes:
        row[0].set_ylabel("IoU to the original, completed")
    fig.tight_layout()
    path = Path(out_dir) / "completion_truth.png"
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)
    return [path]


COMPLETION_TRUTH = Table(
    name="completion_truth",
    frame=completion_truth_frame,
    markdown=completion_truth_markdown,
    packages=COMPLETION_PACKAGES,
    detail=QUERY_JOB_DETAIL,
    csv_drop=("seconds_match", "seconds_completion", "seconds_analysis", "seconds_total", "seconds_wall"),
    description="completions judged against the withheld original: IoU and S_com to it before and after",
    figures=completion_truth_figures,
)
"""From a multirun of ``experiments/completion_truth.py experiment=completion_truth``."""


def _evidence_words(value):
    """A row's evidence as the csv holds it: the sources, comma separated (the pipeline records a
    summary with its ``sources``; an older row, the list asked for)."""
    if isinstance(value, dict):
        value = value.get("sources") or []
    if isinstance(value, list):
        return ",".join(map(str, value))
    return "" if value is None else value
