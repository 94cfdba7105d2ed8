"""Processes and signals of the command line: SIGHUP like SIGTERM, no process left behind after
SIGKILL (match workers, LeoCAD and its X server), no leaked-semaphore warning, a killed matcher
worker is a clear error, the watcher sees a signal while the main thread is blocked in a
system call, ``--jobs`` capped at the CPUs."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from assemblycomplete.core import processes
from assemblycomplete.library import find
from proc_tree import alive as _alive
from proc_tree import children as _children
from proc_tree import descendants as _descendants

from assemblycomplete.cli.main import main

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc, sets PR_SET_PDEATHSIG")
REPO = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "assemblycomplete.cli.main"]


def _all_gone(pids: set[int], timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(_alive(p) for p in pids):
        time.sleep(0.1)
    return not any(_alive(p) for p in pids)


def _wait(cond, timeout: float = 60.0, proc: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not cond():
        assert proc is None or proc.poll() is None, "the command ended before the moment to signal it"
        time.sleep(0.05)
    assert cond(), "timed out waiting for the moment to signal"


def _workers(pid: int) -> set[int]:
    """The pool workers of ``pid`` (spawned children, not the resource tracker)."""
    out = set()
    for c in _children(pid):
        try:
            cmd = Path(f"/proc/{c}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmd and _alive(c):
            out.add(c)
    return out


@pytest.fixture(scope="module")
def library(match_library) -> tuple[Path, Path]:
    return match_library  # tests/conftest.py


TWO_CPUS = pytest.mark.skipif(processes.available_cpus() < 2, reason="--jobs 2 is capped to one worker on one CPU")


def _match(library, *extra: str, **kw) -> subprocess.Popen:
    lib, query = library
    return subprocess.Popen([*CLI, "match", str(query), "--library", str(lib), "--jobs", "2", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@TWO_CPUS
def test_sighup_stops_match_like_sigterm(library, tmp_path):
    """A closed terminal (SIGHUP): exit 129, the message names SIGHUP, workers and resource
    tracker gone, no PNG, no temporary file."""
    png = tmp_path / "overlay.png"
    proc = _match(library, "--png", str(png))
    try:
        _wait(lambda: len(_workers(proc.pid)) == 2, proc=proc)
        kids = _descendants(proc.pid)
        time.sleep(1.0)
        proc.send_signal(signal.SIGHUP)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 129, err
    assert err == "error: interrupted by SIGHUP; worker processes stopped, outputs left as they were\n"
    assert out == ""
    assert _all_gone(kids, 10), "processes left behind"
    assert list(tmp_path.iterdir()) == []


@TWO_CPUS
def test_sigkill_of_match_leaves_no_process_and_no_semaphore_warning(library):
    """SIGKILL (no handler runs): the pool workers die with their parent and the resource
    tracker unlinks the pool's semaphores without a "leaked semaphore objects" warning."""
    proc = _match(library)
    try:
        _wait(lambda: len(_workers(proc.pid)) == 2, proc=proc)
        time.sleep(1.5)  # past the workers' initializer: they are aligning
        kids = _descendants(proc.pid)
        proc.kill()
        # stderr reaches EOF only once every process holding it (the tracker too) has ended
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    assert "leaked" not in err and "Traceback" not in err, err
    assert _all_gone(kids, 10), "processes outlived a killed parent"


@TWO_CPUS
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["TERM", "KILL"])
def test_a_killed_matcher_worker_is_a_clear_error(library, sig):
    """What an out-of-memory kill looks like: exit 2, one line naming the cause, no traceback,
    no worker left."""
    proc = _match(library)
    try:
        _wait(lambda: len(_workers(proc.pid)) == 2, proc=proc)
        time.sleep(1.5)
        kids = _descendants(proc.pid)
        os.kill(min(_workers(proc.pid)), sig)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 2, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert f"a matcher worker process died (killed by {signal.Signals(sig).name}; out of memory?)" in err
    assert out == ""
    assert _all_gone(kids, 10), "workers left behind"


SITE_HANG = '''
import importlib.abc, importlib.util, os, sys

class _Hang(importlib.abc.MetaPathFinder):
    """After the convert command's module loads, its run() imports NumPy (whose BLAS threads
    start) and blocks opening a FIFO: a main thread stuck in a system call."""
    def find_spec(self, name, path, target=None):
        if name != "assemblycomplete.cli.convert":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        load = spec.loader.exec_module
        def exec_module(module):
            load(module)
            def run(args):
                import numpy
                numpy.ones((64, 64)) @ numpy.ones((64, 64))
                open(os.environ["HANG_FIFO"] + ".ready", "w").close()
                open(os.environ["HANG_FIFO"], "rb").read()
            module.run = run
        spec.loader.exec_module = exec_module
        return spec

sys.meta_path.insert(0, _Hang())
'''


