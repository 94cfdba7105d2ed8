"""A directory cache of library matches, so that a sweep matches each input once.

Matching does not depend on the environment or the agent (the masks, the reward, the stability
rule), so the jobs of a sweep over those options that complete the same input all get the same
target. ``complete.match_cache`` names a directory (a sweep sets it to one inside its sweep
directory); the first job to match an input stores the match there, every later job with the
same key reads it back.

The key is a digest of everything the match depends on: the input's occupancy on the workspace,
the matcher's config (aligner, scaling, registration, ranking; with a recognizer, its checkpoint's
sha256, so that a checkpoint retrained in place misses), the library config, the bytes of
every library file matched against (so a rebuilt library misses), the excluded objects and the
named reference, and :data:`VERSION`. A hit returns the stored target grid, the reference
(name, category, source, transform, ``S_com``, ranking) and the seconds the match took when it
was computed. Entries are written atomically; a lock file per key makes concurrent jobs that
need the same match wait for the first instead of matching again.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.core.limits import read_bytes

VERSION = 2
"""Bumped when what a match produces changes shape (old entries then miss; 2: the ranking holds each entry's pose)."""


def _grid_digest(grid: np.ndarray) -> str:
    g = np.ascontiguousarray(np.asarray(grid, dtype=bool))
    return hashlib.sha256(repr(g.shape).encode() + np.packbits(g).tobytes()).hexdigest()


def object_digest(obj: Any) -> str:
    """A digest of one library object: its file's bytes (a library object), else its occupancy."""
    path = getattr(obj, "path", None)
    if path is not None and Path(path).is_file():
        return f"{getattr(obj, 'name', None)}:" + hashlib.sha256(read_bytes(path)).hexdigest()
    grid = getattr(getattr(obj, "assembly", obj), "occupancy", obj)
    return f"{getattr(obj, 'name', None)}:" + _grid_digest(grid)


def match_key(query: np.ndarray, matcher: dict[str, Any], library: dict[str, Any] | None,
              objects: Iterable[str], *, exclude: Iterable[str] = (), reference: str | None = None) -> str:
    """The cache key of a match (hex digest; see the module docstring). ``objects``: the
    :func:`object_digest` of every library object matched against."""
    doc = {
        "version": VERSION,
        "query": _grid_digest(query),
        "matcher": matcher,
        "library": library,
        "objects": list(objects),
        "exclude": sorted(str(v) for v in exclude),
        "reference": reference,
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:32]


class MatchCache:
    """Matches stored in ``directory``, one ``<key>.npz`` (target grid) + ``<key>.json`` each."""

    def __init__(self, directory: str | os.PathLike) -> None:
        self.directory = Path(directory)

    def _paths(self, key: str) -> tuple[Path, Path]:
        return self.directory / f"{key}.npz", self.directory / f"{key}.json"

    def get(self, key: str) -> tuple[dict[str, Any], np.ndarray] | None:
        """``(record, target)`` stored under ``key``, or None."""
        grid_path, meta_path = self._paths(key)
        if not (grid_path.is_file() and meta_path.is_file()):
            return None
        record = json.loads(read_bytes(meta_path))
        with np.load(io.BytesIO(read_bytes(grid_path)), allow_pickle=False) as z:
            shape = tuple(int(v) for v in z["shape"])
            target = np.unpackbits(z["bits"], count=int(np.prod(shape))).reshape(shape).astype(bool)
        return record, target

    def put(self, key: str, record: dict[str, Any], target: np.ndarray) -> None:
        """Store ``record`` (JSON-able) and ``target`` under ``key`` (atomically; grid first, so a
        reader that sees the record sees the grid)."""
        from assemblycomplete.core.atomic import atomic_write, atomic_write_text

        self.directory.mkdir(parents=True, exist_ok=True)
        grid_path, meta_path = self._paths(key)
        t = np.ascontiguousarray(np.asarray(target, dtype=bool))
        atomic_write(grid_path, lambda p: np.savez_compressed(p, bits=np.packbits(t), shape=np.array(t.shape)))
        atomic_write_text(meta_path, json.dumps(record, indent=1) + "\n")

    @contextlib.contextmanager
    def lock(self, key: str) -> Iterator[None]:
        """Hold the lock of ``key`` (other processes asking for the same key wait)."""
        self.directory.mkdir(parents=True, exist_ok=True)
        try:
            import fcntl
        except ImportError:  # not on Unix: no locking (a concurrent job may match again; same result)
            yield
            return
        with open(self.directory / f"{key}.lock", "a+b") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)
