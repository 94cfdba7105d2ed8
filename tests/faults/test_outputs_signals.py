"""Outputs all or none when ``complete`` is stopped by a signal mid-episode: SIGTERM leaves an
earlier completion byte for byte as it was and keeps the new run's log apart; SIGKILL leaves a
staging folder that the next run in the folder cleans.

See ``assemblycomplete.core.staging`` and docs/architecture.md ("Errors and interrupts").
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.core import staging

from assemblycomplete.cli.main import main

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "chair_no_backrest.ldr"
HIDDEN = (staging.LOCK_NAME, staging.STAGING_PREFIX, staging.INTERRUPTED)


def snapshot(folder: Path, hidden: bool = False) -> dict[str, bytes | None]:
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*")) if hidden or not str(p.relative_to(folder)).startswith(HIDDEN)}


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("finished") / "out"
    assert main(["complete", str(EXAMPLE), "--out", str(out), "--reference", "chair", "--no-progress",
                 "--", "env.stability=off"]) == 0
    return out


SLOW_STEPS = """
import sys, time
from assemblycomplete.pipeline import run
real = run.run_completion
def slow(cfg, on_start=None, on_step=None, progress=None):
    def step(env, rec):
        on_step(env, rec)
        time.sleep(0.6)  # room to send the signal mid-episode
    return real(cfg, on_start=on_start, on_step=step, progress=progress)
run.run_completion = slow
from assemblycomplete.cli.main import console
sys.argv[0] = "assemblycomplete"
console()
"""


def start_long_run(out: Path) -> subprocess.Popen:
    """The console command ``complete`` (signal watcher and all), each episode step slowed down."""
    return subprocess.Popen(
        [sys.executable, "-c", SLOW_STEPS, "complete", str(EXAMPLE), "--reference", "chair", "--out", str(out),
         "--no-progress", "--", "env.stability=off"],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )


def wait_for_steps(proc: subprocess.Popen, out: Path, steps: int) -> Path:
    """Wait until the run's staged episode log holds ``steps`` steps; returns the staging folder."""
    from assemblycomplete.evaluation.episode_log import read_episode

    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        for log in out.glob(f"{staging.STAGING_PREFIX}*/files/episode.mcap"):
            try:
                if len(read_episode(log).steps) >= steps:
                    return log.parents[1]
            except Exception:  # noqa: BLE001 - still being written
                pass
        if proc.poll() is not None:
            pytest.fail(f"the run ended before it could be stopped: {proc.stderr.read()[-800:]}")
        time.sleep(0.1)
    pytest.fail("no step was logged in time")


def kept_log(out: Path):
    from assemblycomplete.evaluation.episode_log import read_episode

    (log,) = out.glob(f"{staging.INTERRUPTED}/*/episode.mcap")
    rec = read_episode(log)
    assert len(rec.steps) >= 2 and rec.result is None
    assert np.all(np.diff([s["index"] for s in rec.steps]) == 1)
    return log


def test_sigterm_keeps_the_earlier_completion_and_its_log(finished, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(finished, out)
    before = snapshot(out)
    proc = start_long_run(out)
    try:
        wait_for_steps(proc, out, 2)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    assert "interrupted by SIGTERM" in err and "outputs left as they were" in err and "Traceback" not in err
    assert snapshot(out) == before  # completed.ldr, metrics.json and the old episode.mcap unchanged
    log = kept_log(out)  # the cut-off log is readable, apart from the outputs
    assert f"kept in {log.parent}" in err
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [staging.INTERRUPTED]


@pytest.mark.slow  # the same cleaning without a real kill: test_outputs_publish.py, "dead run"
def test_what_a_killed_run_left_is_cleaned_by_the_next_run(finished, tmp_path, capsys):
    out = tmp_path / "out"
    shutil.copytree(finished, out)
    before = snapshot(out)
    proc = start_long_run(out)
    try:
        stage = wait_for_steps(proc, out, 2)
        proc.kill()
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert stage.is_dir() and stage.name.startswith(f"{staging.STAGING_PREFIX}{proc.pid}.")
    assert snapshot(out) == before  # SIGKILL: nothing published either
    code = main(["complete", str(EXAMPLE), "--out", str(out), "--reference", "chair", "--no-progress",
                 "--", "env.stability=off"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert f"removed the staging folder of an earlier run (pid {proc.pid}) that did not finish" in err
    assert not list(out.glob(f"{staging.STAGING_PREFIX}*")) and not (out / staging.LOCK_NAME).exists()
    after = snapshot(out)
    assert set(after) == set(before)  # every output present, nothing mixed in
    kept = kept_log(out)  # the killed run's log, moved apart
    assert kept.parent.name.endswith(f"-{proc.pid}")
