"""The one reader of a run record: bytes (a ``run.json``, an index row, a committed copy) to a
checked record, or a :class:`RecordError` naming the file (or index row) and what is wrong.

A record is hand-editable JSON, so anything may be in it: the reader checks every field that
the store, the listings and the tables use before any of them formats it (``runs list`` prints
``seconds`` with ``{:.1f}``, the tables open ``artifacts.metrics`` as a path...). Required:
``id`` (a string) and ``status`` (one of :data:`~.record.STATUSES`); every other field of
:data:`FIELDS` may be missing or null, and must otherwise have its type (nested objects such
as ``machine`` and ``sweep`` are checked field by field). Fields the reader does not know are
kept as they are (a newer schema, a note someone added). ``config``, ``metrics`` and
``provenance`` must be objects; what is inside them is free.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from typing import Any

from assemblycomplete.core.errors import FormatError

from .run_record import STATUSES

__all__ = ["FIELDS", "RecordError", "check_record", "record_from_bytes"]


class RecordError(FormatError):
    """A run record that cannot be used: not UTF-8, not JSON, not an object, or a field of the
    wrong type. The message names the file (or the index row) and the field."""


def _got(value: Any) -> str:
    if isinstance(value, Mapping):
        return "an object"
    if isinstance(value, list):
        return f"a list ({len(value)} items)" if value else "an empty list"
    text = json.dumps(value) if not isinstance(value, float) or math.isfinite(value) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _is_text(v: Any) -> bool:
    return isinstance(v, str)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_texts(v: Any) -> bool:
    return isinstance(v, list) and all(isinstance(x, str) for x in v)


def _is_object(v: Any) -> bool:
    return isinstance(v, dict)


def _is_text_map(v: Any) -> bool:
    return isinstance(v, dict) and all(isinstance(x, str) for x in v.values())


Check = tuple[Callable[[Any], bool], str]
TEXT: Check = (_is_text, "a string")
INT: Check = (_is_int, "an integer")
NUMBER: Check = (_is_number, "a number")
BOOL: Check = (lambda v: isinstance(v, bool), "true or false")
TEXTS: Check = (_is_texts, "a list of strings")
OBJECT: Check = (_is_object, "an object")
TEXT_MAP: Check = (_is_text_map, "an object of strings (name -> path)")

NESTED: dict[str, dict[str, Check]] = {
    "sweep": {"dir": TEXT, "id": TEXT, "job": INT, "output_dir": TEXT},
    "machine": {"hostname": TEXT, "platform": TEXT, "cpus": INT, "cpus_usable": INT, "gpus": TEXTS},
    "error": {"type": TEXT, "message": TEXT, "traceback": TEXT},
}
FIELDS: dict[str, Check] = {
    "schema": TEXT, "id": TEXT, "kind": TEXT, "experiment": TEXT, "command": TEXTS, "cwd": TEXT,
    "overrides": TEXTS, "config": OBJECT, "sweep": OBJECT, "revision": TEXT, "dirty": BOOL,
    "provenance": OBJECT, "machine": OBJECT, "pid": INT, "started": TEXT, "ended": TEXT, "seconds": NUMBER,
    "status": TEXT, "error": OBJECT, "metrics": OBJECT, "artifacts": TEXT_MAP,
}
"""Every field the store and the listings read, with its type (null allowed unless required)."""
REQUIRED = ("id", "status")


def _check_field(name: str, value: Any, check: Check) -> str | None:
    test, wanted = check
    if value is None or test(value):
        return None
    return f"field {name!r} must be {wanted}, got {_got(value)}"


def problems(record: Mapping[str, Any]) -> list[str]:
    """What is wrong with a parsed record (empty: nothing)."""
    found = [f"field {name!r} is missing" for name in REQUIRED if record.get(name) is None]
    for name, check in FIELDS.items():
        problem = _check_field(name, record.get(name), check)
        if problem:
            found.append(problem)
        elif isinstance(record.get(name), dict) and name in NESTED:
            for key, inner in NESTED[name].items():
                problem = _check_field(f"{name}.{key}", record[name].get(key), inner)
                if problem:
                    found.append(problem)
    status = record.get("status")
    if isinstance(status, str) and status not in STATUSES:
        found.append(f"field 'status' must be one of {', '.join(STATUSES)}, got {_got(status)}")
    return found


def check_record(record: Any, *, where: str, run_id: str | None = None) -> dict[str, Any]:
    """``record`` if it is a usable run record (of ``run_id``, when given), else a
    :class:`RecordError` at ``where`` naming the problems (the first three, and how many more)."""
    if not isinstance(record, dict):
        raise RecordError(f"a run record must be a JSON object, got {_got(record)}", file=where)
    found = problems(record)
    if not found and run_id is not None and record.get("id") != run_id:
        found.append(f"field 'id' must be the run's id {run_id!r}, got {_got(record.get('id'))}")
    if found:
        more = f" (and {len(found) - 3} more)" if len(found) > 3 else ""
        raise RecordError("; ".join(found[:3]) + more, file=where)
    return record


def record_from_bytes(data: bytes | str, *, where: str, run_id: str | None = None) -> dict[str, Any]:
    """The checked record in ``data`` (the bytes of a ``run.json`` or an index row)."""
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RecordError(f"not UTF-8 text (byte {data[exc.start]:#04x} at offset {exc.start})",
                              file=where) from None
    else:
        text = data
    if not text.strip():
        raise RecordError("empty: not a run record", file=where)
    try:
        record = json.loads(text)
    except json.JSONDecodeError as exc:
        raise RecordError(f"not valid JSON ({exc.msg})", file=where, line=exc.lineno) from None
    except RecursionError:
        raise RecordError("not a run record: nested too deeply", file=where) from None
    return check_record(record, where=where, run_id=run_id)
