"""A multirun (the Hydra joblib launcher, two loky workers) stopped by Ctrl-C or SIGTERM: one
line, exit 130 / 143, no traceback, its workers (and their resource trackers) gone, its jobs
in progress recorded ``interrupted`` -- not orphaned workers that finish and record
``finished``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from proc_tree import alive as _alive
from proc_tree import descendants as _descendants

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
REPO = Path(__file__).resolve().parents[2]


def _naming(text: str) -> set[int]:
    """Live processes whose command line or environment names ``text`` (the sweep folder)."""
    found = set()
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            blob = Path(f"/proc/{d}/cmdline").read_bytes() + Path(f"/proc/{d}/environ").read_bytes()
        except OSError:
            continue
        if text.encode() in blob and _alive(int(d)):
            found.add(int(d))
    return found - {os.getpid()}


def _records(store: Path) -> list[dict]:
    out = []
    for p in store.glob("**/run.json"):
        try:
            out.append(json.loads(p.read_text()))
        except (OSError, ValueError):  # being written
            pass
    return out


def _start(tmp_path: Path) -> tuple[subprocess.Popen, Path, Path, set[int]]:
    """The smallest multirun through the joblib launcher, once both its jobs run in the
    workers; returns the driver, the store, the sweep folder and the driver's descendants."""
    store, sweep = tmp_path / "runs", tmp_path / "sweep"
    env = dict(os.environ, ASSEMBLYCOMPLETE_RUNS=str(store), MPLBACKEND="Agg")
    # the chair with four features missing, under the lazy stability mode: jobs of several
    # seconds, so both are still running when the signal comes, even where the driver is slow to
    # handle it on a loaded machine (the tiny chair's one-brick jobs could finish first)
    proc = subprocess.Popen([sys.executable, "experiments/complete.py", "experiment=complete_smoke",
                             "hydra.sweeper.params.case=chair_missing_4", "complete.reference=chair",
                             "env.stability=lazy", f"hydra.sweep.dir={sweep}"], cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    running: list[dict] = []
    while time.monotonic() < deadline and proc.poll() is None:
        running = [r for r in _records(store) if r.get("status") == "running"]
        if len(running) == 2:  # both jobs have started in the workers
            break
        time.sleep(0.1)
    if proc.poll() is None and len(running) == 2:
        time.sleep(0.5)
        kids = _descendants(proc.pid)
        if len(kids) >= 2:
            return proc, store, sweep, kids
    _kill(proc)
    pytest.fail("the multirun ended before both its jobs ran in the workers")


def _epoch(iso: str) -> float:
    """Seconds since the epoch of a record's UTC time stamp (``2026-01-02T03:04:05.123456Z``)."""
    import datetime as dt

    return dt.datetime.strptime(iso, "%Y-%m-%dT%H:%M:%S.%fZ").replace(tzinfo=dt.UTC).timestamp()


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def _gone(kids: set[int], sweep: Path) -> bool:
    deadline = time.monotonic() + 5  # give the resource trackers a moment to unlink and end
    while time.monotonic() < deadline and (any(_alive(k) for k in kids) or _naming(str(sweep))):
        time.sleep(0.1)
    return not any(_alive(k) for k in kids) and not _naming(str(sweep))


@pytest.mark.parametrize("sig, group", [(signal.SIGINT, True), (signal.SIGTERM, False)],
                         ids=["ctrl-c", "kill-TERM-driver"])
def test_a_stopped_multirun_stops_its_workers_and_records_its_jobs(tmp_path, sig, group):
    proc, store, sweep, kids = _start(tmp_path)
    try:
        signalled = time.time()
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        exited = time.time()
    finally:
        _kill(proc)
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    lines = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert lines == [f"error: interrupted by {signal.Signals(sig).name}; worker processes stopped, "
                     f"the jobs in progress recorded interrupted"], err
    assert _gone(kids, sweep), "a process of the multirun outlived it"
    records = _records(store)
    assert len(records) == 2
    # a tiny job may have finished while the driver was handling the signal (on a loaded
    # machine that takes a moment); none finishes after the driver is gone (no orphan goes on)
    done = [r for r in records if r["status"] == "finished"]
    assert all(_epoch(r["ended"]) <= exited for r in done), (signalled, exited, done)
    stopped = [r for r in records if r["status"] != "finished"]
    assert stopped and {r["status"] for r in stopped} == {"interrupted"}, [r["status"] for r in records]
    assert all(signal.Signals(sig).name in r["error"]["message"] for r in stopped)
    assert not list(sweep.glob("*.md"))  # no table from a stopped sweep


@pytest.mark.slow
def test_a_killed_multirun_driver_takes_its_workers_along(tmp_path):
    """SIGKILL of the driver (no handler runs): the jobs in the loky workers die with it
    (parent-death signal) instead of finishing orphaned; no leaked-semaphore warning."""
    proc, store, sweep, kids = _start(tmp_path)
    try:
        killed = time.time()
        proc.kill()
        _, err = proc.communicate(timeout=60)  # EOF once every holder of stderr has ended
    finally:
        _kill(proc)
    assert proc.returncode == -signal.SIGKILL
    assert _gone(kids, sweep), "a worker of the killed multirun is left"
    assert "leaked" not in err, err
    time.sleep(3.0)  # an orphaned worker would go on and record its job finished
    statuses = [r["status"] for r in _records(store)]
    assert len(statuses) == 2 and "running" in statuses, statuses
    assert all(_epoch(r["ended"]) < killed + 0.5 for r in _records(store) if r["status"] == "finished")
