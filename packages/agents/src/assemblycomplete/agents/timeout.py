"""A wall-clock limit for long computations (an episode, or building an environment whose first
mask takes long, e.g. the exact stability mode on a large structure).

:func:`time_limit` raises :class:`TimeLimitExceeded` when the limit passes, even in the middle
of a long step: on Unix, in the main thread, it arms a ``SIGALRM`` timer (the exception is
raised at the next Python bytecode once the timer fires, i.e. at most one LP solve or one
NumPy call late). Elsewhere (another thread, no ``SIGALRM``) it cannot interrupt; callers
also check :meth:`Limit.expired` between steps, so the limit then holds at step boundaries.

Code that must not be cut in half (writing a log record) runs between :meth:`Limit.hold` and
:meth:`Limit.release` (or inside :meth:`Limit.shielded`): a timer firing there raises at the
release.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Limit", "TimeLimitExceeded", "time_limit"]


class TimeLimitExceeded(BaseException):  # noqa: N818 - named like KeyboardInterrupt, for the same reason
    """The wall-clock limit passed. A ``BaseException`` (like ``KeyboardInterrupt``) so that
    ``except Exception`` blocks in the interrupted code do not swallow it."""


class Limit:
    """The limit of one :func:`time_limit` block (``seconds`` None: no limit)."""

    def __init__(self, seconds: float | None) -> None:
        if seconds is not None and (not math.isfinite(float(seconds)) or float(seconds) < 0):
            raise ValueError(f"a time limit must be a non-negative number of seconds, got {seconds!r}")
        self.seconds = None if seconds is None else float(seconds)
        self.start = time.perf_counter()
        self.fired = False
        self._shield = 0

    @property
    def deadline(self) -> float | None:
        return None if self.seconds is None else self.start + self.seconds

    def remaining(self) -> float | None:
        """Seconds left (None without a limit; never below 0)."""
        return None if self.seconds is None else max(0.0, self.deadline - time.perf_counter())

    def expired(self) -> bool:
        """Has the limit passed?"""
        if self.seconds is not None and time.perf_counter() >= self.deadline:
            self.fired = True
        return self.fired

    def check(self) -> None:
        """Raise :class:`TimeLimitExceeded` if the limit has passed."""
        if self.expired():
            raise TimeLimitExceeded(f"the time limit of {self.seconds:g} s passed")

    def hold(self) -> None:
        """Until the matching :meth:`release`, the timer does not interrupt (code that must not
        be cut in half, e.g. writing a log record)."""
        self._shield += 1

    def release(self) -> None:
        """End a :meth:`hold`; raises :class:`TimeLimitExceeded` if the limit passed meanwhile."""
        self._shield = max(0, self._shield - 1)
        if not self._shield:
            self.check()

    @contextmanager
    def shielded(self) -> Iterator[None]:
        """A block between :meth:`hold` and :meth:`release`."""
        self.hold()
        try:
            yield
        finally:
            self.release()

    def _on_alarm(self, signum, frame) -> None:  # pragma: no cover - exercised through time_limit
        self.fired = True
        if not self._shield:
            raise TimeLimitExceeded(f"the time limit of {self.seconds:g} s passed")


def _can_interrupt() -> bool:
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


@contextmanager
def time_limit(seconds: float | None) -> Iterator[Limit]:
    """A block limited to ``seconds`` of wall clock (None: unlimited); see the module docstring.

    The :class:`Limit` it yields says how much time is left. A limit of 0 raises at once.
    Blocks may not nest where the timer is used (the inner one would replace the outer one's
    timer): run them one after the other."""
    limit = Limit(seconds)
    if limit.seconds is None:
        yield limit
        return
    limit.check()
    if not _can_interrupt():
        yield limit
        return
    previous = signal.signal(signal.SIGALRM, limit._on_alarm)
    signal.setitimer(signal.ITIMER_REAL, max(limit.seconds, 1e-6))
    try:
        yield limit
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
