"""The run store: records, the SQLite index (parallel writers, sync, rebuild), queries, selection."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import signal
import sqlite3
import subprocess
import sys

import pytest
from assemblycomplete.evaluation.runs import (
    Run,
    RunNotFound,
    RunStore,
    compare,
    frame,
    parse_where,
    select,
    select_runs,
)
from assemblycomplete.evaluation.runs.store import settle


def _run(store, kind="align", experiment="smoke", status="finished", metrics=None, sweep=None, overrides=(),
         config=None, exc=None):
    run = Run(store, kind=kind, experiment=experiment, config=config or {"seed": 0, "env": {"tol": 1}},
              overrides=list(overrides), sweep=sweep).start()
    if status == "finished":
        run.finish(metrics=metrics or {"score": 0.5})
    elif status == "failed":
        run.fail(exc or ValueError("boom"))
    elif status == "interrupted":
        run.interrupt(KeyboardInterrupt())
    return run


def test_a_run_is_written_when_it_starts_and_when_it_ends(tmp_path):
    store = RunStore(tmp_path / "runs")
    run = Run(store, kind="complete", experiment="complete", config={"seed": 3}, overrides=["seed=3"]).start()
    on_disk = json.loads(store.record_path(run.id).read_text())
    assert on_disk["status"] == "running" and on_disk["ended"] is None and on_disk["config"] == {"seed": 3}
    assert len(on_disk["revision"]) in (40, 7) and isinstance(on_disk["dirty"], bool)
    assert on_disk["machine"]["cpus"] >= 1 and "gpus" in on_disk["machine"]
    assert on_disk["provenance"]["packages"]["numpy"]
    assert [r["status"] for r in store.records()] == ["running"]
    run.finish(metrics={"final_s_com": 0.9, "per_trial": [1, 2], "seconds": {"total": 2.0}, "config": {"x": 1}},
               artifacts={"metrics": tmp_path / "m.json"})
    r = store.get(run.id[:12])  # a unique prefix names the run
    assert r["status"] == "finished" and r["seconds"] >= 0 and r["ended"] >= r["started"]
    assert r["metrics"] == {"final_s_com": 0.9, "seconds": {"total": 2.0}}  # lists and the config stay out
    assert r["artifacts"]["metrics"] == str(tmp_path / "m.json")
    with pytest.raises(RunNotFound, match="no run 'nope'"):
        store.get("nope")


def test_failed_and_interrupted_runs_carry_their_error(tmp_path):
    store = RunStore(tmp_path)
    try:
        raise ValueError("the input is empty")
    except ValueError as exc:
        failed = _run(store, status="failed", exc=exc)
    assert store.get(failed.id)["error"]["message"] == "the input is empty"
    assert "ValueError" in store.get(failed.id)["error"]["traceback"]
    stopped = _run(store, status="interrupted")
    assert store.get(stopped.id)["status"] == "interrupted"
    ok = Run(store, kind="x").start()
    ok.end_with(SystemExit(0))
    assert store.get(ok.id)["status"] == "finished"


def _writer(root, n, barrier):
    barrier.wait()
    store = RunStore(root)
    for i in range(n):
        run = Run(store, kind="align", experiment="parallel", config={"i": i}).start()
        run.finish(metrics={"i": i, "pid": os.getpid()})


def test_parallel_writers_never_corrupt_the_index(tmp_path):
    root = tmp_path / "runs"
    ctx = mp.get_context("spawn")
    barrier = ctx.Barrier(6)
    procs = [ctx.Process(target=_writer, args=(str(root), 12, barrier)) for _ in range(6)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
        assert p.exitcode == 0
    store = RunStore(root)
    assert store.integrity() == "ok"
    with sqlite3.connect(store.index_path) as conn:  # every write reached the index itself (no sync needed)
        assert conn.execute("SELECT COUNT(*) FROM runs WHERE status = 'finished'").fetchone()[0] == 72
    assert len(store.folders()) == 72 and len(set(store.folders())) == 72


def test_the_index_is_a_cache_of_the_folders(tmp_path):
    store = RunStore(tmp_path / "runs")
    runs = [_run(store, metrics={"score": i}) for i in range(3)]
    listing = store.records()
    store.index_path.unlink()
    assert store.reindex() == 3 and store.records() == listing
    # a record written while the index was unwritable, or by a job with the index off, is picked up
    off = RunStore(tmp_path / "runs", use_index=False)
    extra = _run(off)
    assert [r["id"] for r in store.records()] == [*(r.id for r in runs), extra.id]
    # a folder removed by hand leaves the index too; a changed record is read again
    store.delete([runs[0].id])
    assert runs[0].id not in store.ids()
    rec = store.read(runs[1].id)
    rec["metrics"]["score"] = 42
    store._write_file(rec)
    assert store.get(runs[1].id)["metrics"]["score"] == 42
    assert [r["metrics"]["score"] for r in store.records() if r["id"] == runs[1].id] == [42]


def test_an_index_that_cannot_be_written_is_a_warning(tmp_path, capsys):
    (tmp_path / "index-is-a-folder").mkdir()
    store = RunStore(tmp_path / "runs", index=tmp_path / "index-is-a-folder")
    run = _run(store)
    assert "warning: run store:" in capsys.readouterr().err
    assert RunStore(tmp_path / "runs").get(run.id)["status"] == "finished"


def test_a_running_record_whose_process_is_gone_reads_interrupted(tmp_path):
    store = RunStore(tmp_path)
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    run = Run(store, kind="complete").start()
    rec = store.read(run.id)
    rec["pid"] = proc.pid
    store.update(rec)
    assert store.records()[0]["status"] == "running"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    r = store.records()[0]
    assert r["status"] == "interrupted" and "ended without closing its record" in r["error"]["message"]
    assert settle({"status": "finished"}) == {"status": "finished"}


def test_where_conditions():
    recs = [
        {"id": "a", "status": "finished", "overrides": ["agent=greedy", "+agent_run=x"],
         "config": {"env": {"tol": 1}, "agent": {"_target_": "G"}}, "metrics": {"final_s_com": 0.91, "stable": True}},
        {"id": "b", "status": "failed", "overrides": ["agent=random"], "config": {"env": {"tol": 2}},
         "metrics": {"final_s_com": 0.5, "stable": False}},
    ]

    def ids(*conds):
        return [r["id"] for r in select(recs, [parse_where(c) for c in conds])]

    assert ids("status=failed") == ["b"]
    assert ids("agent=greedy") == ["a"] and ids("agent_run=x") == ["a"]  # short names: the overrides first
    assert ids("env.tol=2") == ["b"] and ids("config.env.tol>=1") == ["a", "b"]
    assert ids("final_s_com>0.9") == ["a"] and ids("metrics.final_s_com<=0.5") == ["b"]
    assert ids("stable=true") == ["a"] and ids("status!=failed") == ["a"]
    assert ids("env.tol=1", "status=finished") == ["a"] and ids("env.tol==1.0") == ["a"]
    for bad in ("status", "=x", "tol>big", ""):
        with pytest.raises(ValueError, match="--where"):
            parse_where(bad)
    with pytest.raises(ValueError, match="no run has the key 'agnet'"):
        select(recs, [parse_where("agnet=greedy")])


def test_compare_and_export(tmp_path):
    store = RunStore(tmp_path)
    a = _run(store, overrides=["trial.category=chair", "method=icp"], config={"trial": {"category": "chair"}, "seed": 0},
             metrics={"success_rate": 1.0, "category": "chair"})
    b = _run(store, overrides=["trial.category=plane", "method=icp", "seed=1"],
             config={"trial": {"category": "plane"}, "seed": 1}, metrics={"success_rate": 0.25, "category": "plane"})
    d = compare(store.get(a.id), store.get(b.id))
    assert d["overrides"] == [{"key": "seed", "a": None, "b": "1"},
                              {"key": "trial.category", "a": "chair", "b": "plane"}]
    assert {c["key"] for c in d["config"]} == {"trial.category", "seed"}
    sr = next(m for m in d["metrics"] if m["key"] == "success_rate")
    assert sr["delta"] == pytest.approx(-0.75) and not sr["same"]
    df = frame(store.records())
    assert list(df["id"]) == [a.id, b.id] and list(df["config.trial.category"]) == ["chair", "plane"]
    assert list(df["metrics.success_rate"]) == [1.0, 0.25] and df.columns[0] == "id"


def test_select_runs_for_a_table(tmp_path):
    store = RunStore(tmp_path / "runs")
    sweep = str(tmp_path / "sweep")

    def job(i, sid, status="finished", experiment="smoke"):
        d = tmp_path / "sweep" / str(i)
        d.mkdir(parents=True, exist_ok=True)
        (d / "metrics.json").write_text(json.dumps({"i": i, "sid": sid}))
        run = _run(store, experiment=experiment, status=status,
                   sweep={"dir": sweep, "id": sid, "job": i, "output_dir": str(d)})
        if status == "finished":
            store.add_artifacts([run.id], {"metrics": str(d / "metrics.json")})
        return run

    old = [job(0, "s1"), job(1, "s1")]
    new = [job(1, "s2"), job(0, "s2"), job(2, "s2", status="failed")]
    sel = select_runs(store, sweep_dir=sweep)  # the latest multirun into that folder, finished jobs, job order
    assert sel.ids == [new[1].id, new[0].id] and os.fspath(sel) == sweep
    assert [name for name, _, _ in sel.jobs()] == ["0", "1"]
    assert select_runs(store, sweep_dir=sweep, sweep_id="s1").ids == [r.id for r in old]
    assert select_runs(store, experiment="smoke").ids == sel.ids
    assert "experiment `smoke`" in sel.what and "revision `" in sel.what
    with pytest.raises(FileNotFoundError, match="no finished runs of experiment `nope`"):
        select_runs(store, experiment="nope")
    with pytest.raises(FileNotFoundError):
        select_runs(store, experiment="smoke", revision="0000000")


def test_a_corrupt_index_is_read_around_and_rebuilt(tmp_path, capsys):
    store = RunStore(tmp_path / "runs")
    runs = [_run(store) for _ in range(2)]
    store.index_path.write_bytes(b"this is not an SQLite database" * 100)
    for p in tmp_path.glob("runs/index.sqlite-*"):
        p.unlink()
    assert [r["id"] for r in store.records()] == [r.id for r in runs]  # from the folders
    assert "reading the run folders instead" in capsys.readouterr().err
    assert store.reindex() == 2 and store.integrity() == "ok" and len(store.records()) == 2
    assert capsys.readouterr().err == ""