def test_sigterm_ends_a_command_blocked_in_a_system_call(tmp_path):
    """The stop signals are blocked before NumPy starts its BLAS threads, so no thread but the
    watcher can take SIGTERM while the main thread waits in ``open()`` on a FIFO."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(textwrap.dedent(SITE_HANG))
    fifo = tmp_path / "hang.fifo"
    os.mkfifo(fifo)
    src = find("chair_tiny_no_backrest").path
    env = dict(os.environ, PYTHONPATH=str(site), HANG_FIFO=str(fifo), OPENBLAS_NUM_THREADS="4")
    proc = subprocess.Popen([*CLI, "convert", str(src), str(tmp_path / "out.json")], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait(Path(f"{fifo}.ready").exists, proc=proc)
        time.sleep(0.5)  # inside open(), which waits for a writer that never comes
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
            pytest.fail("SIGTERM was ignored by a command blocked in a system call")
    assert proc.returncode == 143, err
    assert err.startswith("error: interrupted by SIGTERM")
    assert not (tmp_path / "out.json").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hang.fifo", "hang.fifo.ready", "site"]


def _stand_ins(tmp_path: Path) -> tuple[dict, Path, Path]:
    """``xvfb-run`` and ``leocad`` stand-ins: xvfb-run starts an "X server" in the background
    (as the real script does: a grandchild of the command, with no parent-death signal) and
    runs leocad, which hangs; each writes its pid."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    xpid, lpid = tmp_path / "x.pid", tmp_path / "l.pid"
    scripts = {"xvfb-run": f'sleep 300 &\necho $! > {xpid}\nshift 3\n"$@"\n',
               "leocad": f'echo $$ > {lpid}.tmp && mv {lpid}.tmp {lpid}\nexec sleep 300\n'}
    for name, body in scripts.items():
        p = bin_dir / name
        p.write_text("#!/bin/sh\n" + body)
        p.chmod(p.stat().st_mode | stat.S_IEXEC)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}", TMPDIR=str(tmp))
    return env, xpid, lpid


@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGKILL], ids=["HUP", "KILL"])
def test_leocad_and_its_x_server_end_with_the_command(tmp_path, sig):
    env, xpid, lpid = _stand_ins(tmp_path)
    out = tmp_path / "out"
    proc = subprocess.Popen([*CLI, "instructions", str(REPO / "examples" / "chair_no_backrest.ldr"), "--out", str(out),
                             "--renderer", "leocad", "--no-progress"], env=env, stderr=subprocess.PIPE, text=True)
    try:
        _wait(lambda: xpid.exists() and lpid.exists() and xpid.read_text().strip() != "", proc=proc)
        pids = {int(xpid.read_text()), int(lpid.read_text())}
        assert all(_alive(p) for p in pids)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert _all_gone(pids, 10), "LeoCAD or its X server outlived the command"
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
        deadline = time.monotonic() + 10  # the guard removes the renderer's scratch folder
        while list((tmp_path / "tmp").iterdir()) and time.monotonic() < deadline:
            time.sleep(0.1)
    else:
        assert proc.returncode == 129 and err.startswith("error: interrupted by SIGHUP"), err
        assert not out.exists()
    assert list((tmp_path / "tmp").iterdir()) == []


@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGKILL], ids=["HUP", "KILL"])
def test_a_stopped_complete_run(tmp_path, sig):
    """SIGHUP: exit 129, the run recorded interrupted by SIGHUP. SIGKILL: no process left, no
    warning from a surviving resource tracker; the record, left running, is read interrupted."""
    from assemblycomplete.evaluation.runs import RunStore

    store = tmp_path / "runs"
    out = tmp_path / "out"
    env = dict(os.environ, ASSEMBLYCOMPLETE_RUNS=str(store))
    proc = subprocess.Popen([*CLI, "complete", str(find("chair_tiny_no_backrest").path), "--reference", "chair_tiny",
                             "--out", str(out), "--no-progress"], env=env, stderr=subprocess.PIPE, text=True)
    try:
        _wait(lambda: any(store.glob("**/run.json")), proc=proc)
        time.sleep(1.0)  # the run is registered as active just after its record is written
        kids = _descendants(proc.pid)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "Traceback" not in err and "leaked" not in err, err
    assert _all_gone(kids, 10), "processes left behind"
    # nothing published: the folder is absent, or (after SIGKILL, which no clean-up survives)
    # holds only the dead run's staging folder and lock, which the next run in it cleans
    assert not out.exists() or all(p.name.startswith(".") for p in out.iterdir()), sorted(out.iterdir())
    (path,) = store.glob("**/run.json")
    record = json.loads(path.read_text())
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
        assert record["status"] == "running"
        assert [r["status"] for r in RunStore(store).records()] == ["interrupted"]  # its process is gone
    else:
        assert proc.returncode == 129, err
        *notes, last = err.splitlines()
        assert last == "error: interrupted by SIGHUP; worker processes stopped, outputs left as they were"
        # a signal that comes while the outputs are staged keeps the cut-off episode log apart, and says where
        assert all(n.startswith(f"note: {out}: this run did not finish; its episode.mcap is kept in ") for n in notes), err
        assert record["status"] == "interrupted" and record["error"]["message"] == "interrupted by SIGHUP"


def test_jobs_beyond_the_cpus_are_capped(library, tmp_path, capsys, monkeypatch):
    """``match --jobs 12`` on a 1-CPU allowance: one line of warning, and no pool of 12 (with
    one job the registrations run in this process: no process pool at all)."""
    import concurrent.futures

    lib, query = library
    monkeypatch.setattr(processes, "available_cpus", lambda: 1)

    def no_pool(*a, **k):
        raise AssertionError(f"a process pool was started: {a} {k}")

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", no_pool)
    code = main(["match", str(query), "--library", str(lib), "--jobs", "12", "--shortlist", "0", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert err == "warning: --jobs 12 is more than the 1 CPU(s) available to this process; using 1\n"
    assert json.loads(out)["best"]["name"] == "chair"
    assert processes.cap_jobs(3, "complete.jobs") == 1
    assert capsys.readouterr().err.startswith("warning: complete.jobs=3 is more than the 1 CPU(s)")
    assert processes.cap_jobs(1, "--jobs") == 1 and capsys.readouterr().err == ""
