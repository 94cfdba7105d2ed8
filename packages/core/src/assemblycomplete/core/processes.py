"""Worker processes that end with the command that started them.

A command interrupted by ``SIGTERM``, ``SIGINT`` (Ctrl-C) or ``SIGHUP`` must not leave worker
processes behind, and its workers must not print tracebacks of their own. The command line
(``assemblycomplete.cli.signals.install_signal_watcher``) blocks the signals in its threads
(children inherit the block, so a Ctrl-C that reaches the whole process group does nothing
in them) and handles them in one watcher thread, which calls :func:`stop_children`, removes
the temporary files of writes in progress (:func:`~.atomic.remove_pending`) and exits.

* :func:`prepare_worker` is the first call of every worker process's initializer (pass it to
  ``ProcessPoolExecutor(initializer=...)`` or call it from yours): the worker ignores
  ``SIGINT``, accepts ``SIGTERM`` again, and on Linux is killed when the thread that started
  it ends, even by ``SIGKILL`` (``prctl(PR_SET_PDEATHSIG)``; start pools from the main
  thread or a long-lived one).
* :func:`stop_children` kills every live child started through ``multiprocessing`` (process
  pools included) and waits for them; workers hold no state worth a graceful shutdown. It also
  stops the process groups registered with :func:`track_group` (external programs a command
  runs in a session of their own under a :func:`guarded` guard, e.g. a renderer under
  ``xvfb-run``): ``SIGTERM`` to the guard, which kills its program, then ``SIGKILL``.
* :func:`guarded`: an external program run under a guard that kills the program's process
  group when the command ends, even by ``SIGKILL`` (LeoCAD under ``xvfb-run``, whose X server
  is a grandchild no parent-death signal reaches).
* :func:`available_cpus`: how many CPUs this process may use (for default worker counts);
  :func:`cap_jobs` reduces a requested worker count to it (``--jobs``, ``complete.jobs``).
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Iterable

from .errors import AssemblyError

PR_SET_PDEATHSIG = 1

_GROUPS: set[int] = set()
"""Process groups of external programs in progress (killed by :func:`stop_children`)."""


_NOTES_FD = 2
"""Where a note written off the main thread goes (:func:`note`): standard error, or, while a
stop signal is being handled, the copy of it the signal watcher kept (it points the real
descriptor 2 at ``/dev/null`` so the dying threads' and children's messages are not shown)."""


def set_notes_fd(fd: int) -> None:
    """Send the notes of :func:`note` to ``fd`` (the signal watcher's copy of standard error)."""
    global _NOTES_FD
    _NOTES_FD = fd


def notes_redirected() -> bool:
    """Whether :func:`note` writes elsewhere than descriptor 2 (a stop signal is being handled)."""
    return _NOTES_FD != 2


def note(text: str) -> None:
    """One line on standard error that must be seen even while a stop signal is handled (e.g.
    where an interrupted run's episode log was kept); ``os.write``, safe off the main thread."""
    try:
        os.write(_NOTES_FD, (text + "\n").encode(errors="replace"))
    except OSError:
        pass


def track_group(pgid: int, running: bool = True) -> None:
    """Register (or, ``running=False``, forget) the process group of an external program
    started with ``start_new_session=True``, so that :func:`stop_children` kills it too."""
    if running:
        _GROUPS.add(pgid)
    else:
        _GROUPS.discard(pgid)


def prepare_worker() -> None:
    """Signal set-up for a worker process (see the module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            before = os.getppid()
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the parent still stops us
            return
        import multiprocessing

        parent = multiprocessing.parent_process()
        # the parent died before the prctl: the parent pid changed meanwhile, or it had already
        # changed to init's (under a fork server the parent pid is the server's, not the command's)
        if os.getppid() != before or (before == 1 and parent is not None and parent.pid != 1):
            os._exit(1)


def stop_children(timeout: float = 5.0) -> int:
    """Kill every live ``multiprocessing`` child and the registered process groups, and wait
    up to ``timeout`` seconds for the children; returns how many children there were."""
    import multiprocessing
    import os
    import time

    _stop_groups(list(_GROUPS))
    _GROUPS.clear()
    children = multiprocessing.active_children()
    for p in children:  # by pid: a loky worker's process object has no working kill() (its Popen lacks one)
        try:
            if p.pid is not None:
                os.kill(p.pid, signal.SIGKILL)
        except (OSError, AttributeError, ValueError):
            pass
    deadline = time.monotonic() + timeout
    for p in children:
        try:
            p.join(max(0.0, deadline - time.monotonic()))
        except (OSError, AttributeError, ValueError, AssertionError):
            pass
    # a child still being started (its start-up data half written) is not among them yet
    spare = _tracker_pids()
    for pid in _child_pids() - spare - {p.pid for p in children}:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    # the resource trackers are left running: once this process has exited (and with it the last
    # holder of their pipes) they unlink the semaphores the killed pool leaves, then end
    return len(children)


def _stop_groups(groups: list[int], timeout: float = 3.0) -> None:
    """``SIGTERM`` to each group's leader (a :func:`guarded` guard, which kills its program's
    group), up to ``timeout`` seconds for them to end, then ``SIGKILL`` to what is left."""
    import time

    for pgid in groups:
        try:
            os.killpg(pgid, signal.SIGTERM)
        except OSError:
            pass
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(_running(pgid) for pgid in groups):
        time.sleep(0.02)
    for pgid in groups:
        try:
            os.killpg(pgid, signal.SIGKILL)
        except OSError:
            pass


def _running(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, ended but not yet reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rpartition(")")[2].split()[0] != "Z"
    except OSError:
        try:
            os.kill(pid, 0)
        except OSError:
            return False
        return not sys.platform.startswith("linux")


_TRACKERS = ("multiprocessing.resource_tracker", "joblib.externals.loky.backend.resource_tracker")


def _tracker_pids() -> set[int]:
    """The resource trackers this process started (``multiprocessing``'s, loky's)."""
    pids = set()
    for name in _TRACKERS:
        pid = getattr(getattr(sys.modules.get(name), "_resource_tracker", None), "_pid", None)
        if isinstance(pid, int):
            pids.add(pid)
    return pids


def _child_pids() -> set[int]:
    """Every child process of this one (Linux: ``/proc``; elsewhere none)."""
    out: set[int] = set()
    try:
        for tid in os.listdir("/proc/self/task"):
            with open(f"/proc/self/task/{tid}/children") as fh:
                out |= {int(c) for c in fh.read().split()}
    except OSError:
        pass
    return out


class WorkerDied(AssemblyError):
    """A worker process of a pool ended in the middle of the work (killed by a signal, by the
    out-of-memory killer): the command stops with a clear error instead of the pool's
    ``BrokenProcessPool`` traceback (it does not redo the work: what killed one worker would
    likely kill the next)."""


def worker_died(what: str, processes: Iterable) -> WorkerDied:
    """The :class:`WorkerDied` error for the pool whose worker ``processes`` (the
    ``multiprocessing.Process`` objects) broke it: how the first one that failed ended (a
    signal other than the ``SIGTERM`` the pool sends the others when it breaks comes first)."""
    import time

    processes = list(processes)
    deadline = time.monotonic() + 1.0  # the one that broke the pool has ended: read how
    codes: list[int] = []
    while time.monotonic() < deadline and not codes:
        codes = [c for c in (getattr(p, "exitcode", None) for p in processes) if c not in (None, 0)]
        time.sleep(0.02)
    for p in processes:  # the others are killed (one still starting has SIGTERM blocked) and reaped
        try:
            if p.exitcode is None:
                p.kill()
            p.join(5.0)
        except (OSError, AttributeError, ValueError, AssertionError):
            pass
    signals = sorted({-c for c in codes if c < 0}, key=lambda s: s == signal.SIGTERM)
    if signals:
        try:
            how = f"killed by {signal.Signals(signals[0]).name}"
        except ValueError:
            how = f"killed by signal {signals[0]}"
    elif codes:
        how = f"exit status {codes[0]}"
    else:
        how = "ended unexpectedly"
    return WorkerDied(f"{what} died ({how}; out of memory?); the work was stopped, nothing written")


_GUARD = """\
import os, shutil, signal, subprocess, sys, time
parent, scratch, child = int(sys.argv[1]), sys.argv[2], None
def stop(signum, frame):
    if child is not None:
        try:
            os.killpg(child.pid, signal.SIGKILL)
            os.waitpid(child.pid, 0)  # not child.wait(): its lock may be held by the interrupted wait
        except OSError:
            pass
    gone = time.monotonic() + 0.3  # a kernel may signal before it hands us to a new parent
    while os.getppid() == parent and time.monotonic() < gone:
        time.sleep(0.01)
    if scratch and os.getppid() != parent:
        shutil.rmtree(scratch, ignore_errors=True)
    os._exit(128 + signum)
