"""Table builder: the committed Table 2 and matching tables rebuilt byte for byte (above the
footer) from the jobs' metrics they were made of; the generic building blocks; errors."""

from __future__ import annotations

import csv
import json
import os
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
    chains = sorted({r["chain"] for r in rows})
    assert chains == ["ours", "paper"] and len(rows) == 16 * len(chains)  # both chains side by side
    committed = (TABLES_DIR / "table2.md").read_text()
    # the job wall times are in the .md only (they never repeat, so the .csv leaves them out)
    times = {}
    grid = committed.split("job wall time, ")[1].split("\n", 1)[1]
    methods = ["no_scale", "ransac", "icp", "ransac_icp"]
    for line in grid.split("\n\n")[0].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[0] not in ("Object", "---"):
            for m, cell in zip(methods, cells[1:]):
                for chain, t in zip(("paper", "ours"), re.findall(r"\(([\d.]+) s\)", cell)):
                    times[(cells[0].lower(), m, chain)] = float(t)
    for i, r in enumerate(rows):
        _job(tmp_path, i, category=r["object"], method=r["method"], chain="paper" if r["chain"] == "paper" else "ransac_icp",
             trials=int(r["trials"]), success_rate=float(r["success_pct"]) / 100.0, mean_iou=float(r["mean_iou"]),
             seconds=times[(r["object"], r["method"], r["chain"])], per_trial=[{"iou": 0.5}])
    out = write_table(get_table("table2"), tmp_path, tmp_path / "t2",
                      command=".venv/bin/python experiments/align.py experiment=table2", revision="abc123")
    md = (tmp_path / "t2.md").read_text()
    assert md == out.markdown
    assert _body(md) == _body(committed)
    assert (tmp_path / "t2.csv").read_text() == committed_csv
    foot = _footer(md)
    assert foot.startswith("Produced by:\n\n```\n.venv/bin/python experiments/align.py experiment=table2\n```\n")
    # a folder outside the working directory is named by its last two parts (no path of this machine)
    shown = ".../" + "/".join(tmp_path.parts[-2:])
    assert f"Multirun directory: `{shown}` (every trial in `table2_trials.csv` beside this table)." in foot
    assert str(tmp_path) not in md
    prov = re.search(r"^Provenance: (.*)\.$", foot, re.M).group(1)
    assert prov.startswith("revision `abc123`") and "OpenBLAS" in prov
    for dist in ("assemblycomplete-evaluation", "assemblycomplete-inference", "open3d", "numpy", "scipy"):
        assert re.search(rf"(; |, ){dist} \d", prov), (dist, prov)


def _median_seconds(md: str) -> dict[str, float]:
    """The committed median seconds per query of each run (the csv leaves wall times out)."""
    out = {}
    part = md.split("| Run | Registered in full |")[1].split("\n\n")[0]
    for line in part.splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        out[cells[0]] = float(cells[-1])
    return out


def test_matching_matches_the_committed_table(tmp_path):
    """The committed per-query csv, put back into jobs, gives the committed matching.md above the footer."""
    from assemblycomplete.evaluation.tables.matching import run_label

    committed = (TABLES_DIR / "matching.md").read_text()
    frame = pd.read_csv(TABLES_DIR / "matching.csv", keep_default_na=False, na_values=[""])
    assert {"family_out", "cuts", "foreign"} <= set(frame["query_set"])
    assert {"blend", "partial", "recognizer"} <= set(frame["ranked_by"]) and set(frame["matcher"]) == {"fused", "geometric"}
    seconds = _median_seconds(committed)
    rows = json.loads(frame.to_json(orient="records"))
    for r in rows:
        r["seconds"] = seconds[run_label(r["matcher"], r["ranked_by"], r["shortlist"])]  # each at its run's median
    # as the sweep wrote them: a fused job's rows under its rankings and its recognizer's, a geometric job's
    _job(tmp_path, 0, per_query=[r for r in rows if r["matcher"] == "fused"])
    _job(tmp_path, 1, per_query=[r for r in rows if r["matcher"] == "geometric"])
    write_table(get_table("matching"), tmp_path, tmp_path / "m",
                command=".venv/bin/python experiments/match_accuracy.py experiment=matching", revision="r")
    md = (tmp_path / "m.md").read_text()
    assert _body(md) == _body(committed)
    assert "Provenance: revision `r`" in md and "experiment=matching" in md
    ours = pd.read_csv(tmp_path / "m.csv", keep_default_na=False, na_values=[""])
    pd.testing.assert_frame_equal(ours, frame, check_exact=False, rtol=1e-9)  # floats through JSON: 10 digits


