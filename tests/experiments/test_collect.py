"""experiments/collect.py: the thin shim over the evaluation package's table builder
(command line and Hydra callback); the tables themselves are tested in tests/evaluation."""

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "experiments"))

import collect  # noqa: E402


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
