"""Turn a Hydra multirun directory into a results table.

    .venv/bin/python experiments/collect.py multirun/table2/<stamp> [--table table2|matching] [--out results/tables/table2]

Every job directory of the sweep holds a ``metrics.json`` (written by ``experiments/align.py``);
:func:`collect` gathers them into a pandas DataFrame, :func:`table2` pivots it into the paper's
Table 2 layout (objects x methods, success rate in percent, the paper's numbers beside ours)
and writes ``<out>.md`` and ``<out>.csv`` atomically; ``--table matching`` gathers the
per-query rows of ``experiments/match_accuracy.py`` jobs into ``<out>.md``. :class:`CollectCallback` does the same at
the end of a multirun (``hydra.callbacks`` in ``conf/experiment/table2.yaml``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

import pandas as pd
from assemblycomplete.geometry.atomic import atomic_write_text
from assemblycomplete.geometry.provenance import markdown_lines
from hydra.experimental.callback import Callback

METHODS = ("no_scale", "ransac", "icp", "ransac_icp")
METHOD_TITLES = {"no_scale": "No Scale", "ransac": "RANSAC Only", "icp": "ICP Only", "ransac_icp": "RANSAC&ICP"}
OBJECTS = ("chair", "house", "bench", "plane")
PAPER_TABLE2 = {  # percent; the paper's cross (no alignment achieved) is 0
    "chair": {"no_scale": 0, "ransac": 45, "icp": 0, "ransac_icp": 100},
    "house": {"no_scale": 0, "ransac": 100, "icp": 0, "ransac_icp": 100},
    "bench": {"no_scale": 0, "ransac": 55, "icp": 0, "ransac_icp": 100},
    "plane": {"no_scale": 0, "ransac": 40, "icp": 0, "ransac_icp": 100},
}


def collect(sweep_dir: str | os.PathLike) -> pd.DataFrame:
    """One row per job: the scalar entries of its ``metrics.json`` plus ``job`` (its folder)."""
    root = Path(sweep_dir)
    rows: list[dict[str, Any]] = []
    for path in sorted(root.glob("*/metrics.json"), key=lambda p: (len(p.parent.name), p.parent.name)):
        data = json.loads(path.read_text(encoding="utf-8"))
        row = {k: v for k, v in data.items() if not isinstance(v, (dict, list))}
        row["job"] = path.parent.name
        rows.append(row)
    if not rows:
        raise FileNotFoundError(f"{root}: no */metrics.json in this multirun directory")
    return pd.DataFrame(rows)


def table2(df: pd.DataFrame) -> pd.DataFrame:
    """Objects x methods: our success rate and the paper's, in percent (long form)."""
    rows = []
    for _, r in df.iterrows():
        rows.append(
            {
                "object": r["category"],
                "method": r["method"],
                "trials": int(r["trials"]),
                "success_pct": round(100.0 * float(r["success_rate"]), 1),
                "paper_pct": PAPER_TABLE2.get(r["category"], {}).get(r["method"]),
                "mean_iou": round(float(r["mean_iou"]), 3),
                "seconds": round(float(r["seconds"]), 2),
            }
        )
    out = pd.DataFrame(rows)
    order_o = {o: i for i, o in enumerate(OBJECTS)}
    order_m = {m: i for i, m in enumerate(METHODS)}
    out["_o"] = out["object"].map(lambda o: order_o.get(o, len(order_o)))
    out["_m"] = out["method"].map(lambda m: order_m.get(m, len(order_m)))
    return out.sort_values(["_o", "_m", "object", "method"]).drop(columns=["_o", "_m"]).reset_index(drop=True)


