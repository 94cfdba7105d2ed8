"""Paper Table 2: effect of the point-cloud steps on alignment (objects x methods).

Each job of the multirun (``experiments/align.py``) runs the trials of one object with one
method and records ``category``, ``method``, ``trials``, ``success_rate``, ``mean_iou`` and
``seconds``; the table shows the success rate beside the paper's, and the mean IoU and wall
time of each cell.
"""

from __future__ import annotations

import pandas as pd

from .builder import Table, collect_jobs, grid_markdown, ours_and_paper

__all__ = ["METHODS", "METHOD_TITLES", "OBJECTS", "PAPER_TABLE2", "TABLE2", "table2_frame", "table2_markdown"]

METHODS = ("no_scale", "ransac", "icp", "ransac_icp")
METHOD_TITLES = {"no_scale": "No Scale", "ransac": "RANSAC Only", "icp": "ICP Only", "ransac_icp": "RANSAC&ICP"}
OBJECTS = ("chair", "house", "bench", "plane")
PAPER_TABLE2 = {  # percent; the paper's cross (no alignment achieved) is 0
    "chair": {"no_scale": 0, "ransac": 45, "icp": 0, "ransac_icp": 100},
    "house": {"no_scale": 0, "ransac": 100, "icp": 0, "ransac_icp": 100},
    "bench": {"no_scale": 0, "ransac": 55, "icp": 0, "ransac_icp": 100},
    "plane": {"no_scale": 0, "ransac": 40, "icp": 0, "ransac_icp": 100},
}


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


def table2_markdown(t: pd.DataFrame) -> list[str]:
    """The two grids of Table 2: success (ours / the paper's), then mean IoU and wall time."""
    methods = _ordered(set(t["method"]), METHODS)
    objects = _ordered(set(t["object"]), OBJECTS)
    cells = {(r.object, r.method): r for r in t.itertuples(index=False)}
    n = sorted(set(t["trials"]))

    def success(o: str, m: str) -> str:
        r = cells.get((o, m))
        return "-" if r is None else ours_and_paper(f"{r.success_pct:.0f} %", r.paper_pct, unit=" %")

    def iou_time(o: str, m: str) -> str:
        r = cells.get((o, m))
        return "-" if r is None else f"{r.mean_iou:.2f} ({r.seconds:.1f} s)"

    def grid(cell):
        return grid_markdown("Object", objects, methods, cell, row_title=str.capitalize,
                             column_title=lambda m: METHOD_TITLES.get(m, m))

    lines = [
        "# Table 2: effect of the point-cloud steps on alignment",
        "",
        f"Success rate over {', '.join(map(str, n))} trials per cell: ours / the paper's. A trial succeeds when the",
        "IoU between the aligned reference and the ground-truth-posed reference is >= 0.6",
        "(see docs/inference.md). Scaling is included in methods 2-4; the paper's cross is 0 %.",
        "",
        *grid(success),
        "",
        "Mean IoU (aligned vs ground truth) and job wall time:",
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
    description="paper Table 2: success rate of the point-cloud steps (objects x methods)",
)
"""Paper Table 2, from a multirun of ``experiments/align.py``."""
