"""Paper Table 2: effect of the point-cloud steps on alignment (objects x methods).

Each job of the multirun (``experiments/align.py``) runs the trials of one object with one
method and one registration chain and records ``category``, ``method``, ``chain`` (the
registration preset: ``paper``, the paper's literal chain, or ours: any other value, and jobs
without one), ``trials``, ``success_rate``, ``mean_iou`` and ``seconds``; the table shows the
success rate of both chains beside the paper's, and the mean IoU and wall time of each cell.
"""

from __future__ import annotations

import pandas as pd

from .builder import Table, collect_jobs, grid_markdown, ours_and_paper

__all__ = ["CHAINS", "CHAIN_TITLES", "METHODS", "METHOD_TITLES", "OBJECTS", "PAPER_TABLE2", "TABLE2", "table2_frame", "table2_markdown"]

METHODS = ("no_scale", "ransac", "icp", "ransac_icp")
METHOD_TITLES = {"no_scale": "No Scale", "ransac": "RANSAC Only", "icp": "ICP Only", "ransac_icp": "RANSAC&ICP"}
OBJECTS = ("chair", "house", "bench", "plane")
PAPER_TABLE2 = {  # percent; the paper's cross (no alignment achieved) is 0
    "chair": {"no_scale": 0, "ransac": 45, "icp": 0, "ransac_icp": 100},
    "house": {"no_scale": 0, "ransac": 100, "icp": 0, "ransac_icp": 100},
    "bench": {"no_scale": 0, "ransac": 55, "icp": 0, "ransac_icp": 100},
    "plane": {"no_scale": 0, "ransac": 40, "icp": 0, "ransac_icp": 100},
}

CHAINS = ("paper", "ours")
"""The registration chains, in the order a cell shows them."""
CHAIN_TITLES = {"paper": "the paper's chain", "ours": "our chain"}


def _chain(value: object) -> str:
    return "paper" if value == "paper" else "ours"


def _ordered(values: set[str], known: tuple[str, ...]) -> list[str]:
    """``known`` first in its order, then the others sorted."""
    return [v for v in known if v in values] + sorted(values - set(known))


def table2_frame(jobs: pd.DataFrame) -> pd.DataFrame:
    """Objects x methods (long form): our success rate and the paper's in percent, mean IoU, seconds."""
    rows = []
    for _, r in jobs.iterrows():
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
    return (out.sort_values(["_o", "_m", "_c", "object", "method"]).drop(columns=["_o", "_m", "_c"])
            .reset_index(drop=True))


def table2_markdown(t: pd.DataFrame) -> list[str]:
    """The two grids of Table 2: success (each chain's, then the paper's figure), then mean IoU
    and wall time of each chain."""
    if "chain" not in t.columns:
        t = t.assign(chain="ours")
    methods = _ordered(set(t["method"]), METHODS)
    objects = _ordered(set(t["object"]), OBJECTS)
    chains = [c for c in CHAINS if c in set(t["chain"])]
    cells = {(r.object, r.method, r.chain): r for r in t.itertuples(index=False)}
    n = sorted(set(t["trials"]))
    order = " / ".join(CHAIN_TITLES[c] for c in chains)

    def success(o: str, m: str) -> str:
        got = [cells.get((o, m, c)) for c in chains]
        if all(r is None for r in got):
            return "-"
        ours = " / ".join("-" if r is None else f"{r.success_pct:.0f} %" for r in got)
        paper = next(r.paper_pct for r in got if r is not None)
        return ours_and_paper(ours, paper, fmt="**{:.0f}", unit=" %**")

    def iou_time(o: str, m: str) -> str:
        got = [cells.get((o, m, c)) for c in chains]
        if all(r is None for r in got):
            return "-"
        return " / ".join("-" if r is None else f"{r.mean_iou:.2f} ({r.seconds:.1f} s)" for r in got)

    def grid(cell):
        return grid_markdown("Object", objects, methods, cell, row_title=str.capitalize,
                             column_title=lambda m: METHOD_TITLES.get(m, m))

    lines = [
        "# Table 2: effect of the point-cloud steps on alignment",
        "",
        f"Success rate over {', '.join(map(str, n))} trials per cell: {order} / **the paper's figure**.",
        "A trial succeeds when the IoU between the aligned reference and the ground-truth-posed reference",
        "is >= 0.6 (see docs/inference.md). Scaling is included in methods 2-4; the paper's cross is 0 %.",
    ]
    if "paper" in chains:
        lines += [
            "The paper's chain (`registration=paper`): PCA scale, one Open3D FPFH + RANSAC pose, Open3D's",
            "3-D point-to-point ICP from it, no scale search. Ours (`registration=ransac_icp`): the RANSAC",
            "poses projected upright and turned four ways, the inlier-share selection, the scale search.",
        ]
    lines += [
        "",
        *grid(success),
        "",
        f"Mean IoU (aligned vs ground truth) and job wall time, {order}:",
        "",
        *grid(iou_time),
        "",
    ]
    return lines


TABLE2 = Table(
    name="table2",
    frame=lambda sweep: table2_frame(collect_jobs(sweep)),
    markdown=table2_markdown,
    packages=("assemblycomplete-geometry", "assemblycomplete-inference", "open3d", "numpy", "scipy"),
    detail=" (every trial in `table2_trials.csv` beside this table)",
    csv_drop=("seconds",),
    description="paper Table 2: success rate of the point-cloud steps (objects x methods x chains)",
)
"""Paper Table 2, from a multirun of ``experiments/align.py``."""
