"""The lock of an output folder: one run at a time (:mod:`.staging` uses it).

An exclusive ``flock`` on ``DIR/.assemblycomplete.lock``, taken without waiting: a second run
fails at once, naming the pid the file holds. The operating system drops the lock with the
process that holds it, however that process ends (SIGKILL included). The file is removed when
the lock is released, while it is still held; a run that opened the file just before checks,
once it holds the lock, that the file it locked is still the one in the folder, and starts
again if not.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

from .errors import FileAccessError

LOCK_NAME = ".assemblycomplete.lock"
"""The lock file of an output folder."""

_NO_LOCKS = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOTSUP, errno.ENOSYS, errno.EINVAL}
"""``flock`` errors of a file system without locks (some network and FUSE file systems)."""


class FolderLock:
    """An exclusive ``flock`` on ``DIR/.assemblycomplete.lock``, the owner's pid inside.

    On a file system that has no locks the file is still written but :attr:`locked` is False:
    runs are not kept apart there, and only the staging folders of processes that are gone are
    cleaned."""

    def __init__(self, folder: Path, user: str) -> None:
        self.path = folder / LOCK_NAME
        self.fd = -1
        self.locked = True
        for _ in range(10):  # the file may be unlinked by its owner between open and flock
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW, 0o644)
            except OSError as exc:
                raise FileAccessError.from_os(exc, user, "write") from None
            try:
                import fcntl

                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except (OSError, ImportError) as exc:
                if isinstance(exc, ImportError) or exc.errno in _NO_LOCKS:
                    self.fd, self.locked = fd, False
                    break
                owner = os.read(fd, 32).decode("ascii", "replace").strip()
                os.close(fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES):
                    pid = f" (pid {owner})" if owner.isdigit() else ""
                    raise FileAccessError(f"is in use by another run{pid}; wait for it to end or choose "
                                          "another output folder", file=user) from None
                raise FileAccessError.from_os(exc, user, "lock") from None
            if self._current(fd):
                self.fd = fd
                break
            os.close(fd)
        else:
            raise FileAccessError("cannot lock the folder: its lock file keeps changing", file=user)
        try:
            os.ftruncate(self.fd, 0)
            os.write(self.fd, f"{os.getpid()}\n".encode())
        except OSError as exc:  # a full disk: the lock is dropped again, not held by a failed run
            os.close(self.fd)
            self.fd = -1
            raise FileAccessError.from_os(exc, user, "write") from None

    def _current(self, fd: int) -> bool:
        try:
            a, b = os.fstat(fd), os.stat(self.path, follow_symlinks=False)
        except OSError:
            return False
        return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)

    def release(self) -> None:
        """Remove the lock file (while still holding it, so no one locks a file being removed) and
        drop the lock; idempotent."""
        if self.fd < 0:
            return
        try:
            if self._current(self.fd):
                os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)
        self.fd = -1


def alive(pid: str) -> bool:
    """Whether the process ``pid`` (a string of digits) exists."""
    if not pid.isdigit():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):
        return True
    return True