def test_table2_small_sweep(tmp_path):
    jobs = [("plane", "icp", "ransac_icp", 0.1), ("chair", "ransac_icp", "ransac_icp", 1.0), ("chair", "icp", None, 0.05),
            ("chair", "ransac_icp", "paper", 0.4)]
    for i, (cat, meth, chain, rate) in enumerate(jobs):
        extra = {} if chain is None else {"chain": chain}
        _job(tmp_path, i, category=cat, method=meth, trials=20, success_rate=rate, mean_iou=0.5, seconds=3.0,
             per_trial=[{"iou": 0.5}], **extra)
    out = write_table(TABLES["table2"], tmp_path, tmp_path / "tables" / "t2.md", command="cmd", revision="x")
    assert list(out.frame["object"]) == ["chair", "chair", "chair", "plane"]
    assert list(out.frame["method"]) == ["icp", "ransac_icp", "ransac_icp", "icp"]
    assert list(out.frame["chain"]) == ["ours", "paper", "ours", "ours"]  # a job without a chain is ours
    md = (tmp_path / "tables" / "t2.md").read_text()
    assert "the paper's chain / our chain / **the paper's figure**" in md
    assert "| Chair | - / 5 % / **0 %** | 40 % / 100 % / **100 %** |" in md
    assert "| Plane | - / 10 % / **0 %** | - |" in md
    lines = (tmp_path / "tables" / "t2.csv").read_text().splitlines()
    assert lines[0] == "object,method,chain,trials,success_pct,paper_pct,mean_iou" and len(lines) == 5


def _mrow(query, variant, cat, ranked_by, best_cat, *, shortlist=8, top3=None, how="top 30%", coarse=1):
    return {"query": query, "variant": variant, "category": cat, "source": query.split("/")[0], "how": how,
            "excluded": 1, "voxels": 100, "ranked_by": ranked_by, "shortlist": shortlist, "best": f"{best_cat}_9",
            "best_category": best_cat, "score": 0.8, "s_com": 0.7, "correct": best_cat == cat,
            "top3": (best_cat == cat) if top3 is None else top3,
            "rank_of_category": (1 if best_cat == cat else 2) if coarse <= shortlist else None,  # registered: coarse top-k
            "coarse_rank_of_category": coarse, "registered": 8, "candidates": 180, "seconds": 2.5}


def test_matching_variants_rankings_targets_and_duplicates(tmp_path):
    _job(tmp_path, 0, per_query=[_mrow("chair_1_incomplete", "family_out", "chair", "partial", "chair"),
                                 _mrow("bed_1_incomplete", "family_out", "bed", "partial", "sofa", top3=True),
                                 _mrow("lamp.ldr/top", "foreign", "lamp", "partial", "lamp")])
    _job(tmp_path, 1, per_query=[_mrow("chair_1_incomplete", "family_out", "chair", "s_com", "stool"),
                                 _mrow("bed_1_incomplete", "family_out", "bed", "s_com", "bed"),
                                 _mrow("lamp.ldr/top", "foreign", "lamp", "s_com", "tree", coarse=12)])
    md = write_table(TABLES["matching"], tmp_path, tmp_path / "m", command="cmd", revision="x").markdown
    assert "geometric: partial S_com, shortlist 8: top-1 | top-3" in md  # rows that name no matcher: geometric
    assert "| family out (library variants, whole family left out) | 2 | **50.0 % (1)** | 100.0 % (2) |" in md
    assert ("family_out, geometric: partial S_com, shortlist 8: top-1 50.0 % against the target 85 %: "
            "missed by 35.0 points.") in md
    assert "foreign, geometric: partial S_com, shortlist 8: top-1 100.0 % against the target 75 %: met." in md
    assert "| family_out | bed_1_incomplete | top 30% | sofa_9 (sofa) | 0.800 | 2 |" in md
    assert "| geometric: S_com, shortlist 8 | 8 | 180 | 66.7 % (2) | 2.50 |" in md
    assert "seconds" not in (tmp_path / "m.csv").read_text().splitlines()[0]
    # a shard collected twice counts once
    _job(tmp_path, 2, per_query=[_mrow("lamp.ldr/top", "foreign", "lamp", "s_com", "tree", coarse=12)])
    md = write_table(TABLES["matching"], tmp_path, tmp_path / "m2", command="cmd", revision="x").markdown
    assert "| foreign models, cut the label-free ways | 1 |" in md
    assert matching_markdown  # the markdown builder is importable on its own


