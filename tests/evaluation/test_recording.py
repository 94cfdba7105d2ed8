"""Rerun recordings from an episode log: read the .rrd back and check what each step shows."""

from __future__ import annotations

import numpy as np
import pytest
import rerun.chunk as rrc
from assemblycomplete.evaluation import rerun_recording as recording
from assemblycomplete.evaluation.boxes import score_rgba, type_rgba
from assemblycomplete.evaluation.episode_log import read_episode
from assemblycomplete.evaluation.rerun_recording import GAP, record_episode

from .episodes import INPUT_BRICKS, result_record, step_records, write_log


def _log(tmp_path, steps, result=True, stability_mode="lazy"):
    write_log(tmp_path / "e.mcap", steps, result=result, stability_mode=stability_mode)
    return read_episode(tmp_path / "e.mcap")


def read_rrd(path):
    """entity path -> list of (step or None, record batch row as a dict of columns)."""
    out: dict[str, list] = {}
    for chunk in rrc.RrdReader(path).stream().to_chunks():
        table = chunk.to_record_batch().to_pydict()
        steps = table.get("step", [None] * chunk.num_rows)
        for r in range(chunk.num_rows):
            out.setdefault(chunk.entity_path, []).append((steps[r], {k: v[r] for k, v in table.items()}))
    for rows in out.values():
        rows.sort(key=lambda t: -1 if t[0] is None else t[0])
    return out


def test_bricks_per_step_and_scalars(tmp_path):
    steps = step_records()
    log = _log(tmp_path, steps)
    summary = record_episode(log, tmp_path / "e.rrd")
    assert (summary.steps, summary.input_bricks, summary.reference_cells) == (6, 3, 34)
    assert summary.stability_scores
    data = read_rrd(tmp_path / "e.rrd")
    added = data["/world/added"]
    assert [s for s, _ in added] == list(range(6))
    assert [len(row["Boxes3D:centers"]) for _, row in added] == [1, 2, 3, 4, 5, 6]  # bricks per step
    last = added[-1][1]
    # centres in stud pitches (z: 9.6 / 7.8 per layer), half sizes GAP smaller than the brick
    for brick, centre, half in zip(log.added_bricks, last["Boxes3D:centers"], last["Boxes3D:half_sizes"]):
        sx, sy = brick.footprint
        h = 9.6 / 7.8
        assert centre == pytest.approx([brick.x + sx / 2, brick.y + sy / 2, (brick.z + 0.5) * h], abs=1e-5)
        assert half == pytest.approx([sx / 2 - GAP, sy / 2 - GAP, h / 2 - GAP], abs=1e-5)
    rgba = np.rint(type_rgba(log.added_bricks) * 255).astype(np.uint32)
    packed = (rgba[:, 0] << 24) | (rgba[:, 1] << 16) | (rgba[:, 2] << 8) | rgba[:, 3]
    assert last["Boxes3D:colors"] == packed.tolist()
    (static, inp), = data["/world/input"]
    assert static is None and len(inp["Boxes3D:centers"]) == len(INPUT_BRICKS)
    (_, ref), = data["/world/reference"]
    assert len(ref["Boxes3D:centers"]) == 34
    assert all(c & 0xFF == recording.REFERENCE_RGBA[3] for c in ref["Boxes3D:colors"])  # translucent
    s_com = [row["Scalars:scalars"][0] for _, row in data["/plots/similarity/s_com"]]
    reward = [row["Scalars:scalars"][0] for _, row in data["/plots/reward"]]
    assert s_com == pytest.approx([s["s_com"] for s in steps]) and reward == pytest.approx([s["reward"] for s in steps])
    assert len(data["/plots/stability_max_score"]) == 6 and len(data["/plots/similarity/overlap"]) == 6
    (_, final), = data["/stability/final"]
    scores = result_record(steps)["stability"]["scores"]
    rgba = np.rint(score_rgba(scores) * 255).astype(np.uint32)
    assert final["Boxes3D:colors"] == ((rgba[:, 0] << 24) | (rgba[:, 1] << 16) | (rgba[:, 2] << 8) | rgba[:, 3]).tolist()
    assert len(final["Boxes3D:centers"]) == 9
    assert "/episode" in data and "/world" in data
    # the blueprint travels with the recording
    assert rrc.RrdReader(tmp_path / "e.rrd").blueprints()


def test_a_cut_log_without_result_or_stability(tmp_path):
    log = _log(tmp_path, step_records(2), result=False, stability_mode="off")
    summary = record_episode(log, tmp_path / "cut.rrd")
    assert not summary.stability_scores and summary.steps == 2
    data = read_rrd(tmp_path / "cut.rrd")
    assert [len(r["Boxes3D:centers"]) for _, r in data["/world/added"]] == [1, 2]
    assert "/stability/final" not in data


def test_atomic_and_spawn(tmp_path, monkeypatch):
    log = _log(tmp_path, step_records(1))
    out = tmp_path / "x.rrd"

    def broken(*a, **k):
        raise RuntimeError("boom")

    with monkeypatch.context() as m:
        m.setattr(recording, "_log_episode", broken)
        with pytest.raises(RuntimeError, match="boom"):
            record_episode(log, out)
    assert list(tmp_path.glob("*.rrd")) == [] and list(tmp_path.glob(".x.rrd*")) == []
    calls = []
    monkeypatch.setattr(recording.subprocess, "Popen", lambda argv, **kw: calls.append(argv))
    monkeypatch.setattr(recording, "_viewer_executable", lambda: "/usr/bin/rerun-viewer")
    record_episode(log, out, spawn=True)
    assert calls == [["/usr/bin/rerun-viewer", str(out)]] and out.exists()
