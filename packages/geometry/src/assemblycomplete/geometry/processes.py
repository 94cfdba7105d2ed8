"""Worker processes that end with the command that started them.

A command interrupted by ``SIGTERM`` or ``SIGINT`` (Ctrl-C) must not leave worker processes
behind, and its workers must not print tracebacks of their own. The command line
(``assemblycomplete.cli.common.install_signal_watcher``) blocks both signals in its threads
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
  kills the process groups registered with :func:`track_group` (external programs a command
  runs in a session of their own, e.g. a renderer under ``xvfb-run``).
* :func:`available_cpus`: how many CPUs this process may use (for default worker counts).
"""

from __future__ import annotations

import os
import signal
import sys

PR_SET_PDEATHSIG = 1

_GROUPS: set[int] = set()
"""Process groups of external programs in progress (killed by :func:`stop_children`)."""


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
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the parent still stops us
            pass


def stop_children(timeout: float = 5.0) -> int:
    """Kill every live ``multiprocessing`` child (and the resource tracker, whose only task
    would be to warn about the pools' semaphores) and wait up to ``timeout`` seconds for
    them; returns how many children there were."""
    import multiprocessing
    import os
    import time

    for pgid in list(_GROUPS):
        try:
            os.killpg(pgid, signal.SIGKILL)
        except OSError:
            pass
    _GROUPS.clear()
    children = multiprocessing.active_children()
    for p in children:
        try:
            p.kill()
        except (OSError, AttributeError, ValueError):
            pass
    deadline = time.monotonic() + timeout
    for p in children:
        try:
            p.join(max(0.0, deadline - time.monotonic()))
        except (OSError, AttributeError, ValueError, AssertionError):
            pass
    tracker = getattr(sys.modules.get("multiprocessing.resource_tracker"), "_resource_tracker", None)
    pid = getattr(tracker, "_pid", None)
    if pid:
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except (OSError, ChildProcessError):
            pass
    return len(children)


def available_cpus() -> int:
    """CPUs this process may run on (its affinity set where the OS has one; at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)
