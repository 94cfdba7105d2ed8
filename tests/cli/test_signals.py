"""``SIGTERM`` / ``SIGINT`` stop a command and its worker processes, with no partial outputs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from proc_tree import alive as _alive
from proc_tree import children as _children

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def _wait_for_workers(proc: subprocess.Popen, timeout: float = 60) -> set[int]:
    """The live children of ``proc`` once there are three: the two pool workers and the
    resource tracker that multiprocessing starts beside them."""
    deadline = time.monotonic() + timeout
    workers: set[int] = set()
    while time.monotonic() < deadline and proc.poll() is None:
        workers = {c for c in _children(proc.pid) if _alive(c)}
        if len(workers) >= 3:
            break
        time.sleep(0.1)
    if proc.poll() is not None:  # say why: the command's own last words
        pytest.fail(f"the match ended (exit {proc.returncode}) before its workers could be seen: "
                    f"{proc.communicate(timeout=10)[1][-3000:]}")
    assert len(workers) >= 3, "the match's workers were not seen"
    return workers


def _all_gone(pids: set[int], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(_alive(w) for w in pids):
        time.sleep(0.1)
    return not any(_alive(w) for w in pids)


@pytest.fixture(scope="module")
def library(match_library) -> tuple[Path, Path]:
    return match_library  # tests/conftest.py


@pytest.mark.parametrize(
    "sig, group, wait",
    [(signal.SIGTERM, False, 1.0), (signal.SIGINT, False, 1.0), (signal.SIGINT, True, 0.0), (signal.SIGINT, True, 2.0)],
    ids=["kill-TERM", "kill-INT", "ctrl-c-while-workers-start", "ctrl-c-while-aligning"],
)
def test_signal_stops_match_and_its_workers(library, tmp_path, sig, group, wait):
    """``kill -TERM``/``kill -INT`` to the command, or a Ctrl-C (SIGINT to the whole process
    group, workers included, also while they are still starting)."""
    lib, query = library
    png = tmp_path / "overlay.png"
    proc = subprocess.Popen(
        [sys.executable, "-m", "assemblycomplete.cli.main", "match", str(query), "--library", str(lib),
         "--jobs", "2", "--png", str(png), "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=group,
    )
    try:
        workers = _wait_for_workers(proc)
        time.sleep(wait)  # 0: the workers are still importing; 1-2 s: they are aligning
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + sig, (proc.returncode, err)
    assert out == ""
    assert err.startswith(f"error: interrupted by {signal.Signals(sig).name}"), err
    assert "Traceback" not in err, err
    assert _all_gone(workers, 10), "worker processes left behind"
    assert list(tmp_path.iterdir()) == []  # no PNG, no temporary file


def test_workers_end_with_a_killed_parent(library, tmp_path):
    """Even SIGKILL (no handler can run) leaves no worker behind: they die with their parent."""
    lib, query = library
    proc = subprocess.Popen(
        [sys.executable, "-m", "assemblycomplete.cli.main", "match", str(query), "--library", str(lib), "--jobs", "2"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    try:
        workers = _wait_for_workers(proc)
        time.sleep(2.0)  # past the workers' initializer
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    # the pool workers die with the parent (PR_SET_PDEATHSIG); the resource tracker ends once its pipe closes
    assert _all_gone(workers, 15), "workers outlived a killed parent"


def test_interrupted_demo_writes_nothing(tmp_path):
    out = tmp_path / "demo"
    proc = subprocess.Popen(
        [sys.executable, "-m", "assemblycomplete.cli.main", "demo", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        deadline = time.monotonic() + 120
        staged: list[Path] = []
        while time.monotonic() < deadline and proc.poll() is None:
            staged = list(out.glob(".staging.*/files"))  # the staging folder is inside OUT
            if staged and any(staged[0].glob("*.json")):  # a stage has finished
                break
            time.sleep(0.1)
        assert proc.poll() is None and staged
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []  # OUT, made by the demo, removed with its staging folder
