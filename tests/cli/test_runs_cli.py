"""Every run recorded: ``complete`` and a joblib multirun (one job failing) in the run store,
``assemblycomplete runs list|show|compare|export|prune|reindex`` on them, the table built from
the store naming its runs, interrupted runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from assemblycomplete.evaluation.runs import Run, RunStore

from assemblycomplete.cli.main import main

REPO = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "assemblycomplete.cli.main"]


def _env(store: Path) -> dict[str, str]:
    return dict(os.environ, MPLBACKEND="Agg", ASSEMBLYCOMPLETE_RUNS=str(store))


def _cli(args, store, capsys):
    rc = main([*args, "--store", str(store)] if args[0] == "runs" else args)
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """``complete`` on the bundled example, then a 4-job joblib multirun of the alignment smoke
    preset whose fourth job raises (an unknown object)."""
    root = tmp_path_factory.mktemp("runs-cli")
    store, sweep = root / "store", root / "sweep"
    env = _env(store)
    done = subprocess.run([*CLI, "complete", str(REPO / "examples" / "chair_no_backrest.ldr"), "--reference", "chair",
                           "--stability", "off", "--out", str(root / "out"), "--no-progress"],
                          cwd=root, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    sweep_run = subprocess.run(
        [sys.executable, str(REPO / "experiments" / "align.py"), "experiment=smoke",
         "trial.category=chair,plane,house,no_such_object", f"hydra.sweep.dir={sweep}", "hydra.launcher.n_jobs=2"],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=400)
    return {"root": root, "store": store, "sweep": sweep, "out": root / "out", "multirun": sweep_run}


def test_complete_and_a_multirun_are_listed_with_configs_revisions_statuses_metrics(recorded, capsys):
    mr = recorded["multirun"]
    # the failing job is recorded and the sweep goes on; the multirun's exit status says a job failed
    assert mr.returncode == 1, mr.stdout[-2000:] + mr.stderr[-2000:]
    assert "3 of 4 jobs finished" in mr.stdout and "failed" in mr.stderr and "no_such_object" in mr.stderr
    rc, out, _ = _cli(["runs", "list", "--json"], recorded["store"], capsys)
    assert rc == 0
    runs = json.loads(out)
    assert len(runs) == 5
    complete, jobs = runs[0], runs[1:]
    assert complete["kind"] == "complete" and complete["experiment"] == "complete" and complete["status"] == "finished"
    assert complete["config"]["complete"]["reference"] == "chair" and complete["config"]["env"]["stability"] == "off"
    assert complete["metrics"]["final_s_com"] >= complete["metrics"]["initial_s_com"] > 0.5
    assert complete["artifacts"]["episode.mcap"] == str(recorded["out"] / "episode.mcap")
    assert Path(complete["artifacts"]["episode.mcap"]).is_file()
    assert complete["command"][1:3] == ["complete", str(REPO / "examples" / "chair_no_backrest.ldr")]
    by_cat = {j["config"]["trial"]["category"]: j for j in jobs}
    assert set(by_cat) == {"chair", "plane", "house", "no_such_object"}
    for r in runs:
        assert len(r["revision"]) == 40 and isinstance(r["dirty"], bool) and r["provenance"]["lock"]
        assert r["machine"]["cpus"] >= 1 and r["started"] <= r["ended"]
    for cat in ("chair", "plane", "house"):
        j = by_cat[cat]
        assert j["status"] == "finished" and j["experiment"] == "smoke" and j["kind"] == "align"
        assert j["metrics"]["trials"] == 1 and 0 <= j["metrics"]["success_rate"] <= 1 and j["metrics"]["category"] == cat
        assert f"trial.category={cat}" in j["overrides"]
        assert j["sweep"]["dir"] == str(recorded["sweep"]) and Path(j["artifacts"]["metrics"]).is_file()
    bad = by_cat["no_such_object"]
    assert bad["status"] == "failed" and "no_such_object" in bad["error"]["message"]
    assert bad["error"]["type"] and "Traceback" in bad["error"]["traceback"] and bad["metrics"] == {}
    # the text listing says the same, and names the failure
    rc, out, _ = _cli(["runs", "list"], recorded["store"], capsys)
    assert rc == 0 and len(out.splitlines()) == 1 + 5 + 1 and f"{bad['id']}: failed: " in out


def test_the_table_of_the_sweep_names_the_runs_it_was_built_from(recorded, capsys):
    md = (recorded["sweep"] / "table2.md").read_text()
    rc, out, _ = _cli(["runs", "list", "--json", "--experiment", "smoke", "--status", "finished"], recorded["store"],
                      capsys)
    finished = json.loads(out)
    assert len(finished) == 3
    line = next(ln for ln in md.splitlines() if ln.startswith("Runs (3; from the run store"))
    assert all(f"`{r['id']}`" in line for r in finished)
    assert "| Chair |" in md and "| Plane |" in md and "| House |" in md
    for r in finished:  # and each run's record lists the table
        assert r["artifacts"]["table:table2.md"] == str(recorded["sweep"] / "table2.md")
    # the same table again from the store, by experiment name
    out_path = recorded["root"] / "again"
    proc = subprocess.run([sys.executable, str(REPO / "experiments" / "collect.py"), "--experiment", "smoke",
                           "--out", str(out_path)], cwd=REPO, env=_env(recorded["store"]), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    again = out_path.with_suffix(".md").read_text()
    assert line in again
    assert [ln for ln in again.splitlines() if ln.startswith("|")] == [ln for ln in md.splitlines() if ln.startswith("|")]


def test_compare_two_jobs_shows_the_overrides_that_differ(recorded, capsys):
    runs = json.loads(_cli(["runs", "list", "--json", "--where", "status=finished", "--experiment", "smoke"],
                           recorded["store"], capsys)[1])
    a, b = runs[0], runs[1]
    rc, out, _ = _cli(["runs", "compare", a["id"], b["id"], "--json"], recorded["store"], capsys)
    assert rc == 0
    diff = json.loads(out)
    assert diff["overrides"] == [{"key": "trial.category", "a": a["config"]["trial"]["category"],
                                  "b": b["config"]["trial"]["category"]}]
    assert [c["key"] for c in diff["config"]] == ["trial.category"]
    assert any(m["key"] == "mean_iou" for m in diff["metrics"])
    rc, out, _ = _cli(["runs", "compare", a["id"][:18], b["id"]], recorded["store"], capsys)
    assert rc == 0 and "overrides that differ:" in out and "trial.category" in out and "B - A" in out


def test_show_where_and_export(recorded, capsys, tmp_path):
    store = recorded["store"]
    rc, out, _ = _cli(["runs", "list", "--json", "--where", "trial.category=plane"], store, capsys)
    (plane,) = json.loads(out)
    rc, out, _ = _cli(["runs", "show", plane["id"]], store, capsys)
    assert rc == 0 and f"run {plane['id']}: align (smoke), finished" in out and "success_rate = " in out
    rc, out, _ = _cli(["runs", "show", plane["id"], "--json"], store, capsys)
    assert json.loads(out) == plane
    rc, out, _ = _cli(["runs", "list", "--json", "--where", "metrics.trials>=1", "--where", "kind=align"], store, capsys)
    assert len(json.loads(out)) == 3
    csv = tmp_path / "runs.csv"
    rc, out, _ = _cli(["runs", "export", "--csv", str(csv)], store, capsys)
    assert rc == 0 and "5 runs" in out
    df = pd.read_csv(csv)
    assert len(df) == 5 and {"id", "status", "revision", "config.trial.category", "metrics.success_rate",
                             "metrics.final_s_com", "error"} <= set(df.columns)
    assert sorted(df["status"]) == ["failed", "finished", "finished", "finished", "finished"]


@pytest.mark.parametrize("args, message", [
    (["runs", "show", "nope"], "no run 'nope' in the run store"),
    (["runs", "compare", "2", "nope"], "runs"),
    (["runs", "list", "--where", "status"], "--where 'status': expected KEY=VALUE"),
    (["runs", "list", "--where", "agnet=greedy"], "no run has the key 'agnet'"),
    (["runs", "list", "--where", "metrics.trials>many"], "compares numbers"),
    (["runs", "prune"], "--failed and/or --interrupted"),
    (["runs", "export", "--csv", "/no/such/folder/x.csv"], "/no/such/folder/x.csv"),
])
def test_clear_errors(recorded, capsys, args, message):
    rc, _, err = _cli(args, recorded["store"], capsys)
    assert rc == 2 and err.startswith("error: ") and message in err and "Traceback" not in err
    rc = main(["runs", "list", "--store", str(recorded["root"] / "missing")])
    assert rc == 2 and "no such folder" in capsys.readouterr().err


def test_reindex_gives_back_the_same_listing_and_prune_removes_failed(recorded, capsys, tmp_path):
    import shutil

    store = tmp_path / "store"
    shutil.copytree(recorded["store"], store)
    before = _cli(["runs", "list", "--json"], store, capsys)[1]
    for p in store.glob("index.sqlite*"):
        p.unlink()
    rc, out, _ = _cli(["runs", "reindex"], store, capsys)
    assert rc == 0 and "indexed 5 runs" in out
    assert _cli(["runs", "list", "--json"], store, capsys)[1] == before
    rc, out, _ = _cli(["runs", "prune", "--failed", "--dry-run"], store, capsys)
    assert "would remove 1 runs" in out and len(json.loads(_cli(["runs", "list", "--json"], store, capsys)[1])) == 5
    rc, out, _ = _cli(["runs", "prune", "--failed"], store, capsys)
    assert rc == 0 and "removed 1 runs" in out
    left = json.loads(_cli(["runs", "list", "--json"], store, capsys)[1])
    assert len(left) == 4 and all(r["status"] == "finished" for r in left)


def test_export_mlflow_needs_mlflow(recorded, capsys, tmp_path):
    try:
        import mlflow  # noqa: F401
    except ImportError:
        rc, _, err = _cli(["runs", "export", "--mlflow"], recorded["store"], capsys)
        assert rc == 2 and "mlflow is not installed" in err
        return
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    rc, out, _ = _cli(["runs", "export", "--mlflow", "--tracking-uri", uri], recorded["store"], capsys)
    assert rc == 0 and "mirrored 5 runs" in out
    rc, out, _ = _cli(["runs", "export", "--mlflow", "--tracking-uri", uri], recorded["store"], capsys)
    assert "mirrored 0 runs into MLflow (5 already there)" in out
    client = mlflow.tracking.MlflowClient(tracking_uri=uri)
    exp = client.get_experiment_by_name("assemblycomplete/smoke")
    found = client.search_runs([exp.experiment_id])
    assert len(found) == 4 and {r.info.status for r in found} == {"FINISHED", "FAILED"}
    assert all("success_rate" in r.data.metrics for r in found if r.info.status == "FINISHED")
    assert {r.data.params["trial.category"] for r in found} == {"chair", "plane", "house", "no_such_object"}


def _wait_running(store: RunStore, timeout: float = 60) -> dict:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        running = [r for r in store.records() if r["status"] == "running"]
        if running:
            return running[0]
        time.sleep(0.1)
    raise AssertionError("no run started")


def test_a_signal_marks_the_cli_run_interrupted(tmp_path):
    store = tmp_path / "store"
    proc = subprocess.Popen([*CLI, "complete", str(REPO / "examples" / "chair_no_backrest.ldr"), "--out",
                             str(tmp_path / "out"), "--no-progress", "--jobs", "1"],
                            cwd=tmp_path, env=_env(store), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        run = _wait_running(RunStore(store))
        time.sleep(0.5)  # (inside the match of the whole library: tens of seconds)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 143, err
    r = RunStore(store).get(run["id"])
    assert r["status"] == "interrupted" and r["error"]["message"] == "interrupted by SIGTERM" and r["ended"]
    assert not (tmp_path / "out").exists()


def test_tracked_runs_end_interrupted_or_failed(tmp_path):
    from assemblycomplete.pipeline.tracking import current_run, tracked

    store = RunStore(tmp_path)
    with pytest.raises(KeyboardInterrupt), tracked("bench", cfg={"benchmark": "x"}, store=store) as run:
        assert current_run() is run
        raise KeyboardInterrupt
    assert current_run() is None and store.get(run.id)["status"] == "interrupted"
    with pytest.raises(ValueError), tracked("bench", store=store) as run:
        raise ValueError("bad figure")
    assert store.get(run.id)["status"] == "failed" and store.get(run.id)["error"]["message"] == "bad figure"
    assert isinstance(run, Run)


def test_a_replayed_recording_joins_the_artifacts_of_its_run(recorded, capsys, tmp_path, monkeypatch):
    import shutil

    store = tmp_path / "store"
    shutil.copytree(recorded["store"], store)
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(store))
    rrd = tmp_path / "episode.rrd"
    assert main(["replay", str(recorded["out"] / "episode.mcap"), "--rrd", str(rrd)]) == 0
    (complete,) = [r for r in RunStore(store).records() if r["kind"] == "complete"]
    assert f"added {rrd} to the artifacts of run {complete['id']}" in capsys.readouterr().out
    assert complete["artifacts"]["episode.rrd"] == str(rrd) and rrd.is_file()


def test_sigterm_marks_an_experiment_job_interrupted(tmp_path):
    store = tmp_path / "store"
    proc = subprocess.Popen([sys.executable, str(REPO / "experiments" / "align.py"), "trial.count=500",
                             "trial.category=chair", "method=ransac_icp", f"hydra.run.dir={tmp_path / 'job'}"],
                            cwd=REPO, env=_env(store), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        run = _wait_running(RunStore(store))
        time.sleep(1.0)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err[-2000:]  # the signal watcher's exit, as for a command
    assert err.endswith("error: interrupted by SIGTERM; worker processes stopped, the jobs in progress recorded "
                        "interrupted\n"), err[-2000:]
    r = RunStore(store).get(run["id"])
    assert r["status"] == "interrupted" and r["error"]["type"] == "Interrupted" and r["kind"] == "align"
    assert r["error"]["message"] == "interrupted by SIGTERM" and r["ended"]


def test_a_benchmark_is_a_run_with_its_figures(tmp_path, capsys, monkeypatch):
    import types

    from assemblycomplete.cli import bench

    def figures(seed=0, repeats=3):
        return {"fast_seconds": 0.01, "reference_seconds": 0.5, "ratio": 50.0, "same_answer": True, "seed": seed}

    monkeypatch.setattr(bench, "importlib", types.SimpleNamespace(
        import_module=lambda name: types.SimpleNamespace(run=figures, run_masks=figures)))
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(tmp_path / "store"))
    assert main(["bench", "similarity", "--seed", "3", "--json"]) == 0
    capsys.readouterr()
    (r,) = RunStore(tmp_path / "store").records()
    assert r["kind"] == "bench" and r["experiment"] == "bench/similarity" and r["status"] == "finished"
    assert r["config"] == {"benchmark": "similarity", "seed": 3} and r["metrics"]["ratio"] == 50.0
