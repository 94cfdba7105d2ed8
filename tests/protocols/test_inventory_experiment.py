"""The agents-under-inventory experiment: its inventories, and its table from hand-made rows."""

from __future__ import annotations

import json

import pytest
from assemblycomplete.evaluation.tables import get_table, write_table
from assemblycomplete.evaluation.tables.inventory import inventory_frame

from assemblycomplete.protocols.inventory_job import INVENTORIES, tight_inventories

NAMES = ("1x1", "1x2", "1x4", "1x6", "1x8", "2x2", "2x4", "2x6")


def _counts(**kw):
    return {n: kw.get(f"b{n}", 0) for n in NAMES}


def test_tight_inventories():
    missing = _counts(b1x2=3, b2x4=1)
    used = _counts(b1x2=2, b1x4=5, b2x4=5)  # 1x4 and 2x4 tie as the most used: catalogue order picks 1x4
    inv = tight_inventories(missing, used)
    assert tuple(inv) == INVENTORIES and inv["unlimited"] is None
    assert inv["missing_part"] == missing
    assert inv["greedy_70"] == _counts(b1x2=1, b1x4=3, b2x4=3)  # floor(0.7 n)
    assert inv["one_type_missing"] == _counts(b1x2=2, b2x4=5)


def _row(query, inventory, agent, s_com, left=2):
    return {"query": query, "query_set": "foreign", "inventory": inventory, "agent_name": agent,
            "truth_s_com": s_com, "truth_iou": s_com - 0.1, "final_s_com": s_com + 0.1, "bricks_added": 4,
            "bricks_left": None if inventory == "unlimited" else left, "error": None, "timed_out": False}


def test_table_compares_each_agent_with_greedy_on_the_same_queries(tmp_path):
    rows = [_row("a", "unlimited", "greedy", 0.80), _row("a", "unlimited", "search", 0.80),
            _row("a", "greedy_70", "greedy", 0.70), _row("a", "greedy_70", "search", 0.76),
            _row("b", "greedy_70", "greedy", 0.60), _row("b", "greedy_70", "search", 0.58, left=0),
            {"query": "c", "query_set": "cuts", "inventory": None, "agent_name": None, "error": "too few voxels",
             "truth_s_com": None, "truth_iou": None, "bricks_added": None, "bricks_left": None}]
    job = tmp_path / "0"
    job.mkdir()
    (job / "metrics.json").write_text(json.dumps({"table": "inventory", "per_query": rows}))
    t = inventory_frame(tmp_path)
    r = t[(t["inventory"] == "greedy_70") & (t["agent"] == "search")].iloc[0]
    assert r["queries"] == 2 and (r["beats_greedy"], r["behind_greedy"]) == (1, 1)
    assert r["vs_greedy_s_com_mean"] == pytest.approx((0.06 - 0.02) / 2, abs=1e-12)
    assert r["bricks_left_mean"] == pytest.approx(1.0)
    assert list(t["inventory"].drop_duplicates()) == ["unlimited", "greedy_70"]  # table order
    out = write_table(get_table("inventory"), tmp_path, tmp_path / "inventory", command="cmd")
    md = out.markdown
    assert "| 70 % of what greedy used | search | 2 | 67.0 % | 57.0 % | 77.0 % |" in md and "- search: +2.00" in md
    assert "1 queries could not be completed" in md
