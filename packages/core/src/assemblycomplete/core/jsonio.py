"""Strict JSON for every file and printout the project writes.

:func:`plain` turns what the code holds into what JSON can say: numpy scalars and arrays into
Python numbers and lists, tuples into lists, paths into strings, mapping keys into strings,
and every non-finite float (NaN, infinities) into ``null`` (strict JSON has no such numbers);
``extra`` converts types of the caller's own (e.g. bricks). :func:`dumps` writes the result
with ``allow_nan=False``, so nothing non-standard can slip through. :func:`read_object` reads
back a JSON object the project wrote (a job's metrics, a run record).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

__all__ = ["dumps", "plain", "read_object"]


def plain(obj: Any, extra: Callable[[Any], Any] | None = None) -> Any:
    """``obj`` as plain JSON values (see the module docstring)."""
    if isinstance(obj, Mapping):
        return {str(k): plain(v, extra) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v, extra) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist(), extra)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if extra is not None:
        converted = extra(obj)
        if converted is not obj:
            return plain(converted, extra)
    return obj


def dumps(obj: Any, *, indent: int | None = 2) -> str:
    """Strict JSON text of ``obj``."""
    return json.dumps(plain(obj), indent=indent, allow_nan=False)


def read_object(path: str | os.PathLike, *, what: str = "the file") -> dict[str, Any]:
    """The JSON object in ``path``; a ``ValueError`` naming the file (and the line) when it is
    not valid JSON or not an object (``what`` names it in that message). A missing file raises
    ``FileNotFoundError``, for the caller to say what is missing."""
    from .limits import read_text

    if not os.path.lexists(path):
        raise FileNotFoundError(2, "no such file", os.fspath(path))
    try:
        data = json.loads(read_text(path))  # a regular file within the size limit, or a FileAccessError
    except json.JSONDecodeError as exc:
        raise ValueError(f"{os.fspath(path)}: line {exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{os.fspath(path)}: {what} must be a JSON object, got {type(data).__name__}")
    return data
