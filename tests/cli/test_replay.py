"""``assemblycomplete replay``: an episode log to a Rerun recording; errors exit 2 and write nothing."""

from __future__ import annotations

import rerun.chunk as rrc
from evaluation.episodes import (  # tests/evaluation/episodes.py (tests/ is on sys.path)
    step_records,
    write_log,
)

from assemblycomplete.cli import replay
from assemblycomplete.cli.main import main


def _log(path, n=4, result=True):
    write_log(path, step_records(n), result=result)
    return path


def _added_per_step(rrd):
    chunks = [c for c in rrc.RrdReader(rrd).stream().to_chunks() if c.entity_path == "/world/added"]
    rows = []
    for c in chunks:
        t = c.to_record_batch().to_pydict()
        rows += list(zip(t["step"], (len(v) for v in t["Boxes3D:centers"])))
    return sorted(rows)


def test_replay_default_output_next_to_the_log(tmp_path, capsys):
    log = _log(tmp_path / "run" / "episode.mcap")
    assert main(["replay", str(log)]) == 0
    out = capsys.readouterr().out
    rrd = tmp_path / "run" / "episode.rrd"
    assert _added_per_step(rrd) == [(0, 1), (1, 2), (2, 3), (3, 4)]
    assert "episode: examples/slab.json -> slab (library), agent greedy, stability lazy" in out
    assert f"log: {log}: 4 steps, with result, complete" in out
    assert f"wrote {rrd}: 3 input bricks, 4 steps (one added brick each), 34 reference cells, final stability scores" in out
    assert f"open it with: rerun {rrd}" in out


def test_replay_a_killed_run(tmp_path, capsys):
    log = _log(tmp_path / "e.mcap", n=5, result=False)
    data = log.read_bytes()
    log.write_bytes(data[: len(data) - 300])  # cut inside the last records, footer gone
    assert main(["replay", str(log), "--rrd", str(tmp_path / "out" / "r.rrd")]) == 0
    out, err = capsys.readouterr()
    assert "cut off (the last complete step is" in out and "the run was cut off; replaying" in err
    rows = _added_per_step(tmp_path / "out" / "r.rrd")
    assert rows == [(i, i + 1) for i in range(len(rows))] and len(rows) >= 4


def test_replay_spawn(tmp_path, capsys, monkeypatch):
    from assemblycomplete.evaluation import rerun_recording as recording

    calls = []
    monkeypatch.setattr(recording, "spawn_viewer", lambda p: calls.append(p))
    log = _log(tmp_path / "e.mcap")
    assert main(["replay", str(log), "--spawn"]) == 0
    assert calls == [tmp_path / "e.rrd"] and "open it with" not in capsys.readouterr().out


def test_errors_exit_2_and_write_nothing(tmp_path, capsys):
    text = tmp_path / "notes.mcap"
    text.write_text("not an mcap file\n")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(_log(tmp_path / "full.mcap").read_bytes()[:30])
    cases = [
        (tmp_path / "missing.mcap", "missing.mcap: no such file"),
        (text, "notes.mcap: not an MCAP file (no MCAP magic at the start)"),
        (cut, "cut.mcap: the episode log is cut off before its /episode record"),
        (tmp_path, "is a directory"),
    ]
    for path, message in cases:
        assert main(["replay", str(path), "--rrd", str(tmp_path / "o.rrd")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err, err
    assert not (tmp_path / "o.rrd").exists() and not list(tmp_path.glob(".o.rrd*"))
    assert main(["replay", str(tmp_path / "full.mcap"), "--rrd", str(tmp_path / "full.mcap")]) == 2
    assert "would overwrite the episode log" in capsys.readouterr().err
    assert replay.__doc__.startswith("``assemblycomplete replay EPISODE.mcap")
