"""Committed tables traceable from a fresh clone: a table written into ``results/`` from run-store
runs commits their records (``results/runs/<id>.json``), ``runs show|compare|list --committed``
find them once the local store is gone, and no committed file names a path of the machine that
made it (docs/tracking.md, "Committed run records")."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest
from assemblycomplete.evaluation.runs import Run, RunStore, select_runs
from assemblycomplete.evaluation.runs.committed import portable_record
from assemblycomplete.evaluation.tables import get_table, write_table

from assemblycomplete.cli.main import main

REPO = Path(__file__).resolve().parents[2]
MACHINE_PATH = re.compile(r"(?<![\w.~$-])/(?:work|tmp|root|home)/[\w.$-]")
"""An absolute path of the machine that made a file (what no committed file may hold)."""

LEGACY_TABLES: set[str] = set()
"""Tables written before their run records were committed (their footers name the multirun
folder by a path of the machine, and run ids that resolve nowhere on a clone). Regenerating a
table (`bash scripts/tables.sh`) makes it traceable: then it must leave this set, which the
test below enforces both ways, so the set only shrinks."""


def _sweep(root: Path) -> Path:
    sweep = root / "multirun" / "table2" / "2026-12-20_10-00-00"
    for i, (cat, meth, rate) in enumerate([("plane", "icp", 0.1), ("chair", "ransac_icp", 1.0)]):
        d = sweep / str(i)
        d.mkdir(parents=True)
        (d / "metrics.json").write_text(json.dumps({"category": cat, "method": meth, "trials": 20,
                                                    "success_rate": rate, "mean_iou": 0.5, "seconds": 3.0}))
    return sweep


def test_a_committed_table_is_traceable_after_the_local_store_is_gone(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("ASSEMBLYCOMPLETE_RUNS_COMMITTED", raising=False)
    store = RunStore(tmp_path / "runs")
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(store.root))
    sweep = _sweep(tmp_path)
    ids = []
    for i in range(2):
        run = Run(store, kind="align", experiment="table2", config={"trial": {"data": str(tmp_path / "data")}},
                  command=[str(tmp_path / "experiments" / "align.py"), f"hydra.sweep.dir={sweep}"],
                  sweep={"dir": str(sweep), "id": "s1", "job": i, "output_dir": str(sweep / str(i))}).start()
        run.finish(metrics={"success_rate": 0.5}, artifacts={"metrics": sweep / str(i) / "metrics.json"})
        ids.append(run.id)
    out = write_table(get_table("table2"), select_runs(store, experiment="table2"), "results/tables/table2")
    records = {p.stem: json.loads(p.read_text()) for p in (tmp_path / "results" / "runs").glob("*.json")}
    assert sorted(records) == sorted(ids)
    md = (tmp_path / "results" / "tables" / "table2.md").read_text()
    assert all(f"`{i}`" in md for i in ids) and "Multirun directory: `multirun/table2/2026-12-20_10-00-00`" in md
    assert "Their records are committed with this table: `results/runs/ID.json`." in md
    for path in [*out.paths, *(tmp_path / "results" / "runs").glob("*.json")]:  # nothing names this machine
        text = path.read_text()
        assert str(tmp_path) not in text and not MACHINE_PATH.search(text), path
    rec = records[ids[0]]
    assert "cwd" not in rec and "pid" not in rec and "hostname" not in rec["machine"]
    assert rec["sweep"]["dir"] == "multirun/table2/2026-12-20_10-00-00" and rec["config"]["trial"]["data"] == "data"
    assert rec["artifacts"]["metrics"] == "multirun/table2/2026-12-20_10-00-00/0/metrics.json"
    assert rec["artifacts"]["table:table2.md"] == "results/tables/table2.md"
    assert rec["metrics"] == {"success_rate": 0.5} and rec["status"] == "finished"

    shutil.rmtree(store.root)  # a fresh clone: the run store (ignored by git) is empty
    capsys.readouterr()
    assert main(["runs", "show", ids[0]]) == 0
    shown = capsys.readouterr().out
    assert shown.startswith(f"run {ids[0]}: align (table2), finished") and "success_rate = 0.5" in shown
    assert main(["runs", "show", ids[1][:-2], "--json"]) == 0  # a unique prefix works too
    assert json.loads(capsys.readouterr().out) == records[ids[1]]
    assert main(["runs", "compare", ids[0], ids[1]]) == 0
    assert f"A = {ids[0]} (table2, finished)" in capsys.readouterr().out
    assert main(["runs", "list"]) == 0 and "no runs" in capsys.readouterr().out
    assert main(["runs", "list", "--committed", "--json"]) == 0
    assert [r["id"] for r in json.loads(capsys.readouterr().out)] == ids
    assert main(["runs", "show", "20000101-000000-ffffff"]) == 2
    assert "nor among the committed records in results/runs" in capsys.readouterr().err


def test_a_table_outside_results_commits_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    store = RunStore(tmp_path / "runs")
    sweep = _sweep(tmp_path)
    run = Run(store, kind="align", experiment="table2", sweep={"dir": str(sweep), "id": "s", "job": 0}).start()
    run.finish(artifacts={"metrics": sweep / "0" / "metrics.json"})
    write_table(get_table("table2"), select_runs(store, experiment="table2"), sweep / "table2")
    assert not (tmp_path / "results").exists() and not (sweep.parent / "runs").exists()
    assert "Their records are committed" not in (sweep / "table2.md").read_text()


def test_portable_record_keeps_system_paths_and_shortens_other_machine_paths(tmp_path):
    rec = {"id": "x", "status": "failed", "cwd": str(tmp_path), "pid": 3, "machine": {"hostname": "h", "cpus": 2},
           "error": {"type": "E", "message": "m", "traceback": 'File "/home/u/x.py"'},
           "config": {"lib": "/usr/share/ldraw", "out": "/scratch/u/run7/out", "inside": str(tmp_path / "a" / "b"),
                      "cmd": f"--out={tmp_path}/o and /home/u/p"}}
    out = portable_record(rec, base=tmp_path)
    assert out["machine"] == {"cpus": 2} and out["error"] == {"type": "E", "message": "m"}
    assert out["config"] == {"lib": "/usr/share/ldraw", "out": ".../run7/out", "inside": "a/b",
                             "cmd": "--out=o and .../u/p"}


def _committed_text_files() -> list[Path]:
    files = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
    for pattern in ("**/*.md", "**/*.csv", "**/*.yaml", "**/*.json", "runs/**/*"):
        files += [p for p in sorted((REPO / "results").glob(pattern)) if p.is_file() and p not in files]
    return files


def test_no_committed_file_names_a_path_of_the_machine_that_made_it():
    """Every committed table, figure table, run record, checkpoint config, doc and the README is
    free of absolute machine paths (/work/, /tmp/, /root/, /home/), except the tables of LEGACY_TABLES, which must
    be exactly those that still have one (or a footer without committed records)."""
    bad, legacy = [], set()
    for path in _committed_text_files():
        rel = path.relative_to(REPO).as_posix()
        text = path.read_text(errors="replace")
        hits = [text[max(0, m.start() - 30):m.end() + 30] for m in MACHINE_PATH.finditer(text)]
        old_footer = (rel.startswith("results/") and "`assemblycomplete runs show ID` shows each" in text
                      and "Their records are committed" not in text)
        if rel in LEGACY_TABLES:
            legacy.add(rel)
            if not hits and not old_footer:
                bad.append(f"{rel}: regenerated and clean now: take it out of LEGACY_TABLES")
        elif hits or old_footer:
            bad.append(f"{rel}: {hits[:3] if hits else 'its runs have no committed records'}")
    assert not bad, "\n".join(bad)
    assert legacy == LEGACY_TABLES, f"LEGACY_TABLES names files that are gone: {LEGACY_TABLES - legacy}"


def test_every_run_a_committed_table_names_has_its_committed_record():
    missing = []
    for path in sorted((REPO / "results").glob("**/*.md")):
        rel = path.relative_to(REPO).as_posix()
        text = path.read_text()
        if rel in LEGACY_TABLES or "Their records are committed" not in text:
            continue
        line = next(x for x in text.splitlines() if x.startswith("Runs ("))
        for run_id in re.findall(r"`(\d{8}-\d{6}-[0-9a-f]{6})`", line):
            record = REPO / "results" / "runs" / f"{run_id}.json"
            if not record.is_file():
                missing.append(f"{rel}: {run_id}")
            else:
                assert json.loads(record.read_text())["id"] == run_id
    assert not missing, "\n".join(missing)


@pytest.mark.parametrize("out, folder", [("results/tables/table1", "results/runs"),
                                         ("x/results/figures/missing_features", "x/results/runs"),
                                         ("multirun/t/table1", None), ("results/table1", None)])
def test_which_outputs_are_committed(out, folder):
    from assemblycomplete.evaluation.runs.committed import records_folder_for

    got = records_folder_for(out)
    assert (None if got is None else got.as_posix()) == folder


def test_a_damaged_committed_record_is_named_and_the_others_listed(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(tmp_path / "runs"))  # empty: a fresh clone
    folder = tmp_path / "results" / "runs"
    folder.mkdir(parents=True)
    good, bad = "20261215-000000-aaaaaa", "20261215-000001-bbbbbb"
    (folder / f"{good}.json").write_text(json.dumps({"id": good, "status": "finished", "seconds": 2.0}))
    (folder / f"{bad}.json").write_text(json.dumps({"id": bad, "status": "finished", "seconds": "2 s"}))
    assert main(["runs", "list", "--committed"]) == 0
    out, err = capsys.readouterr()
    assert good in out and bad not in out
    assert err == (f"warning: run store: results/runs/{bad}.json: field 'seconds' must be a number, got \"2 s\" "
                   "(skipped)\n")
    assert main(["runs", "show", bad]) == 2
    assert capsys.readouterr().err == f"error: results/runs/{bad}.json: field 'seconds' must be a number, got \"2 s\"\n"
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS_COMMITTED", "off")
    assert main(["runs", "show", good]) == 2 and f"no run {good!r}" in capsys.readouterr().err
