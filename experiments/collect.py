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


# ---- Table 2, two chains side by side (port to evaluation/tables/alignment.py): a job's ``chain`` is its
# registration preset, ``paper`` (the paper's literal chain) or ours (any other; jobs without one are ours)
CHAINS = ("paper", "ours")
CHAIN_TITLES = {"paper": "paper's chain", "ours": "our chain"}


def _chain(value: Any) -> str:
    return "paper" if value == "paper" else "ours"


def table2(df: pd.DataFrame) -> pd.DataFrame:
    """Objects x methods x chains: the success rate and the paper's, in percent (long form)."""
    rows = []
    for _, r in df.iterrows():
        rows.append(
            {
                "object": r["category"],
                "method": r["method"],
                "chain": _chain(r.get("chain")),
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
    out["_c"] = out["chain"].map(CHAINS.index)
    return out.sort_values(["_o", "_m", "_c", "object", "method"]).drop(columns=["_o", "_m", "_c"]).reset_index(drop=True)


def table2_markdown(t: pd.DataFrame, *, command: str | None = None, sweep_dir: str | None = None) -> str:
    methods = [m for m in METHODS if m in set(t["method"])] + sorted(set(t["method"]) - set(METHODS))
    objects = [o for o in OBJECTS if o in set(t["object"])] + sorted(set(t["object"]) - set(OBJECTS))
    chains = [c for c in CHAINS if c in set(t["chain"])]
    n = sorted(set(t["trials"]))
    cells = {(r.object, r.method, r.chain): r for r in t.itertuples(index=False)}
    order = " / ".join(CHAIN_TITLES[c] for c in chains)

    def success(o: str, m: str) -> str:
        got = [cells.get((o, m, c)) for c in chains]
        if all(r is None for r in got):
            return "-"
        parts = ["-" if r is None else f"{r.success_pct:.0f} %" for r in got]
        paper = next(r.paper_pct for r in got if r is not None)
        return " / ".join(parts) + ("" if paper is None or pd.isna(paper) else f" / **{paper:.0f} %**")

    def iou_time(o: str, m: str) -> str:
        got = [cells.get((o, m, c)) for c in chains]
        return " / ".join("-" if r is None else f"{r.mean_iou:.2f} ({r.seconds:.1f} s)" for r in got)

    head = ["| Object | " + " | ".join(METHOD_TITLES.get(m, m) for m in methods) + " |", "|---|" + "---|" * len(methods)]
    lines = [
        "# Table 2: effect of the point-cloud steps on alignment",
        "",
        f"Success rate over {', '.join(map(str, n))} trials per cell: {order} / **the paper's figure**.",
        "A trial succeeds when the IoU between the aligned reference and the ground-truth-posed reference",
        "is >= 0.6 (see docs/inference.md). Scaling is included in methods 2-4; the paper's cross is 0 %.",
        "The paper's chain (`registration=paper`): one Open3D RANSAC pose, Open3D's 3-D point-to-point ICP",
        "from it, no scale search. Ours (`registration=ransac_icp`): the RANSAC poses projected upright and",
        "turned four ways, the inlier-share selection, the scale search.",
        "",
        *head,
    ]
    for o in objects:
        lines.append(f"| {o.capitalize()} | " + " | ".join(success(o, m) for m in methods) + " |")
    lines += ["", f"Mean IoU (aligned vs ground truth) and job wall time, {order}:", "", *head]
    for o in objects:
        lines.append(f"| {o.capitalize()} | " + " | ".join(iou_time(o, m) for m in methods) + " |")
    lines.append("")
    lines += _provenance(command, sweep_dir, " (per-trial details in each job's `metrics.json`)")
    return "\n".join(lines)


PACKAGES = ("assemblycomplete-geometry", "assemblycomplete-inference", "open3d", "numpy", "scipy")
"""The distributions whose versions a generated table records."""


def _revision() -> str:
    import subprocess

    try:
        rev = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=Path(__file__).resolve().parent,
                             capture_output=True, text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=Path(__file__).resolve().parent, capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return rev + (" (with uncommitted changes)" if dirty.strip() else "")


def _versions(names=PACKAGES) -> str:
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for n in names:
        try:
            out.append(f"{n} {version(n)}")
        except PackageNotFoundError:
            out.append(f"{n} (not installed)")
    return ", ".join(out)


def _provenance(command: str | None, sweep_dir: str | os.PathLike | None, detail: str) -> list[str]:
    """The closing lines of a generated table: the command that produced it, its sweep, the git
    revision and the versions of the packages that shaped it."""
    lines: list[str] = []
    if command:
        lines += ["Produced by:", "", "```", command, "```", ""]
    if sweep_dir:
        lines += [f"Multirun directory: `{sweep_dir}`{detail}.", ""]
    jobs = sorted(_job_revisions(sweep_dir)) if sweep_dir else []
    ran = f" (the jobs ran {', '.join(f'`{r}`' for r in jobs)})" if jobs and jobs != [_revision()] else ""
    lines += [f"Git revision: `{_revision()}`{ran}; Python {sys.version.split()[0]}; {_versions()}.", ""]
    return lines


def _job_revisions(sweep_dir: str | os.PathLike) -> set[str]:
    """The revisions the jobs of a sweep recorded in their metrics.json (``revision``)."""
    out = set()
    for path in Path(sweep_dir).glob("*/metrics.json"):
        rev = json.loads(path.read_text(encoding="utf-8")).get("revision")
        if rev:
            out.add(str(rev))
    return out


# ---- the matching benchmark table (port to evaluation/tables/matching.py): the per-query rows of
# experiments/matching_benchmark.py, one set per (ranking, shortlist) the jobs ran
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
VARIANT_TITLES = {"family_out": "family out (library variants, whole family left out)",
                  "cuts": "label-free cuts of library objects (family left out)",
                  "foreign": "foreign models, cut the label-free ways"}
TARGETS = {"family_out": 85.0, "foreign": 75.0}
"""Top-1 targets in percent."""


def _pct(x: pd.Series) -> str:
    return f"{100.0 * x.astype(bool).mean():.1f} % ({int(x.astype(bool).sum())})" if len(x) else "-"


def matching_markdown(q: pd.DataFrame, *, command: str | None = None, sweep_dir: str | None = None) -> str:
    """The matching benchmark: top-1 / top-3 per variant and run (ranking, shortlist), the cut
    kinds, the categories, the coarse pass, and every miss."""
    q = q.copy()
    if "variant" not in q.columns:
        q["variant"] = "family_out"
    q["shortlist"] = q["shortlist"].fillna(0).astype(int) if "shortlist" in q.columns else 0
    q["ranked_by"] = q["ranked_by"].fillna("s_com") if "ranked_by" in q.columns else "s_com"
    if "top3" not in q.columns:
        q["top3"] = q["correct"]
    q["run"] = [f"{_LABEL.get(r, r)}, " + (f"shortlist {k}" if k else "full search")
                for r, k in zip(q["ranked_by"], q["shortlist"])]
    q = q.drop_duplicates(subset=["run", "variant", "query"], keep="last")
    order = sorted(set(q["run"]), key=lambda r: (not r.startswith("partial"), "full" in r, r))
    variants = [v for v in VARIANT_TITLES if v in set(q["variant"])] + sorted(set(q["variant"]) - set(VARIANT_TITLES))
    lines = ["# Library matching: is the unfinished model's category named?", "",
             "Top-1: the best-ranked library object has the query's category; top-3: one of the three",
             "best-ranked objects has it. Queries and protocol: `experiments/matching_benchmark.py`,",
             "docs/inference.md (\"Matching benchmark\").", ""]
    lines += ["| Variant | Queries | " + " | ".join(f"{r}: top-1 | top-3" for r in order) + " |",
              "|---|---|" + "---|---|" * len(order)]
    for v in variants:
        cells = []
        for r in order:
            g = q[(q["run"] == r) & (q["variant"] == v)]
            cells.append(f"**{_pct(g['correct'])}** | {_pct(g['top3'])}")
        count = max(int(((q["run"] == r) & (q["variant"] == v)).sum()) for r in order)
        lines.append(f"| {VARIANT_TITLES.get(v, v)} | {count} | " + " | ".join(cells) + " |")
    lines += [""]
    for v, target in TARGETS.items():
        for r in order:
            g = q[(q["run"] == r) & (q["variant"] == v)]
            if len(g) and r.startswith("partial"):
                got = 100.0 * g["correct"].astype(bool).mean()
                verdict = "met" if got >= target else f"missed by {target - got:.1f} points"
                lines.append(f"- {v}, {r}: top-1 {got:.1f} % against the target {target:.0f} %: {verdict}.")
    lines += ["", "By cut kind (label-free cuts and foreign models), top-1:", "",
              "| Cut | " + " | ".join(f"{v}: " + " / ".join(_LABEL.get(x, x) for x in ("partial", "s_com")) for v in
                                    [v for v in ("cuts", "foreign") if v in variants]) + " |",
              "|---|" + "---|" * len([v for v in ("cuts", "foreign") if v in variants])]
    q["cut"] = q["how"].fillna("").str.split().str[0] if "how" in q.columns else ""
    for kind in ("top", "side", "oblique", "chunk"):
        cells = []
        for v in (v for v in ("cuts", "foreign") if v in variants):
            parts = []
            for r in order[:2]:
                g = q[(q["run"] == r) & (q["variant"] == v) & (q["cut"] == kind)]
                parts.append(_pct(g["correct"]))
            cells.append(" / ".join(parts))
        lines.append(f"| {kind} | " + " | ".join(cells) + " |")
    first = order[0]
    lines += ["", f"By category, top-1 ({first}):", "",
              "| Category | " + " | ".join(variants) + " |", "|---|" + "---|" * len(variants)]
    for cat in sorted(set(q["category"])):
        cells = []
        for v in variants:
            g = q[(q["run"] == first) & (q["variant"] == v) & (q["category"] == cat)]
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
    for _, r in miss.sort_values(["variant", "query"]).iterrows():
        rank = "-" if pd.isna(r.get("rank_of_category")) else int(r["rank_of_category"])
        lines.append(f"| {r['variant']} | {r['query']} | {r.get('how', '')} | {r['best']} ({r['best_category']}) | "
                     f"{r['score']:.3f} | {rank} |")
    lines.append("")
    lines += _provenance(command, sweep_dir, "")
    return "\n".join(lines)


def write_table(sweep_dir: str | os.PathLike, out: str | os.PathLike, *, name: str = "table2", command: str | None = None) -> pd.DataFrame:
    out = Path(out)
    if name == "table2":
        t = table2(collect(sweep_dir))
        atomic_write_text(out.with_suffix(".csv"), t.to_csv(index=False))
        atomic_write_text(out.with_suffix(".md"), table2_markdown(t, command=command, sweep_dir=str(sweep_dir)))
        return t
    if name == "matching":
        q = collect_queries(sweep_dir)
        atomic_write_text(out.with_suffix(".md"), matching_markdown(q, command=command, sweep_dir=str(sweep_dir)))
        return q
    raise ValueError(f"unknown table {name!r} (known: table2, matching)")


def render(name: str, t: pd.DataFrame, command: str | None) -> str:
    return table2_markdown(t, command=command) if name == "table2" else matching_markdown(t, command=command)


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
        print(render(self.name, t, self.command))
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
