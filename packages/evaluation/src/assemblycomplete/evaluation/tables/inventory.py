"""The agents under tight inventories (beyond the paper), from ``experiments/inventory.py
experiment=inventory``: each job's ``per_query`` rows (one per query, inventory and agent; see
``src/assemblycomplete/protocols/inventory_job.py``) averaged per inventory and agent, and each
agent's S_com to the original beside greedy's on the same queries.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .builder import Table, collect_rows
from .completion import COMPLETION_PACKAGES, rank

__all__ = ["INVENTORY_TABLE", "inventory_frame", "inventory_markdown"]

INVENTORIES = {
    "unlimited": "unlimited (1000 of each type)",
    "missing_part": "the exact bricks of the missing part",
    "greedy_70": "70 % of what greedy used",
    "one_type_missing": "greedy's bricks, its most used type missing",
}
AGENT_ORDER = ("greedy", "search", "ppo", "random")
COLUMNS = ("query", "query_set", "inventory", "agent_name", "truth_s_com", "truth_iou", "bricks_added", "bricks_left",
           "error")


def inventory_frame(sweep_dir: Path) -> pd.DataFrame:
    """One row per (inventory, agent): queries, mean S_com and IoU to the original, bricks added
    and left, and the mean difference of S_com to greedy's on the same queries and inventory."""
    rows = collect_rows(sweep_dir, "per_query")
    missing = [c for c in COLUMNS if c not in rows.columns]
    if missing:
        raise ValueError(f"{sweep_dir}: the jobs' per_query rows lack {', '.join(missing)} "
                         "(not a multirun of experiments/inventory.py?)")
    ok = rows[rows["error"].isna() & rows["inventory"].notna()].copy()
    for k in ("truth_s_com", "truth_iou", "final_s_com", "bricks_added", "bricks_left"):
        ok[k] = pd.to_numeric(ok[k], errors="coerce")
    greedy = ok[ok["agent_name"] == "greedy"].set_index(["query_set", "query", "inventory"])["truth_s_com"]
    out = []
    for (inv, agent), g in ok.groupby(["inventory", "agent_name"], sort=False):
        keys = list(zip(g["query_set"], g["query"], g["inventory"]))
        base = greedy.reindex(keys).to_numpy()
        diff = g["truth_s_com"].to_numpy() - base
        out.append({
            "inventory": inv, "agent": agent, "queries": len(g),
            "truth_s_com_mean": float(g["truth_s_com"].mean()), "truth_iou_mean": float(g["truth_iou"].mean()),
            "target_s_com_mean": float(g["final_s_com"].mean()) if "final_s_com" in g else None,
            "bricks_added_mean": float(g["bricks_added"].mean()),
            "bricks_left_mean": None if g["bricks_left"].isna().all() else float(g["bricks_left"].mean()),
            "vs_greedy_s_com_mean": float(pd.Series(diff).mean()),
            "beats_greedy": int((diff > 1e-9).sum()), "behind_greedy": int((diff < -1e-9).sum()),
            "timed_out": int(g["timed_out"].fillna(False).astype(bool).sum()) if "timed_out" in g else 0,
        })
    t = pd.DataFrame(out)
    t["_i"] = rank(t["inventory"], list(INVENTORIES))
    t["_a"] = rank(t["agent"], AGENT_ORDER)
    errors = int(rows["error"].notna().sum())
    t.attrs["errors"] = errors
    return t.sort_values(["_i", "_a", "agent"]).drop(columns=["_i", "_a"]).reset_index(drop=True)


def _pct(v) -> str:
    return "-" if v is None or pd.isna(v) else f"{100 * v:.1f} %"


def _signed(v) -> str:
    return "-" if v is None or pd.isna(v) else f"{100 * v:+.2f}"


def inventory_markdown(t: pd.DataFrame) -> list[str]:
    lines = [
        "# Agents under tight inventories",
        "",
        "The matching benchmark's foreign and label-free (cut) queries, each completed by the default",
        "pipeline (lazy stability mode, the best match with the query's family left out) by every agent",
        "under four inventories; judged against the withheld original. `vs greedy`: the mean difference",
        "of S_com to the original from greedy's on the same queries and inventory, in points; `wins /",
        "losses`: queries where the agent's S_com is above / below greedy's. Bricks left: of the",
        "inventory, after the completion; S_com to the target: to what the agents built towards (the fitted",
        "target, which the search agent plans for); timed out: completions stopped at the time limit (what was built by",
        "then counts).",
        "",
        "| Inventory | Agent | Queries | S_com to the original | IoU to the original | S_com to the target "
        "| Bricks added | Bricks left | vs greedy (points) | wins / losses | timed out |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in t.iterrows():
        left = "-" if r["bricks_left_mean"] is None or pd.isna(r["bricks_left_mean"]) else f"{r['bricks_left_mean']:.1f}"
        lines.append(f"| {INVENTORIES.get(r['inventory'], r['inventory'])} | {r['agent']} | {r['queries']} "
                     f"| {_pct(r['truth_s_com_mean'])} | {_pct(r['truth_iou_mean'])} | {_pct(r['target_s_com_mean'])} "
                     f"| {r['bricks_added_mean']:.1f} "
                     f"| {left} | {_signed(r['vs_greedy_s_com_mean'])} | {r['beats_greedy']} / {r['behind_greedy']} "
                     f"| {r['timed_out']} |")
    tight = t[(t["inventory"] != "unlimited") & (t["agent"] != "greedy")]
    if not tight.empty:
        lines += ["", "Mean over the three tight inventories (points of S_com to the original against greedy):", ""]
        for agent, g in tight.groupby("agent", sort=False):
            lines.append(f"- {agent}: {_signed((g['vs_greedy_s_com_mean'] * g['queries']).sum() / g['queries'].sum())}")
    if t.attrs.get("errors"):
        lines += ["", f"{t.attrs['errors']} queries could not be completed (their rows name the error)."]
    return [*lines, ""]


INVENTORY_TABLE = Table(
    name="inventory",
    frame=inventory_frame,
    markdown=inventory_markdown,
    packages=COMPLETION_PACKAGES,
    detail="; per-row details in each job's metrics.json (per_query)",
    description="agents (greedy, search, random) under tight inventories, against the withheld original",
)
"""The agents-under-inventory table, from a multirun of ``experiments/inventory.py experiment=inventory``."""
