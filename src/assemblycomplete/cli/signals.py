"""The stop signals of every entry point: ``SIGTERM``, ``SIGINT`` (Ctrl-C) and ``SIGHUP`` (a
closed terminal) stop the command and everything it started (``docs/architecture.md``,
"Errors and interrupts").

This module imports nothing but the standard library, so an entry point can call
:func:`install_signal_watcher` before it imports NumPy, Open3D or PyTorch: their thread pools
(BLAS, TBB, OpenMP) start at import, and a thread started before the signals are blocked would
keep them unblocked -- the kernel may then hand a ``SIGTERM`` to that thread, where no Python
code ever sees it, and a command blocked in a system call (a FIFO's ``open``) ignores it until
``SIGKILL``. Blocked first, every thread and every child process inherits the block; one
watcher thread takes the signals (``sigwait``), stops the children, removes the temporary files
of writes in progress, marks the runs in progress ``interrupted``, prints one line and exits
with 128 + the signal number (143, 130, 129).
"""

from __future__ import annotations

import atexit
import os
import signal
import sys
import threading

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)

TRACKER_WARNINGS = "ignore:resource_tracker:UserWarning"
"""A ``-W`` filter for the resource trackers of ``multiprocessing`` and loky: after a ``SIGKILL``
of the command they unlink the semaphores it left, and that (their purpose) is not worth a
"leaked semaphore objects" warning on the user's terminal."""

COMMAND_PID_ENV = "ASSEMBLYCOMPLETE_COMMAND_PID"
"""Set by :func:`install_signal_watcher` to the command's pid: a worker it spawns checks that
its parent is still that process (a parent pid of 1 is no proof of death: in a container
without an init process the command itself is pid 1)."""


def _spawned_worker() -> bool:
    """Whether this process is a ``multiprocessing`` worker still starting (importing the
    command's main module before it reads the rest of its start-up data)."""
    mp = sys.modules.get("multiprocessing.process")
    return mp is not None and bool(getattr(mp.current_process(), "_inheriting", False))


if _spawned_worker() and sys.platform.startswith("linux"):
    # a pool worker of the command, importing the command's main module before it reads its
    # start-up data: it dies with the command already now (PR_SET_PDEATHSIG), not only once its
    # initializer runs -- killed meanwhile, the command would leave it printing a traceback
    try:
        import ctypes

        before = os.getppid()
        ctypes.CDLL(None).prctl(1, int(signal.SIGKILL), 0, 0, 0)
        command = os.environ.get(COMMAND_PID_ENV)
        if os.getppid() != before or (command is not None and str(before) != command):
            os._exit(1)  # the command died before the parent-death signal was set
    except (OSError, AttributeError):  # pragma: no cover
        pass
    _PARENT = os.getppid()

    def _orphan_quietly(*exc) -> None:
        """A worker whose start-up data was cut off because the command was killed meanwhile
        (``pickle data was truncated``) ends without a traceback; any other error is printed."""
        import time

        deadline = time.monotonic() + 0.5  # the parent-death signal or the new parent is on its way
        while os.getppid() == _PARENT and time.monotonic() < deadline:
            time.sleep(0.01)
        if os.getppid() != _PARENT:
            os._exit(1)
        sys.__excepthook__(*exc)

    sys.excepthook = _orphan_quietly
_STOPPING = threading.Event()


def wait_if_stopping() -> None:
    """Called by the main thread before it reports an error or exits: while the watcher stops
    the command (its children are being killed, so the main thread may see them fail) it waits
    for the watcher to end the process, so the only message is the watcher's."""
    if _STOPPING.is_set():
        threading.Event().wait()


def install_signal_watcher(message: str = "worker processes stopped, outputs left as they were") -> bool:
    """Block the stop signals in this (main) thread and handle them in one watcher thread.

    ``message``: what follows ``error: interrupted by SIGTERM;``. Call it first thing in
    an entry point, before any import that starts threads (not in library code or tests);
    returns False where it cannot (off the main thread, no ``sigwait``).
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "sigwait"):
        return False
    for s in STOP_SIGNALS:  # fallback where some code unblocks them again in the main thread
        signal.signal(s, lambda signum, frame: _stop(signum, message))
    if TRACKER_WARNINGS not in sys.warnoptions:  # passed on as -W to every Python child
        sys.warnoptions.append(TRACKER_WARNINGS)
    # multiprocessing starts its resource tracker with SIGINT/SIGTERM blocked and then unblocks
    # them in the calling thread; started now, before the block, it never touches the mask again.
    # SIGHUP (the terminal's whole process group) is blocked in it: it must outlive the command
    # to unlink the semaphores of a killed pool.
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGHUP})
    try:
        from multiprocessing import resource_tracker

        resource_tracker.ensure_running()
    except (OSError, ImportError, AttributeError):  # pragma: no cover - platforms without it
        pass
    signal.pthread_sigmask(signal.SIG_BLOCK, set(STOP_SIGNALS))
    os.environ[COMMAND_PID_ENV] = str(os.getpid())  # for the workers it spawns (see above)
    threading.Thread(target=_watch, args=(message,), name="assemblycomplete-signals", daemon=True).start()
    atexit.register(wait_if_stopping)  # a main thread that ends meanwhile leaves the exit to the watcher
    return True


def _watch(message: str) -> None:
    _stop(signal.sigwait(set(STOP_SIGNALS)), message)


def _call(module: str, function: str, *args) -> None:
    """``module.function(*args)`` if that module is loaded (nothing to do otherwise: a command
    interrupted while it still imports has started no workers and written nothing)."""
    fn = getattr(sys.modules.get(module), function, None)
    if fn is not None:
        try:
            fn(*args)
        except Exception:  # the process is exiting: do the other steps
            pass


def _remove_pending() -> None:
    """``core.atomic.remove_pending``, twice: the main thread may still be writing into a
    staging folder while the first pass removes it (its next write fails and it waits, see
    :func:`wait_if_stopping`); the second pass removes what it made meanwhile."""
    import time

    atomic = sys.modules.get("assemblycomplete.core.atomic")
    paths = list(getattr(atomic, "_PENDING", ()))
    _call("assemblycomplete.core.atomic", "remove_pending")
    if not paths:
        return
    time.sleep(0.05)
    import shutil

    for p in paths:
        if os.path.isdir(p) and not os.path.islink(p):
            shutil.rmtree(p, ignore_errors=True)
        elif os.path.lexists(p):
            try:
                os.unlink(p)
            except OSError:
                pass


def _silence_stderr() -> int:
    """Point file descriptor 2 at ``/dev/null`` (what the other threads and the dying children
    would print now -- a pool's "worker died" traceback -- is not the story) and return a copy
    of the real one, for the watcher's own line."""
    try:
        err = os.dup(2)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)
        return err
    except OSError:
        return 2


def _stop(signum: int, message: str = "worker processes stopped, outputs left as they were") -> None:
    _STOPPING.set()
    err = _silence_stderr()
    _call("assemblycomplete.core.processes", "set_notes_fd", err)  # notes of the clean-up still shown
    try:
        name = signal.Signals(signum).name
        _call("assemblycomplete.core.processes", "stop_children")
        _remove_pending()
        # the run in progress is recorded interrupted (docs/tracking.md)
        _call("assemblycomplete.pipeline.tracking", "interrupt_active", f"interrupted by {name}")
        os.write(err, f"error: interrupted by {name}; {message}\n".encode())
    finally:
        os._exit(128 + signum)
