"""The main job end to end: outputs, JSON, the re-importable LDraw, bad input, interruption."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import Assembly, Brick, formats
from assemblycomplete.library import find

from assemblycomplete.cli.main import main

REPO = Path(__file__).resolve().parents[2]
KEYS = {"reference", "initial_s_com", "final_s_com", "iou", "bricks_given", "bricks_added", "stable", "max_score",
        "input_stable", "repair", "timed_out", "ended", "time_limit", "seconds", "outputs", "target_source", "fitted",
        "inventory"}


def _run(capsys, *args):
    code = main(["complete", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_incomplete_table_is_completed_stable_and_reimports(tmp_path, capsys):
    """An incomplete table, matched against the whole library, greedy agent, lazy stability, towards
    the paper's target (the matched instance, no evidence stage: every step of the episode
    goes to the outputs; the defaults' quality is the completion benchmark's to measure)."""
    src = find("table_missing_leg_top").path
    code, out, err = _run(capsys, src, "--agent", "greedy", "--stability", "lazy", "--json", "--out", tmp_path / "o",
                          "--jobs", "2", "--target-source", "library", "--", "complete.evidence=[]")
    assert code == 0, err
    res = json.loads(out)
    assert set(res) == KEYS
    assert res["final_s_com"] > res["initial_s_com"] and res["stable"] and res["bricks_added"] > 0
    assert set(res["seconds"]) == {"match", "fit", "target", "episode", "stability", "total"}
    o = tmp_path / "o"
    names = {p.name for p in o.iterdir()}
    assert names == {"completed.ldr", "completed.json", "parts.csv", "wanted.xml", "metrics.json", "before_after.png",
                     "episode.mcap"}
    ldr = formats.load(o / "completed.ldr")
    js = formats.load(o / "completed.json")
    assert [b.pose() for b in ldr] == [b.pose() for b in js]
    text = (o / "completed.ldr").read_text()
    assert text.count("0 STEP") == res["bricks_added"] + 1  # the input as one step, then one per brick
    metrics = json.loads((o / "metrics.json").read_text())
    assert metrics["metrics"]["truth_known"] and metrics["metrics"]["truth_iou"] > metrics["metrics"]["truth_initial_iou"]
    parts = (o / "parts.csv").read_text().splitlines()
    assert parts[0] == "ldraw_part,description,brick,ldraw_colour,colour_name,bricklink_colour,given,added,total"
    assert sum(int(r.split(",")[7]) for r in parts[1:]) == res["bricks_added"]
    assert sum(int(r.split(",")[6]) for r in parts[1:]) == res["bricks_given"]
    from assemblycomplete.evaluation.episode_log import read_episode

    log = read_episode(o / "episode.mcap")
    assert log.complete and len(log.steps) == res["bricks_added"] and log.result["bricks_added"] == res["bricks_added"]


def test_reference_target_and_hydra_overrides(tmp_path, capsys):
    src = REPO / "examples" / "chair_no_backrest.ldr"
    code, out, err = _run(capsys, src, "--reference", "chair", "--stability", "off", "--json", "--no-log",
                          "--out", tmp_path / "a", "--", "env.tol=0", "env.reward=paper")
    assert code == 0, err
    res = json.loads(out)
    assert res["reference"] == "chair" and "episode.mcap" not in res["outputs"]
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert m["config"]["env"]["tol"] == 0 and m["config"]["env"]["reward"] == "paper"
    # a target model in the input's frame: the library's complete chair, taken as it is
    truth = find("chair_missing_1").truth_path
    code, out, err = _run(capsys, src, "--target", truth, "--json", "--no-log", "--out", tmp_path / "b")
    assert code == 0, err
    assert json.loads(out)["final_s_com"] > json.loads(out)["initial_s_com"]


def _far_model(path: Path) -> None:
    formats.save(Assembly((48, 48, 48), [Brick("2x4", 40, 40, 0)]), path)


@pytest.mark.parametrize("case", ["too_large", "empty", "no_overlap", "unknown_reference", "bad_override", "missing",
                                  "bad_seed", "bad_agent_seed"])
def test_bad_input_is_a_clear_error_and_writes_nothing(tmp_path, capsys, case):
    out = tmp_path / "out"
    src = REPO / "examples" / "chair_no_backrest.ldr"
    extra: list = []
    if case == "too_large":
        src = tmp_path / "long.json"
        formats.save(Assembly((80, 4, 2), [Brick("1x8", 8 * i, 0, 0, 1) for i in range(7)]), src)
        expect = "larger than the 48x48x48 workspace"
    elif case == "empty":
        src = tmp_path / "empty.ldr"
        src.write_text("0 nothing here\n")
        expect = "no bricks"
    elif case == "no_overlap":
        far = tmp_path / "far.json"
        _far_model(far)
        extra = ["--target", far]
        expect = "does not overlap the input"
    elif case == "unknown_reference":
        extra = ["--reference", "no_such_object"]
        expect = "no_such_object"
    elif case == "bad_override":
        extra = ["--", "env.tol=-3"]
        expect = "env.tol"
    elif case == "bad_seed":
        extra = ["--", "seed=abc"]
        expect = "seed must be an integer"
    elif case == "bad_agent_seed":
        extra = ["--agent", "random", "--", "agent.seed=abc"]
        expect = "agent.seed='abc': a seed must be an integer"
    else:
        src = tmp_path / "nope.ldr"
        expect = "no such file"
    code, stdout, err = _run(capsys, src, "--out", out, *extra)
    assert code == 2
    assert err.startswith("error: ") and expect in err and "Traceback" not in err
    assert not out.exists()
    if case in ("too_large", "empty", "missing"):
        assert str(src) in err


def test_ctrl_c_leaves_no_half_written_outputs(tmp_path):
    """SIGINT mid-episode: exit 130, no outputs; the episode log, written in the staging folder,
    is kept apart in out/.interrupted/<time>-<pid>/; no staging folder, no lock file."""
    from assemblycomplete.evaluation.episode_log import read_episode

    out = tmp_path / "out"
    src = find("chair_big_half").path
    proc = subprocess.Popen(
        [sys.executable, "-m", "assemblycomplete.cli.main", "complete", str(src), "--reference", "chair_big",
         "--stability", "lazy", "--out", str(out), "--no-progress"],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env={**os.environ, "MPLBACKEND": "Agg"},
    )
    deadline = time.time() + 240
    try:
        while time.time() < deadline:
            logs = list(out.glob(".staging.*/files/episode.mcap"))
            if logs:
                log = logs[0]
                try:
                    if len(read_episode(log).steps) >= 2:
                        break
                except Exception:  # noqa: BLE001 - still being written
                    pass
            if proc.poll() is not None:
                pytest.fail(f"the run ended before it could be interrupted: {proc.stderr.read().decode()[-500:]}")
            time.sleep(0.2)
        else:
            pytest.fail("no step was logged in time")
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    err = proc.stderr.read().decode()
    assert "interrupted by SIGINT" in err and "episode.mcap is kept in" in err
    assert sorted(p.name for p in out.iterdir()) == [".interrupted"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging folder left
    (log,) = out.glob(".interrupted/*/episode.mcap")
    rec = read_episode(log)  # the log keeps every complete step, up to where the signal stopped it
    assert len(rec.steps) >= 2 and rec.result is None
    assert np.all(np.diff([s["index"] for s in rec.steps]) == 1)


def test_an_error_mid_episode_closes_the_log_as_interrupted(tmp_path, monkeypatch):
    """An exception during the episode: no outputs; the log, closed with /result interrupted, is
    kept in o/.interrupted/<time>-<pid>/."""
    from assemblycomplete.evaluation.episode_log import read_episode

    from assemblycomplete.pipeline import run as run_module
    from assemblycomplete.pipeline.hydra_config import compose

    cfg = compose(["experiment=complete", f"complete.input={REPO / 'examples' / 'chair_no_backrest.ldr'}",
                   "complete.reference=chair", "env.stability=off"])
    calls = {"n": 0}
    real = run_module.run_completion

    def failing(cfg, on_start=None, on_step=None, progress=None):
        def step(env, rec):
            on_step(env, rec)
            calls["n"] += 1
            if calls["n"] == 2:
                raise RuntimeError("boom")
        return real(cfg, on_start=on_start, on_step=step)

    monkeypatch.setattr(run_module, "run_completion", failing)
    with pytest.raises(RuntimeError, match="boom"):
        run_module.complete_and_write(cfg, tmp_path / "o")
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [".interrupted"]
    (log,) = (tmp_path / "o").glob(".interrupted/*/episode.mcap")
    rec = read_episode(log)
    assert rec.complete and rec.result["interrupted"] is True and len(rec.steps) == 2


def test_ppo_agent_completes_an_incomplete_house_with_the_committed_checkpoint(tmp_path, capsys):
    """The committed checkpoint (results/checkpoints/ppo_chair/model.zip) as the agent, on a
    category it never saw."""
    assert (REPO / "results" / "checkpoints" / "ppo_chair" / "model.zip").is_file()
    src = find("house_unfinished_roof").path
    code, out, err = _run(capsys, src, "--agent", "ppo", "--reference", "house", "--json", "--no-log",
                          "--out", tmp_path / "o")
    assert code == 0, err
    res = json.loads(out)
    assert res["final_s_com"] > res["initial_s_com"] and res["bricks_added"] > 0
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["metrics"]["agent"] == "ppo"


def test_a_missing_checkpoint_is_a_clear_error(tmp_path, capsys):
    code, _, err = _run(capsys, REPO / "examples" / "chair_no_backrest.ldr", "--agent", "ppo", "--reference", "chair",
                        "--out", tmp_path / "o", "--", f"agent.checkpoint={tmp_path / 'none.zip'}")
    assert code == 2 and "no such checkpoint" in err and not (tmp_path / "o").exists()