def table2_markdown(t: pd.DataFrame, *, command: str | None = None, sweep_dir: str | None = None) -> str:
    methods = [m for m in METHODS if m in set(t["method"])] + sorted(set(t["method"]) - set(METHODS))
    objects = [o for o in OBJECTS if o in set(t["object"])] + sorted(set(t["object"]) - set(OBJECTS))
    n = sorted(set(t["trials"]))
    lines = [
        "# Table 2: effect of the point-cloud steps on alignment",
        "",
        f"Success rate over {', '.join(map(str, n))} trials per cell: ours / the paper's. A trial succeeds when the",
        "IoU between the aligned reference and the ground-truth-posed reference is >= 0.6",
        "(see docs/inference.md). Scaling is included in methods 2-4; the paper's cross is 0 %.",
        "",
        "| Object | " + " | ".join(METHOD_TITLES.get(m, m) for m in methods) + " |",
        "|---|" + "---|" * len(methods),
    ]
    for o in objects:
        cells = []
        for m in methods:
            r = t[(t["object"] == o) & (t["method"] == m)]
            if r.empty:
                cells.append("-")
                continue
            ours = f"{r['success_pct'].iloc[0]:.0f} %"
            paper = r["paper_pct"].iloc[0]
            cells.append(ours if paper is None or pd.isna(paper) else f"{ours} / {paper:.0f} %")
        lines.append(f"| {o.capitalize()} | " + " | ".join(cells) + " |")
    lines += ["", "Mean IoU (aligned vs ground truth) and job wall time:", ""]
    lines += ["| Object | " + " | ".join(METHOD_TITLES.get(m, m) for m in methods) + " |", "|---|" + "---|" * len(methods)]
    for o in objects:
        cells = []
        for m in methods:
            r = t[(t["object"] == o) & (t["method"] == m)]
            cells.append("-" if r.empty else f"{r['mean_iou'].iloc[0]:.2f} ({r['seconds'].iloc[0]:.1f} s)")
        lines.append(f"| {o.capitalize()} | " + " | ".join(cells) + " |")
    lines.append("")
    lines += _provenance(command, sweep_dir, " (every trial in `table2_trials.csv` beside this table)")
    return "\n".join(lines)


def _provenance(command: str | None, sweep_dir: str | os.PathLike | None, detail: str) -> list[str]:
    """The closing lines of a generated table: the command that produced it, its sweep, and the
    revision and package versions the jobs ran with (``metrics.json`` ``provenance``; this
    process's own where the jobs did not record one)."""
    lines: list[str] = []
    if command:
        lines += ["Produced by:", "", "```", command, "```", ""]
    if sweep_dir:
        lines += [f"Multirun directory: `{sweep_dir}`{detail}.", ""]
    provs = job_provenance(sweep_dir) if sweep_dir else []
    if len({json.dumps(p, sort_keys=True) for p in provs}) > 1:
        lines += ["Warning: the jobs ran with different revisions or package versions.", ""]
    lines += markdown_lines(provs[0] if provs else None)
    return lines


def job_provenance(sweep_dir: str | os.PathLike) -> list[dict]:
    """The ``provenance`` entries of the jobs' ``metrics.json`` files."""
    out = []
    for path in sorted(Path(sweep_dir).glob("*/metrics.json")):
        prov = json.loads(path.read_text(encoding="utf-8")).get("provenance")
        if prov:
            out.append(prov)
    return out


def collect_queries(sweep_dir: str | os.PathLike) -> pd.DataFrame:
    """The per-query rows of every matching job (``per_query`` in its metrics.json)."""
    rows = []
    for path in sorted(Path(sweep_dir).glob("*/metrics.json")):
        rows.extend(json.loads(path.read_text(encoding="utf-8")).get("per_query", []))
    if not rows:
        raise FileNotFoundError(f"{sweep_dir}: no per-query matching rows in */metrics.json")
    return pd.DataFrame(rows).sort_values("query", kind="stable").reset_index(drop=True)


_CRITERIA = {
    "partial": "partial S_com (default, beyond the paper)",
    "s_com": "the paper's S_com",
}
_LABEL = {"partial": "partial S_com", "s_com": "S_com"}


