"""src/assemblycomplete/protocols/collect.py: the thin shim over the evaluation package's table builder
(command line and Hydra callback); the tables themselves are tested in tests/evaluation."""

import json
from types import SimpleNamespace

import pytest

from assemblycomplete.protocols import collect  # noqa: E402


def _job(root, n, **m):
    d = root / str(n)
    d.mkdir(parents=True)
    (d / "metrics.json").write_text(json.dumps(m))


def _table2_jobs(root):
    for i, (cat, meth, rate) in enumerate([("plane", "icp", 0.1), ("chair", "ransac_icp", 1.0)]):
        _job(root, i, category=cat, method=meth, trials=20, success_rate=rate, mean_iou=0.5, seconds=3.0)


def test_command_line(tmp_path, capsys):
    _table2_jobs(tmp_path / "sweep")
    out = tmp_path / "tables" / "t2"
    assert collect.main([str(tmp_path / "sweep"), "--out", str(out), "--command", "python x.py"]) == 0
    md = out.with_suffix(".md").read_text()
    assert "| Chair | - | 100 % / **100 %** |" in md and "python x.py" in md and "Provenance: revision" in md
    assert out.with_suffix(".csv").read_text().startswith("object,method,")
    assert f"wrote {out}.csv and {out}.md" in capsys.readouterr().out


def test_callback_writes_at_the_end_of_the_multirun(tmp_path, capsys):
    sweep = tmp_path / "sweep"
    _table2_jobs(sweep)
    cb = collect.CollectCallback(name="table2", out=None, command="cmd")
    cfg = SimpleNamespace(hydra=SimpleNamespace(sweep=SimpleNamespace(dir=str(sweep))))
    cb.on_multirun_start(cfg)
    cb.on_multirun_end(cfg)
    assert (sweep / "table2.md").read_text().startswith("# Table 2")
    assert "| Plane | 10 % / **0 %** | - |" in capsys.readouterr().out


def test_errors(tmp_path, capsys):
    assert collect.main([str(tmp_path)]) == 2
    assert "no */metrics.json" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown table"):
        collect.CollectCallback(name="nope")
    with pytest.raises(SystemExit):
        collect.main([str(tmp_path), "--table", "nope"])


def test_callback_builds_from_the_run_store_and_names_the_runs(tmp_path, capsys, monkeypatch):
    from assemblycomplete.evaluation.runs import Run, RunStore

    sweep = tmp_path / "sweep"
    _table2_jobs(sweep)
    store = RunStore(tmp_path / "runs")
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(store.root))
    monkeypatch.setenv("ASSEMBLYCOMPLETE_SWEEP_ID", "sweep-a")
    ids = []
    for i in range(2):  # job 1 is the only one the store knows as finished: the table has its row only
        run = Run(store, kind="align", experiment="smoke",
                  sweep={"dir": str(sweep), "id": "sweep-a", "job": i, "output_dir": str(sweep / str(i))}).start()
        if i == 0:
            run.fail(ValueError("boom"))
        else:
            run.finish(artifacts={"metrics": sweep / str(i) / "metrics.json"})
        ids.append(run.id)
    cb = collect.CollectCallback(name="table2", out=None, command="cmd")
    cfg = SimpleNamespace(hydra=SimpleNamespace(sweep=SimpleNamespace(dir=str(sweep))))
    cb.on_multirun_start(cfg)
    cb.on_multirun_end(cfg)
    md = (sweep / "table2.md").read_text()
    assert "| Chair |" in md and "| Plane |" not in md
    assert "Runs (1; from the run store: experiment `smoke`" in md and ids[1] in md and ids[0] not in md
    assert store.get(ids[1])["artifacts"]["table:table2.md"] == str(sweep / "table2.md")
    capsys.readouterr()
    # a sweep the store knows, none of whose jobs finished, is an error (not a table of its folders)
    store.delete([ids[1]])
    with pytest.raises(FileNotFoundError, match="no finished runs"):
        collect.sweep_source(str(sweep), store)
    # a sweep the store does not know at all (made before it) is read from its folders, with a warning
    assert collect.sweep_source(str(tmp_path / "old"), store) == str(tmp_path / "old")
    assert "names no runs" in capsys.readouterr().err
