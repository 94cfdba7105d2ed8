"""The repair benchmark: its queries (build-order prefixes that do not stand, the unstable cuts),
one query's row from its two completions, and the table's figures and targets on hand-made rows."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from assemblycomplete.core.errors import SettingError
from assemblycomplete.evaluation.tables import get_table
from assemblycomplete.evaluation.tables.repair import repair_frame, repair_summary
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.stability import analyze

from assemblycomplete.protocols.completion_truth import in_frame
from assemblycomplete.protocols.repair_job import ROW, check_sets, query_row
from assemblycomplete.protocols.repair_queries import build_order, prefix_query
from tests.geometry.test_stability_removal import cantilever


def _bridge(grid=(48, 48, 16)) -> Assembly:
    """Two 1x2 columns (x = 20, three high; x = 36, four high) and an arm of eight 1x4 bricks
    stepping from one to the other: it stands, but the arm without the second column does not."""
    bricks = [Brick("1x2", 20, 20, z) for z in range(3)]
    bricks += [Brick("1x4", 20 + 2 * k, 20, 3 + k % 2, ori=1) for k in range(8)]
    bricks += [Brick("1x2", 36, 20, z) for z in range(4)]
    return Assembly(grid, bricks, name="bridge")


def test_a_build_order_places_each_brick_on_the_ground_or_touching_one_placed_before():
    asm = _bridge()
    assert analyze(asm).stable
    near = {i: set() for i in range(len(asm))}
    for i, a in enumerate(asm):
        for j, b in enumerate(asm):
            if abs(a.z - b.z) == 1 and set(map(tuple, a.cells()[:, :2])) & set(map(tuple, b.cells()[:, :2])):
                near[i].add(j)
    order = build_order(asm, np.random.default_rng(3))
    assert sorted(order) == list(range(len(asm)))
    for k, i in enumerate(order):
        assert asm[i].z == 0 or near[i] & set(order[:k]), (k, i)
    assert order == build_order(asm, np.random.default_rng(3))  # seeded: the same order


def test_a_prefix_query_does_not_stand_and_keeps_its_original():
    from assemblycomplete.library import load_library

    obj = next(o for o in load_library() if o.name == "table_3")  # (24 bricks; the seed's draws found by trying)
    q = prefix_query(obj, 1, seed=0, draws=8, rule="stablelego", exclude=("table_3",))
    assert q is not None and q.query_set == "prefixes" and q.name == "table_3/prefix" and q.exclude == ("table_3",)
    assert not analyze(q.assembly).stable and q.how == "prefix 13 of 24 bricks"
    assert prefix_query(obj, 0, seed=0, draws=8, rule="stablelego", exclude=()) is None  # every draw stands
    tq = in_frame(q)
    assert {b.pose() for b in tq.assembly} <= {b.pose() for b in tq.original}
    assert len(tq.original) == len(obj.assembly)
    standing = SimpleNamespace(assembly=Assembly((16, 16, 16), [Brick("2x2", 4, 4, z) for z in range(4)]),
                               name="tower", category="toy")
    assert prefix_query(standing, 0, seed=0, draws=4, rule="stablelego", exclude=()) is None


def test_query_sets_are_checked():
    assert check_sets(["cuts", "prefixes"]) == ["cuts", "prefixes"]
    with pytest.raises(SettingError, match="repair_bench.query_sets"):
        check_sets(["cuts", "family_out"])


def _run(stable, collapsing, iou, repair=None, error=None, seconds=10.0):
    return {"error": error, "reference": "chair_1", "stable": stable, "collapsing": list(range(collapsing)),
            "truth_iou": iou, "truth_s_com": iou, "bricks_added": 3, "timed_out": False, "seconds_total": seconds,
            "input_collapsing": [0, 1], "truth_initial_iou": 0.5, "truth_initial_s_com": 0.6, "repair": repair}


def _repair(method, removed, back, reason="", seconds=1.0, supports=0):
    b = {"type": "1x2", "x": 0, "y": 0, "z": 1, "ori": 0}
    return {"method": method, "repaired": True, "removed": [b] * removed, "put_back": [b] * back, "supports": [b] * supports,
            "not_put_back": [b] * (removed - back), "minimal": True, "reason": reason, "checks": 4, "seconds": seconds,
            "bound": 3 if removed else 0}


def _query(name, query_set="cuts"):
    q = SimpleNamespace(name=name, query_set=query_set, category="chair", source="chair_1", how="side 30%")
    return SimpleNamespace(query=q, assembly=cantilever(8))


def test_a_row_counts_the_bricks_of_both_completions():
    row = query_row(_query("chair_1/side"), {"off": _run(False, 2, 0.6), "on": _run(True, 0, 0.7, _repair("removal", 2, 1))})
    assert list(row) == list(ROW)
    assert row["collapsing_input"] == 2 and row["off_collapsing"] == 2 and row["on_collapsing"] == 0
    assert row["repair_removed"] == 2 and row["repair_put_back"] == 1 and row["repair_not_put_back"] == 1
    assert row["bricks_given"] == 11 and row["truth_initial_iou"] == 0.5
    assert all(not isinstance(v, (list, dict)) for v in row.values())  # (the run record keeps them)


def _sweep(tmp_path, rows_by_job):
    for j, rows in enumerate(rows_by_job):
        (tmp_path / str(j)).mkdir()
        doc = {"table": "repair", "by_query": {r["query"]: r for r in rows}}
        (tmp_path / str(j) / "metrics.json").write_text(json.dumps(doc), encoding="utf-8")
    return tmp_path


def test_the_table_gives_the_shares_and_the_targets(tmp_path):
    """Four queries: one stood without repair, two more with it (one by taking 2 bricks off, one by
    a column of 3 bricks), one not (nothing within the bound); 20 % of 10 s is the time target."""
    r = [query_row(_query("a/side"), {"off": _run(True, 0, 0.7), "on": _run(True, 0, 0.7, _repair("additions", 0, 0), seconds=10)}),
         query_row(_query("b/top"), {"off": _run(False, 1, 0.6), "on": _run(True, 0, 0.8, _repair("removal", 2, 2, seconds=3.0))}),
         query_row(_query("c/prefix", "prefixes"), {"off": _run(False, 2, 0.6), "on": _run(True, 0, 0.55, _repair("supports", 0, 0, supports=3))}),
         query_row(_query("d/chunk", "foreign"), {"off": _run(False, 2, 0.6), "on": _run(
             False, 2, 0.6, _repair("additions", 0, 0, reason="no set of at most 2 bricks (as many as collapse) makes the rest stand", seconds=2.0))})]
    r[2]["repair_repaired"] = True
    frame = repair_frame(_sweep(tmp_path, [r[:2], r[2:]]))
    assert list(frame["query"]) == ["a/side", "b/top", "d/chunk", "c/prefix"]  # cuts, foreign, prefixes
    m = repair_summary(frame)
    assert (m["queries"], m["stands_off_n"], m["stands_on_n"], m["removal_n"]) == (4, 1, 3, 1)
    assert m["repair_removed"] == pytest.approx(0.5) and m["collapsing_input"] == pytest.approx(2.0)
    assert m["time_share"] == pytest.approx((0.1 + 0.3 + 0.1 + 0.2) / 4, abs=1e-12)
    assert m["analysed_n"] == 4 and m["off_collapsing"] == pytest.approx(1.25) and m["on_collapsing"] == pytest.approx(0.5)
    text = "\n".join(get_table("repair").markdown(frame))
    assert "| ≥ 95 % of the inputs end standing | 3 of 4 (75.0 %): missed |" in text
    assert "0.50 taken off (0.00 not put back), 2.00 collapse: met" in text and "17.5 %: met" in text
    assert "| nothing taken off: no set of at most 2 bricks (as many as collapse) makes the rest stand | 1 | 0 |" in text
    assert "| bricks taken off, completed, every one put back | 1 | 1 |" in text
    assert ("| taking bricks off | 1 | 2.00 | 0.00 | 3.00 | 2.00 | 2.00 | 0.00 | 0.600 → 0.800 (+0.200) | "
            "0.600 → 0.800 (+0.200) |") in text
    assert "| columns | 1 | 2.00 | 3.00 | 0.00 | 0.00 | 0.00 | 0.00 | 0.600 → 0.550 (-0.050) |" in text
    assert "| columns added under the collapse (nothing taken off) | 1 | 1 |" in text
    csv = frame.drop(columns=list(get_table("repair").csv_drop)).to_csv(index=False)
    assert "seconds" not in csv.splitlines()[0]


def test_a_sweep_of_other_jobs_is_refused(tmp_path):
    (tmp_path / "0").mkdir()
    (tmp_path / "0" / "metrics.json").write_text(json.dumps({"per_query": []}), encoding="utf-8")
    with pytest.raises(ValueError, match="by_query"):
        repair_frame(tmp_path)


def test_a_result_not_analysed_has_no_collapse_count(tmp_path):
    """A run stopped by the time limit before the result's analysis: its collapsing bricks are
    unknown (not 0), and the means of the results' collapses leave the query out."""
    late = _run(None, 0, 0.6)
    row = query_row(_query("e/side"), {"off": late, "on": _run(False, 3, 0.6, _repair("additions", 0, 0))})
    assert row["off_collapsing"] is None and row["on_collapsing"] == 3
    row["off_collapsing"] = 0  # (as a row written before the rule: the table's frame applies it too)
    frame = repair_frame(_sweep(tmp_path, [[row]]))
    assert frame["off_collapsing"].tolist() == [None]
    m = repair_summary(frame)
    assert m["analysed_n"] == 0 and m["off_collapsing"] is None and m["on_collapsing"] is None


def test_counts_stay_counts_where_a_result_was_not_analysed(tmp_path):
    """One run not analysed in the time limit makes its column hold a missing value: the other
    queries' collapsing counts still read as counts (3, not 3.000)."""
    late = query_row(_query("e/side"), {"off": _run(None, 0, 0.6), "on": _run(False, 3, 0.6, _repair("additions", 0, 0))})
    done = query_row(_query("f/side"), {"off": _run(False, 3, 0.6), "on": _run(True, 0, 0.7, _repair("supports", 0, 0, supports=4))})
    text = "\n".join(get_table("repair").markdown(repair_frame(_sweep(tmp_path, [[late, done]]))))
    assert "| f/side | cuts | side 30% | 11 | 2 | no (3) | yes (0) | supports | 4 / 0 / 0 |" in text
    assert "| e/side | cuts | side 30% | 11 | 2 | - (-) | no (3) | additions | 0 / 0 / 0 |" in text
