"""Errors raised for bad models and bad input files.

Every error names where the problem is: the file (when one is being read), the line
(for text formats) and the brick (index in build order, and the key the file gave it).
"""

from __future__ import annotations


class AssemblyError(ValueError):
    """A model that breaks a rule of the grid: overlap, out of grid, unknown brick, empty."""

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        brick: int | None = None,
        key: str | None = None,
    ) -> None:
        self.reason = message
        self.file = file
        self.line = line
        self.brick = brick
        self.key = key
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.file is not None:
            where.append(str(self.file))
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.brick is not None:
            label = f"brick {self.brick}"
            if self.key is not None:
                label += f" (key {self.key!r})"
            where.append(label)
        elif self.key is not None:
            where.append(f"brick key {self.key!r}")
        prefix = ": ".join(where)
        return f"{prefix}: {self.reason}" if prefix else self.reason

    def located(self, *, file: str | None = None, line: int | None = None) -> "AssemblyError":
        """The same error with the file (and line) filled in where they were unknown."""
        return type(self)(
            self.reason,
            file=self.file if self.file is not None else file,
            line=self.line if self.line is not None else line,
            brick=self.brick,
            key=self.key,
        )


class FormatError(AssemblyError):
    """A file that cannot be read: syntax, unknown part, unsupported rotation, bad schema."""


class FileAccessError(AssemblyError):
    """A path that cannot be read or written: missing, unreadable, a directory, over the size
    limit, or an output whose folder is missing, read-only or not a folder. The message names
    the path the user gave (never a temporary file)."""

    @classmethod
    def from_os(cls, exc: OSError, path: object, action: str) -> "FileAccessError":
        """The error for an ``OSError`` met while doing ``action`` ("read", "write", ...) on ``path``."""
        return cls(f"cannot {action}: {os_reason(exc)}", file=str(path))


class SettingError(AssemblyError):
    """An environment variable or option whose value the project cannot use; ``file`` holds
    the variable's name and value (``ASSEMBLYCOMPLETE_MAX_GRID='abc'``)."""


_ERRNO_WORDS = {
    "ENOENT": "no such file or directory",
    "EACCES": "permission denied",
    "EPERM": "operation not permitted",
    "EISDIR": "is a directory",
    "ENOTDIR": "a parent of the path is not a directory",
    "ENAMETOOLONG": "file name too long",
    "ENOSPC": "no space left on the device",
    "EROFS": "read-only file system",
    "EXDEV": "the temporary file and the target are on different file systems",
    "ELOOP": "too many levels of symbolic links",
    "EEXIST": "already exists",
}


def os_reason(exc: OSError) -> str:
    """A short lower-case reason for an ``OSError`` (without the file names it carries)."""
    import errno

    name = errno.errorcode.get(exc.errno or -1)
    if name in _ERRNO_WORDS:
        return _ERRNO_WORDS[name]
    return (exc.strerror or type(exc).__name__).lower()
