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

import os
import signal
import sys
import threading
from collections.abc import Callable

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)

TRACKER_WARNINGS = "ignore:resource_tracker:UserWarning"
"""A ``-W`` filter for the resource trackers of ``multiprocessing`` and loky: after a ``SIGKILL``
of the command they unlink the semaphores it left, and that (their purpose) is not worth a
"leaked semaphore objects" warning on the user's terminal."""

_ON_STOP: list[Callable[[str], None]] = []


def install_signal_watcher(on_stop: Callable[[str], None] | None = None,
                           message: str = "worker processes stopped, nothing written") -> bool:
    """Block the stop signals in this (main) thread and handle them in one watcher thread.

    ``on_stop(name)``: an extra step before the process exits (the multirun driver records its
    jobs). ``message``: what follows ``error: interrupted by SIGTERM;``. Call it first thing in
    an entry point, before any import that starts threads (not in library code or tests);
    returns False where it cannot (off the main thread, no ``sigwait``).
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "sigwait"):
        return False
    if on_stop is not None:
        _ON_STOP.append(on_stop)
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
    threading.Thread(target=_watch, args=(message,), name="assemblycomplete-signals", daemon=True).start()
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


def _stop(signum: int, message: str = "worker processes stopped, nothing written") -> None:
    try:
        name = signal.Signals(signum).name
        _call("assemblycomplete.geometry.processes", "stop_children")
        _call("assemblycomplete.geometry.atomic", "remove_pending")
        for step in list(_ON_STOP):
            try:
                step(name)
            except Exception:
                pass
        # the run in progress is recorded interrupted (docs/tracking.md)
        _call("assemblycomplete.pipeline.tracking", "interrupt_active", f"interrupted by {name}")
        os.write(2, f"error: interrupted by {name}; {message}\n".encode())
    finally:
        os._exit(128 + signum)
