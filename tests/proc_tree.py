"""The process tree of a command under test, read from ``/proc`` (Linux): its children, all
its descendants, and whether a process still runs (a zombie does not)."""

from __future__ import annotations

import os


def children(pid: int) -> set[int]:
    """The direct children of ``pid`` (of every thread of it)."""
    out: set[int] = set()
    try:
        for tid in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{tid}/children") as fh:
                out |= {int(c) for c in fh.read().split()}
    except OSError:
        pass
    return out


def descendants(pid: int) -> set[int]:
    """Every process below ``pid``."""
    seen, todo = set(), [pid]
    while todo:
        for c in children(todo.pop()) - seen:
            seen.add(c)
            todo.append(c)
    return seen


def alive(pid: int) -> bool:
    """Whether ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rpartition(")")[2].split()[0] != "Z"
    except OSError:
        return False
