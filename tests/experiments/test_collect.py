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
    jobs = [("plane", "icp", "ransac_icp", 0.1), ("chair", "ransac_icp", "ransac_icp", 1.0), ("chair", "icp", None, 0.05),
            ("chair", "ransac_icp", "paper", 0.4)]
    for i, (cat, meth, chain, rate) in enumerate(jobs):
        extra = {} if chain is None else {"chain": chain}
        _job(tmp_path, i, category=cat, method=meth, trials=20, success_rate=rate, mean_iou=0.5, seconds=3.0,
             per_trial=[{"iou": 0.5}], **extra)
    out = tmp_path / "tables" / "t2"
    t = collect.write_table(tmp_path, out, command="python experiments/align.py experiment=table2")
    assert list(t["object"]) == ["chair", "chair", "chair", "plane"]
    assert list(t["method"]) == ["icp", "ransac_icp", "ransac_icp", "icp"]
    assert list(t["chain"]) == ["ours", "paper", "ours", "ours"]  # a job without a chain is ours
    md = out.with_suffix(".md").read_text()
    assert "paper's chain / our chain / **the paper's figure**" in md
    assert "| Chair | - / 5 % / **0 %** | 40 % / 100 % / **100 %** |" in md
    assert "| Plane | - / 10 % / **0 %** | - |" in md
    assert "experiment=table2" in md and "Git revision:" in md and "open3d" in md
    csv = out.with_suffix(".csv").read_text().splitlines()
    assert csv[0] == "object,method,chain,trials,success_pct,paper_pct,mean_iou,seconds" and len(csv) == 5


def _row(query, variant, cat, ranked_by, best_cat, *, shortlist=8, top3=None, how="top 30%", coarse=1):
    return {"query": query, "variant": variant, "category": cat, "source": query.split("/")[0], "how": how,
            "excluded": 1, "voxels": 100, "ranked_by": ranked_by, "shortlist": shortlist, "best": f"{best_cat}_9",
            "best_category": best_cat, "score": 0.8, "s_com": 0.7, "correct": best_cat == cat,
            "top3": (best_cat == cat) if top3 is None else top3, "rank_of_category": 1 if best_cat == cat else 2,
            "coarse_rank_of_category": coarse, "registered": 8, "candidates": 180, "seconds": 2.5}


def test_matching_table(tmp_path):
    _job(tmp_path, 0, per_query=[_row("chair_1_incomplete", "family_out", "chair", "partial", "chair"),
                                 _row("bed_1_incomplete", "family_out", "bed", "partial", "sofa", top3=True),
                                 _row("lamp.ldr/top", "foreign", "lamp", "partial", "lamp")])
    _job(tmp_path, 1, per_query=[_row("chair_1_incomplete", "family_out", "chair", "s_com", "stool"),
                                 _row("bed_1_incomplete", "family_out", "bed", "s_com", "bed"),
                                 _row("lamp.ldr/top", "foreign", "lamp", "s_com", "tree", coarse=12)])
    collect.write_table(tmp_path, tmp_path / "m", name="matching", command="cmd")
    md = (tmp_path / "m.md").read_text()
    assert "partial S_com, shortlist 8: top-1 | top-3" in md
    assert "| family out (library variants, whole family left out) | 2 | **50.0 % (1)** | 100.0 % (2) |" in md
    assert "family_out, partial S_com, shortlist 8: top-1 50.0 % against the target 85 %: missed by 35.0 points." in md
    assert "foreign, partial S_com, shortlist 8: top-1 100.0 % against the target 75 %: met." in md
    assert "| family_out | bed_1_incomplete | top 30% | sofa_9 (sofa) | 0.800 | 2 |" in md
    assert "| S_com, shortlist 8 | 8 | 180 | 66.7 % (2) | 2.50 |" in md
    # a shard collected twice counts once
    _job(tmp_path, 2, per_query=[_row("lamp.ldr/top", "foreign", "lamp", "s_com", "tree", coarse=12)])
    collect.write_table(tmp_path, tmp_path / "m2", name="matching", command="cmd")
    assert "| foreign models, cut the label-free ways | 1 |" in (tmp_path / "m2.md").read_text()


def test_empty_dir_and_cli(tmp_path, capsys):
    with pytest.raises(FileNotFoundError):
        collect.collect(tmp_path)
    assert collect.main([str(tmp_path)]) == 2
    assert "no */metrics.json" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown table"):
        _job(tmp_path, 0, category="chair", method="icp", trials=1, success_rate=0, mean_iou=0, seconds=1)
        collect.write_table(tmp_path, tmp_path / "x", name="nope")