def test_matching_fused_recognizer_calibration_and_figures(tmp_path):
    """A fused job's rows (and its recognizer's alone) beside a geometric job's: the default
    matcher first, the recognizer's calibration, the k-fold note, and both figures."""
    def fused(query, cat, best_cat, p, ranked_by="blend"):
        row = _mrow(query, "cuts", cat, ranked_by, best_cat)
        row.update(matcher="fused", fusion="product", probability=p, recognizer_category=best_cat,
                   recognizer_sha256="ab" * 32, recognizer_fold="folds/fold1.pt")
        if ranked_by == "recognizer":
            row.update(best=None, s_com=None, coarse_rank_of_category=None)
        return row

    _job(tmp_path, 0, per_query=[fused("chair_1/top", "chair", "chair", 0.95), fused("bed_1/side", "bed", "sofa", 0.45),
                                 fused("chair_1/top", "chair", "chair", 0.95, "recognizer"),
                                 fused("bed_1/side", "bed", "bed", 0.45, "recognizer")])
    _job(tmp_path, 1, per_query=[_mrow("chair_1/top", "cuts", "chair", "blend", "stool"),
                                 _mrow("bed_1/side", "cuts", "bed", "blend", "bed")])
    out = write_table(TABLES["matching"], tmp_path, tmp_path / "m", command="cmd", revision="x",
                      figures_dir=tmp_path / "fig")
    md = out.markdown
    head = next(line for line in md.splitlines() if line.startswith("| Variant |"))
    assert head.index("fused: blend, shortlist 8") < head.index("recognizer alone") < head.index("geometric: blend")
    assert "| label-free cuts of library objects (family left out) | 2 | **50.0 % (1)** | 50.0 % (1) | **100.0 % (2)**" in md
    assert "cuts, fused: blend, shortlist 8: top-1 50.0 % against the target 75 %: missed by 25.0 points." in md
    assert "expected calibration error **0.300** (target 0.05)" in md  # bins 0.4: |0.45 - 1|, 0.9: |0.95 - 1|
    assert "Recognised by the k-fold model that never saw their family: 2 queries (cuts 2)" in md
    assert {p.name for p in out.paths if p.suffix == ".png"} == {"matching_confusion.png", "matching_reliability.png"}
    assert "probabilities" not in (tmp_path / "m.csv").read_text().splitlines()[0]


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
    from assemblycomplete.core.provenance import git_revision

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


def test_footer_names_a_sweep_inside_the_working_directory_relative_to_it(tmp_path, monkeypatch):
    from assemblycomplete.evaluation.tables.builder import provenance, shown_path

    sweep = tmp_path / "multirun" / "table1" / "2026-01-01_00-00-00"
    sweep.mkdir(parents=True)
    monkeypatch.chdir(tmp_path)
    assert shown_path(sweep) == os.path.join("multirun", "table1", "2026-01-01_00-00-00")
    assert shown_path(tmp_path) == "."
    foot = "\n".join(provenance(None, sweep))
    assert "Multirun directory: `multirun/table1/2026-01-01_00-00-00`." in foot
    assert str(tmp_path) not in foot
