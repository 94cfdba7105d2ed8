"""The completion_truth table: built from run records, its shares and targets right on a
hand-made set of rows, its figure drawn."""

from __future__ import annotations

import json

import pytest
from assemblycomplete.evaluation.runs import Run, RunStore, select_runs
from assemblycomplete.evaluation.tables import get_table, write_table
from assemblycomplete.evaluation.tables.completion_truth import completion_truth_frame, summary


def _row(query, query_set, option, before, after, *, s_before=0.5, s_after=0.6, stable=True, input_stable=True,
         error=None, category="chair", how="top 30%", correct=True):
    overrides = {"default": "", "fitted": "complete.target_source=fitted"}[option]
    row = {"query": query, "query_set": query_set, "category": category, "how": how, "option": option,
           "option_overrides": overrides, "default": option == "default", "reference": "chair_1",
           "reference_category": category if correct else "stool", "correct": correct, "target_source": "library",
           "evidence": [], "truth_initial_iou": before, "truth_iou": after, "truth_initial_s_com": s_before,
           "truth_s_com": s_after, "bricks_given": 10, "bricks_added": 3, "input_stable": input_stable,
           "stable": stable, "timed_out": False, "error": error, "seconds_match": 2.0, "seconds_completion": 1.0,
           "seconds_total": 3.0, "seconds_wall": 3.1, "replay": "assemblycomplete complete ...",
           "collapsing": [], "stage_seconds": {"masks": 0.1}, "steps": 3}
    if error is not None:
        row.update({k: None for k in ("truth_iou", "truth_s_com", "stable", "input_stable", "reference")},
                   correct=False)
    return row


def _hand_made() -> list[dict]:
    """Ten foreign queries under the default: IoU rises on 6 (by 0.2), falls on 2 (by 0.1), stays on
    1, one refused; S_com rises on 9 - 1 = 8; one stable input's result falls over; and the same
    queries under another option, all rising."""
    rows = []
    for i in range(6):
        rows.append(_row(f"m{i}/top", "foreign", "default", 0.5, 0.7))
    rows.append(_row("m6/side", "foreign", "default", 0.5, 0.4, how="side 30%"))
    rows.append(_row("m7/side", "foreign", "default", 0.5, 0.4, how="side 30%", stable=False))
    rows.append(_row("m8/chunk", "foreign", "default", 0.5, 0.5, how="chunk 20%", s_after=0.5, correct=False))
    rows.append(_row("m9/chunk", "foreign", "default", 0.5, None, how="chunk 20%", error="too few voxels"))
    rows += [_row(r["query"], "foreign", "fitted", 0.5, 0.9, how=r["how"]) for r in rows]
    rows.append(_row("chair_missing_1", "family_out", "default", 0.8, 0.9, how="backrest"))
    return rows


def _store_with_jobs(tmp_path, rows):
    """Two jobs of a sweep recorded in a run store (half of the rows each), and a failed third."""
    sweep, store = tmp_path / "sweep", RunStore(tmp_path / "runs")
    for i, part in enumerate((rows[::2], rows[1::2], rows[:3])):
        d = sweep / str(i)
        d.mkdir(parents=True)
        (d / "metrics.json").write_text(json.dumps({"table": "completion_truth", "git_revision": "abc",
                                                    "per_query": part}))
        run = Run(store, kind="completion_truth", experiment="completion_truth",
                  sweep={"dir": str(sweep), "id": "s", "job": i, "output_dir": str(d)}).start()
        if i == 2:
            run.fail(ValueError("killed"))  # its rows are not read
        else:
            run.finish(artifacts={"metrics": d / "metrics.json"})
    return select_runs(store, sweep_dir=sweep)


