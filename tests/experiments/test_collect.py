import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "experiments"))

import collect  # noqa: E402


def _job(root, n, **m):
    d = root / str(n)
    d.mkdir(parents=True)
    (d / "metrics.json").write_text(json.dumps(m))


def test_table2_from_a_multirun_dir(tmp_path):
    for i, (cat, meth, rate) in enumerate([("plane", "icp", 0.1), ("chair", "ransac_icp", 1.0), ("chair", "icp", 0.05)]):
        _job(tmp_path, i, category=cat, method=meth, trials=20, success_rate=rate, mean_iou=0.5, seconds=3.0,
             per_trial=[{"iou": 0.5}])
    out = tmp_path / "tables" / "t2"
    t = collect.write_table(tmp_path, out, command="python experiments/align.py experiment=table2")
    assert list(t["object"]) == ["chair", "chair", "plane"]
    assert list(t["method"]) == ["icp", "ransac_icp", "icp"]
    md = out.with_suffix(".md").read_text()
    assert "| Chair | 5 % / 0 % | 100 % / 100 % |" in md
    assert "| Plane | 10 % / 0 % | - |" in md
    assert "experiment=table2" in md
    csv = out.with_suffix(".csv").read_text().splitlines()
    assert csv[0] == "object,method,trials,success_pct,paper_pct,mean_iou" and len(csv) == 4  # no wall times


def test_matching_table(tmp_path):
    rows = [
        {"query": "chair_a_incomplete", "category": "chair", "original": "chair_a", "best": "chair_b",
         "best_category": "chair", "s_com": 0.8, "correct": True, "rank_of_category": 1},
        {"query": "bed_a_incomplete", "category": "bed", "original": "bed_a", "best": "sofa_a",
         "best_category": "sofa", "s_com": 0.7, "correct": False, "rank_of_category": 2},
    ]
    _job(tmp_path, 0, per_query=rows[:1])
    _job(tmp_path, 1, per_query=rows[1:])
    collect.write_table(tmp_path, tmp_path / "m", name="matching", command="cmd")
    md = (tmp_path / "m.md").read_text()
    assert "**50.0 %**" in md and "| bed | 1 | 0 (0 %) |" in md and "**(wrong)**" in md


def test_matching_table_both_rankings(tmp_path):
    def row(query, cat, ranked_by, best, best_cat, score, rank):
        return {"query": query, "category": cat, "original": query.replace("_incomplete", ""), "ranked_by": ranked_by,
                "best": best, "best_category": best_cat, "s_com": 0.5, "score": score, "correct": best_cat == cat,
                "rank_of_category": rank}

    _job(tmp_path, 0, per_query=[row("plane_incomplete", "plane", "partial", "plane_b", "plane", 0.9, 1),
                                 row("stool_incomplete", "stool", "partial", "stool_b", "stool", 0.6, 1)])
    _job(tmp_path, 1, per_query=[row("plane_incomplete", "plane", "s_com", "boat_a", "boat", 0.8, 3),
                                 row("stool_incomplete", "stool", "s_com", "stool_c", "stool", 0.4, 1)])
    collect.write_table(tmp_path, tmp_path / "m", name="matching", command="cmd")
    md = (tmp_path / "m.md").read_text()
    assert "ranked by partial S_com (default, beyond the paper): **100.0 %** (2 of 2)" in md
    assert "ranked by the paper's S_com: **50.0 %** (1 of 2)" in md
    assert "| plane | 1 | 1 (100 %) | 0 (0 %) |" in md
    assert "| plane_incomplete | plane | plane_b (plane) | 0.900 | 1 | boat_a (boat) **(wrong)** | 0.800 | 3 |" in md
    # a shard collected twice counts once; rows with no known ranking are an error
    _job(tmp_path, 2, per_query=[row("stool_incomplete", "stool", "s_com", "stool_c", "stool", 0.4, 1)])
    collect.write_table(tmp_path, tmp_path / "m2", name="matching", command="cmd")
    assert "ranked by the paper's S_com: **50.0 %** (1 of 2)" in (tmp_path / "m2.md").read_text()
    with pytest.raises(ValueError, match="known criterion"):
        collect.matching_markdown(collect.pd.DataFrame([row("x_incomplete", "x", "vote", "y", "y", 0.1, 1)]))


def test_empty_dir_and_cli(tmp_path, capsys):
    with pytest.raises(FileNotFoundError):
        collect.collect(tmp_path)
    assert collect.main([str(tmp_path)]) == 2
    assert "no */metrics.json" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown table"):
        _job(tmp_path, 0, category="chair", method="icp", trials=1, success_rate=0, mean_iou=0, seconds=1)
        collect.write_table(tmp_path, tmp_path / "x", name="nope")
