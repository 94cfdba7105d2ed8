"""Table builder: the committed Table 2 and matching tables rebuilt byte for byte (above the
footer) from the jobs' metrics they were made of; the generic building blocks; errors."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pandas as pd
import pytest
from assemblycomplete.evaluation.tables import TABLES, Column, Table, get_table, register, write_table
from assemblycomplete.evaluation.tables.builder import (
    collect_jobs,
    grid_markdown,
    ours_and_paper,
    provenance,
    rows_markdown,
)
from assemblycomplete.evaluation.tables.matching import matching_markdown

REPO = Path(__file__).resolve().parents[2]
TABLES_DIR = REPO / "results" / "tables"


def _job(root: Path, n: int, **metrics) -> None:
    d = root / str(n)
    d.mkdir(parents=True)
    (d / "metrics.json").write_text(json.dumps(metrics))


def _body(md: str) -> str:
    """Everything above the provenance footer."""
    return md.split("Produced by:")[0]


def _footer(md: str) -> str:
    return md[len(_body(md)):]


def test_table2_matches_the_committed_table(tmp_path):
    """Jobs rebuilt from the committed table2.csv (what align.py recorded, at the csv's rounding)
    give the committed table2.md above the footer, and the committed csv."""
    committed_csv = (TABLES_DIR / "table2.csv").read_text()
    rows = list(csv.DictReader(committed_csv.splitlines()))
    assert len(rows) == 16
    committed = (TABLES_DIR / "table2.md").read_text()
    # the job wall times are in the .md only (they never repeat, so the .csv leaves them out)
    times = {}
    grid = committed.split("job wall time:")[1]
    methods = ["no_scale", "ransac", "icp", "ransac_icp"]
    for line in grid.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[0] not in ("Object", "---"):
            for m, cell in zip(methods, cells[1:]):
                times[(cells[0].lower(), m)] = float(re.search(r"\(([\d.]+) s\)", cell).group(1))
    for i, r in enumerate(rows):
        _job(tmp_path, i, category=r["object"], method=r["method"], trials=int(r["trials"]),
             success_rate=float(r["success_pct"]) / 100.0, mean_iou=float(r["mean_iou"]),
             seconds=times[(r["object"], r["method"])], per_trial=[{"iou": 0.5}])
    out = write_table(get_table("table2"), tmp_path, tmp_path / "t2",
                      command=".venv/bin/python experiments/align.py experiment=table2", revision="abc123")
    md = (tmp_path / "t2.md").read_text()
    assert md == out.markdown
    assert _body(md) == _body(committed)
    assert (tmp_path / "t2.csv").read_text() == committed_csv
    foot = _footer(md)
    assert foot.startswith("Produced by:\n\n```\n.venv/bin/python experiments/align.py experiment=table2\n```\n")
    assert f"Multirun directory: `{tmp_path}` (every trial in `table2_trials.csv` beside this table)." in foot
    prov = re.search(r"^Provenance: (.*)\.$", foot, re.M).group(1)
    assert prov.startswith("revision `abc123`") and "OpenBLAS" in prov
    for dist in ("assemblycomplete-evaluation", "assemblycomplete-inference", "open3d", "numpy", "scipy"):
        assert re.search(rf"(; |, ){dist} \d", prov), (dist, prov)


def _matching_rows(md: str) -> list[dict]:
    """The per-query rows behind the committed matching table (partial and s_com rankings)."""
    rows = []
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 8 or cells[0] in ("Query", "---"):  # the per-query grid has 8 cells a line
            continue
        query, original = cells[0], cells[1]
        category = original.split("_")[0]
        for crit, (best, score, rank) in zip(("partial", "s_com"), (cells[2:5], cells[5:8])):
            m = re.fullmatch(r"(\S+) \((\w+)\)( \*\*\(wrong\)\*\*)?", best)
            rows.append({"query": query, "category": category, "original": original, "ranked_by": crit,
                         "best": m.group(1), "best_category": m.group(2), "s_com": float(score),
                         "score": float(score), "correct": m.group(3) is None,
                         "rank_of_category": None if rank == "-" else int(rank)})
    return rows


def test_matching_matches_the_committed_table(tmp_path):
    committed = (TABLES_DIR / "matching.md").read_text()
    rows = _matching_rows(committed)
    assert rows and len(rows) % 2 == 0  # every query under both rankings
    # as the experiment shards them: (ranking x shard) jobs
    for j, (crit, shard) in enumerate([("partial", 0), ("partial", 1), ("s_com", 0), ("s_com", 1)]):
        mine = [r for r in rows if r["ranked_by"] == crit][shard::2]
        _job(tmp_path, j, per_query=mine)
    write_table(get_table("matching"), tmp_path, tmp_path / "m",
                command=".venv/bin/python experiments/match_accuracy.py experiment=matching", revision="r")
    md = (tmp_path / "m.md").read_text()
    assert _body(md) == _body(committed)
    assert "Provenance: revision `r`" in md and "experiment=matching" in md
    assert (tmp_path / "m.csv").read_text().splitlines()[0].startswith("query,category,original")


def test_table2_small_sweep(tmp_path):
    for i, (cat, meth, rate) in enumerate([("plane", "icp", 0.1), ("chair", "ransac_icp", 1.0), ("chair", "icp", 0.05)]):
        _job(tmp_path, i, category=cat, method=meth, trials=20, success_rate=rate, mean_iou=0.5, seconds=3.0,
             per_trial=[{"iou": 0.5}])
    out = write_table(TABLES["table2"], tmp_path, tmp_path / "tables" / "t2.md", command="cmd", revision="x")
    assert list(out.frame["object"]) == ["chair", "chair", "plane"]
    assert list(out.frame["method"]) == ["icp", "ransac_icp", "icp"]
    md = (tmp_path / "tables" / "t2.md").read_text()
    assert "| Chair | 5 % / 0 % | 100 % / 100 % |" in md
    assert "| Plane | 10 % / 0 % | - |" in md
    lines = (tmp_path / "tables" / "t2.csv").read_text().splitlines()
    assert lines[0] == "object,method,trials,success_pct,paper_pct,mean_iou" and len(lines) == 4


def test_matching_both_rankings_and_duplicates(tmp_path):
    def row(query, cat, ranked_by, best, best_cat, score, rank):
        return {"query": query, "category": cat, "original": query.replace("_incomplete", ""), "ranked_by": ranked_by,
                "best": best, "best_category": best_cat, "s_com": 0.5, "score": score, "correct": best_cat == cat,
                "rank_of_category": rank}

    _job(tmp_path, 0, per_query=[row("plane_incomplete", "plane", "partial", "plane_b", "plane", 0.9, 1),
                                 row("stool_incomplete", "stool", "partial", "stool_b", "stool", 0.6, 1)])
    _job(tmp_path, 1, per_query=[row("plane_incomplete", "plane", "s_com", "boat_a", "boat", 0.8, 3),
                                 row("stool_incomplete", "stool", "s_com", "stool_c", "stool", 0.4, 1)])
    _job(tmp_path, 2, per_query=[row("stool_incomplete", "stool", "s_com", "stool_c", "stool", 0.4, 1)])
    md = write_table(TABLES["matching"], tmp_path, tmp_path / "m", revision="x").markdown
    assert "ranked by partial S_com (default, beyond the paper): **100.0 %** (2 of 2)" in md
    assert "ranked by the paper's S_com: **50.0 %** (1 of 2)" in md  # the shard read twice counts once
    assert "| plane | 1 | 1 (100 %) | 0 (0 %) |" in md
    assert "| plane_incomplete | plane | plane_b (plane) | 0.900 | 1 | boat_a (boat) **(wrong)** | 0.800 | 3 |" in md
    with pytest.raises(ValueError, match="known criterion"):
        matching_markdown(pd.DataFrame([row("x_incomplete", "x", "vote", "y", "y", 0.1, 1)]))


def test_generic_blocks_and_a_new_table(tmp_path):
    """A table defined outside the package: Column specs with the paper beside ours."""
    for i, (obj, s, paper) in enumerate([("chair", 0.912, 0.95), ("plane", 0.8, None)]):
        _job(tmp_path, i, object=obj, final_s_com=s, paper_s_com=paper, seconds=1.25 * (i + 1), per_step=[1, 2])
    cols = [Column("object", "Object", str.capitalize), Column("final_s_com", "Final S_com", "{:.3f}", paper="paper_s_com"),
            Column("seconds", "Time (s)", "{:.1f}"), Column("absent", "Absent")]
    t = register(Table("demo_table", frame=lambda d: collect_jobs(d).sort_values("object"),
                       markdown=lambda f: ["# Demo", "", *rows_markdown(f, cols), ""], packages=("pandas",)))
    try:
        out = write_table(t, tmp_path, tmp_path / "demo", command="cmd", revision="rev")
    finally:
        TABLES.pop("demo_table")
    assert out.markdown.splitlines()[2:6] == [
        "| Object | Final S_com | Time (s) | Absent |", "|---|---|---|---|",
        "| Chair | 0.912 / 0.950 | 1.2 | - |", "| Plane | 0.800 | 2.5 | - |"]
    assert list(out.frame.columns) == ["object", "final_s_com", "paper_s_com", "seconds", "job"]  # lists dropped
    assert grid_markdown("R", ["a"], [1, 2], lambda r, c: f"{r}{c}") == ["| R | 1 | 2 |", "|---|---|---|", "| a | a1 | a2 |"]
    assert ours_and_paper("5 %", float("nan")) == "5 %" and ours_and_paper("5 %", 40, unit=" %") == "5 % / 40 %"
    footer = provenance(None, None)
    assert len(footer) == 2 and footer[0].startswith("Provenance: revision `") and "OpenBLAS" in footer[0]


def test_revision_from_the_jobs_or_the_tree(tmp_path):
    _job(tmp_path, 0, category="chair", method="icp", trials=1, success_rate=0, mean_iou=0, seconds=1,
         git_revision="feedbeef")
    out = write_table(TABLES["table2"], tmp_path, tmp_path / "a")
    assert "Provenance: revision `feedbeef`" in out.markdown
    assert "seconds" not in (tmp_path / "a.csv").read_text().splitlines()[0]  # wall times stay out of the csv
    from assemblycomplete.geometry.provenance import git_revision

    rev = git_revision()
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", rev), rev


def test_errors_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="no \\*/metrics.json"):
        collect_jobs(tmp_path)
    with pytest.raises(ValueError, match="unknown table 'nope'"):
        get_table("nope")
    (tmp_path / "0").mkdir()
    (tmp_path / "0" / "metrics.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"0/metrics.json: line 1: not valid JSON"):
        collect_jobs(tmp_path)
    assert not list(tmp_path.glob("*.md"))