def test_shares_and_means_of_a_hand_made_set(tmp_path):
    rows = completion_truth_frame(_store_with_jobs(tmp_path, _hand_made()))
    assert list(dict.fromkeys(rows["option"])) == ["default", "fitted"]  # the default first
    assert list(rows["query_set"].iloc[:11]) == ["family_out"] + ["foreign"] * 10  # query sets in their order
    d = rows[(rows["option"] == "default") & (rows["query_set"] == "foreign")]
    m = summary(d)
    assert (m["queries"], m["errors"], m["timed_out"]) == (10, 1, 0)
    assert (m["iou_rises_n"], m["iou_falls_n"]) == (6, 2) and m["iou_rises"] == 0.6 and m["iou_falls"] == 0.2
    assert m["iou_before"] == pytest.approx(0.5, abs=1e-12)
    assert m["iou_gain"] == pytest.approx((6 * 0.2 - 2 * 0.1) / 9, abs=1e-12)  # over the 9 that ran
    assert (m["s_com_rises_n"], m["s_com_falls_n"]) == (8, 0)
    assert (m["stands_n"], m["stable_inputs"], m["stable_kept_n"]) == (8, 9, 8)
    assert m["correct_n"] == 8 and m["seconds_median"] == 3.0
    assert set(d["cut"]) == {"top", "side", "chunk"} and rows.loc[rows["query_set"] == "family_out", "cut"].isna().all()
    assert d["iou_change"].iloc[0] == pytest.approx(0.2, abs=1e-12)


def test_the_table_says_which_targets_are_met(tmp_path):
    selection = _store_with_jobs(tmp_path, _hand_made())
    out = write_table(get_table("completion_truth"), selection, tmp_path / "tables" / "completion_truth",
                      command="cmd", figures_dir=tmp_path / "figures")
    md = out.markdown
    assert "The default pipeline is the option `default`" in md
    line = next(x for x in md.splitlines() if x.startswith("| **default** (the defaults) | foreign | 10 |"))
    assert "| 60.0 % | 20.0 % | 0.500 → 0.611 (+0.111) | 80.0 % | 0.0 % |" in line and "| 88.9 % of 9 |" in line
    target = next(x for x in md.splitlines() if x.startswith("| **default** (the defaults) | foreign | 60.0 %"))
    assert target == ("| **default** (the defaults) | foreign | 60.0 %: missed by 20.0 points | 20.0 %: missed by "
                      "10.0 points | +0.111: met | 80.0 %: missed by 10.0 points | 8 of 9: missed by 1 |")
    fitted = next(x for x in md.splitlines() if x.startswith("| fitted (`complete.target_source=fitted`) | foreign | 100"))
    assert fitted.endswith("| 100.0 %: met | 0.0 %: met | +0.400: met | 100.0 %: met | 10 of 10: met |")
    assert "| foreign | side | 0.0 % / 100.0 % / -0.100 (2) | 100.0 % / 0.0 % / +0.400 (2) |" in md
    assert "| default | foreign | m9/chunk | too few voxels |" in md
    assert "Runs (2; from the run store" in md  # the failed job's rows are left out
    csv = out.paths[0].read_text().splitlines()
    assert csv[0].startswith("query,query_set,category,how,cut,option,option_overrides,default,reference,")
    assert "seconds_total" not in csv[0] and "replay" not in csv[0] and "steps" in csv[0]
    assert len(csv) == 1 + 21
    png = tmp_path / "figures" / "completion_truth.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_rows_seen_twice_count_once_and_other_sweeps_are_refused(tmp_path):
    rows = _hand_made()
    d = tmp_path / "sweep" / "0"
    d.mkdir(parents=True)
    (d / "metrics.json").write_text(json.dumps({"per_query": rows + rows[:2]}))  # a shard rerun
    frame = completion_truth_frame(tmp_path / "sweep")
    assert len(frame) == len(rows)
    (d / "metrics.json").write_text(json.dumps({"per_query": [{"query": "q", "best": "x"}]}))
    with pytest.raises(ValueError, match="not a completion_truth multirun"):
        completion_truth_frame(tmp_path / "sweep")