def matching_markdown(q: pd.DataFrame, *, command: str | None = None, sweep_dir: str | None = None) -> str:
    """The leave-one-out table, one accuracy per ranking criterion the jobs ran (``ranked_by``;
    rows without it ranked by the paper's S_com)."""
    q = q.copy()
    q["ranked_by"] = q["ranked_by"].fillna("s_com") if "ranked_by" in q.columns else "s_com"
    if "score" not in q.columns:
        q["score"] = q["s_com"]
    q["score"] = q["score"].fillna(q["s_com"])
    crits = [c for c in _CRITERIA if (q["ranked_by"] == c).any()]
    if not crits:
        raise ValueError(f"no matching rows ranked by a known criterion ({', '.join(_CRITERIA)})")
    # one row per (ranking, query): a query collected twice (a rerun shard) counts once, the last read
    q = q.drop_duplicates(subset=["ranked_by", "query"], keep="last")
    by = {c: q[q["ranked_by"] == c].set_index("query") for c in crits}
    n = max(len(d) for d in by.values())
    lines = ["# Library matching accuracy (leave-one-out)", "",
             f"Top-1 category accuracy over {n} incomplete variants (target >= 90 %):", ""]
    for c in crits:
        ok = by[c]["correct"].astype(bool)
        lines.append(f"- ranked by {_CRITERIA[c]}: **{100.0 * ok.mean():.1f} %** ({int(ok.sum())} of {len(ok)})")
    lines += [
        "",
        "Each variant is matched against every complete library object except its own complete",
        "original; a query counts as correct when the best reference has its category. The paper's",
        "S_com compares the incomplete structure with the whole aligned reference; the partial S_com",
        "with the reference's closest partial build (whole features left out by greedy backward",
        "elimination; the scale search maximises the same score). See docs/inference.md, \"Ranking\".",
        "",
    ]
    lines += ["| Category | Queries | " + " | ".join(f"Correct ({_LABEL[c]})" for c in crits) + " |",
              "|---|---|" + "---|" * len(crits)]
    for cat in sorted(q["category"].unique()):
        cells = []
        for c in crits:
            g = by[c][by[c]["category"] == cat]["correct"].astype(bool)
            cells.append(f"{int(g.sum())} ({100.0 * g.mean():.0f} %)" if len(g) else "-")
        count = max(int((by[c]["category"] == cat).sum()) for c in crits)
        lines.append(f"| {cat} | {count} | {' | '.join(cells)} |")
    lines += ["", "Every query (best reference, its score, and the rank of the query's own category):", "",
              "| Query | Left out | " + " | ".join(f"Best by {_LABEL[c]} | Score | Rank" for c in crits) + " |",
              "|---|---|" + "---|---|---|" * len(crits)]
    for name in sorted(set().union(*(set(d.index) for d in by.values()))):
        cells, original = [], "-"
        for c in crits:
            if name not in by[c].index:
                cells.append("- | - | -")
                continue
            r = by[c].loc[name]
            original = r["original"]
            mark = "" if bool(r["correct"]) else " **(wrong)**"
            rank = "-" if pd.isna(r["rank_of_category"]) else int(r["rank_of_category"])
            cells.append(f"{r['best']} ({r['best_category']}){mark} | {r['score']:.3f} | {rank}")
        lines.append(f"| {name} | {original} | {' | '.join(cells)} |")
    lines.append("")
    lines += _provenance(command, sweep_dir, "")
    return "\n".join(lines)


def write_table(sweep_dir: str | os.PathLike, out: str | os.PathLike, *, name: str = "table2", command: str | None = None) -> pd.DataFrame:
    out = Path(out)
    if name == "table2":
        t = table2(collect(sweep_dir))
        # the CSV holds what a re-run reproduces exactly; wall times are in the markdown only
        atomic_write_text(out.with_suffix(".csv"), t.drop(columns=["seconds"]).to_csv(index=False))
        atomic_write_text(out.with_suffix(".md"), table2_markdown(t, command=command, sweep_dir=str(sweep_dir)))
        return t
    if name == "matching":
        q = collect_queries(sweep_dir)
        atomic_write_text(out.with_suffix(".md"), matching_markdown(q, command=command, sweep_dir=str(sweep_dir)))
        return q
    raise ValueError(f"unknown table {name!r} (known: table2, matching)")


def render(name: str, t: pd.DataFrame, command: str | None, sweep_dir: str | None = None) -> str:
    if name == "table2":
        return table2_markdown(t, command=command, sweep_dir=sweep_dir)
    return matching_markdown(t, command=command, sweep_dir=sweep_dir)


class CollectCallback(Callback):
    """Hydra callback: write the table when the multirun ends."""

    def __init__(self, name: str = "table2", out: str | None = "results/tables/table2", command: str | None = None) -> None:
        self.name, self.out, self.command = name, out, command
        self.sweep_dir: str | None = None

    def on_multirun_start(self, config, **kwargs: Any) -> None:
        self.sweep_dir = str(config.hydra.sweep.dir)

    def on_multirun_end(self, config, **kwargs: Any) -> None:
        sweep_dir = self.sweep_dir or str(config.hydra.sweep.dir)
        out = self.out or str(Path(sweep_dir) / self.name)  # null: inside the sweep directory
        t = write_table(sweep_dir, out, name=self.name, command=self.command)
        print(render(self.name, t, self.command, sweep_dir))
        print(f"wrote {out}.md" + (f" and {out}.csv" if self.name == "table2" else ""))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("sweep_dir", help="a Hydra multirun directory (holding <job>/metrics.json)")
    p.add_argument("--table", default="table2", choices=["table2", "matching"])
    p.add_argument("--out", default="results/tables/table2", help="output path without extension")
    p.add_argument("--command", default=None, help="the command to record in the table")
    args = p.parse_args(argv)
    try:
        t = write_table(args.sweep_dir, args.out, name=args.table, command=args.command)
    except FileNotFoundError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(t.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