signal.signal(signal.SIGTERM, stop)
if sys.platform.startswith("linux"):
    import ctypes
    ctypes.CDLL(None).prctl(1, int(signal.SIGTERM), 0, 0, 0)
if os.getppid() != parent:
    stop(signal.SIGTERM, None)
child = subprocess.Popen(sys.argv[3:], process_group=0)
signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
code = child.wait()
sys.exit(code if code >= 0 else 128 - code)
"""


def guarded(cmd: list[str], scratch: str | os.PathLike | None = None) -> list[str]:
    """``cmd`` run by a small guard process (start it with ``start_new_session=True`` and
    register its pid with :func:`track_group`). The program runs in a process group of its own,
    and the guard kills that whole group on ``SIGTERM`` and when the thread that started it ends
    -- the command killed by ``SIGKILL`` included (``PR_SET_PDEATHSIG``) -- so the program's own
    children, which no parent-death signal reaches (``xvfb-run``'s X server, LeoCAD), end with
    the command. ``scratch``: a folder the guard removes when the command died first."""
    return [sys.executable, "-I", "-S", "-c", _GUARD, str(os.getpid()), os.fspath(scratch or ""), *cmd]


def cap_jobs(jobs: int, what: str = "--jobs") -> int:
    """``jobs`` worker processes, at most :func:`available_cpus` (more only share the cores and
    multiply the memory): a larger number is reduced, with a one-line warning on stderr."""
    cpus = available_cpus()
    if jobs > cpus:
        given = f"{what} {jobs}" if what.startswith("-") else f"{what}={jobs}"
        print(f"warning: {given} is more than the {cpus} CPU(s) available to this process; using {cpus}",
              file=sys.stderr)
        return cpus
    return jobs


def available_cpus() -> int:
    """CPUs this process may run on (its affinity set where the OS has one; at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)
