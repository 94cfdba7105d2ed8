"""Selecting, comparing and exporting run records.

- :func:`flatten`: a record as ``{"config.env.tol": 1, "metrics.final_s_com": 0.95, ...}``;
- :func:`parse_where` / :func:`select`: ``--where key=value`` filters (also ``!=``, ``<``,
  ``<=``, ``>``, ``>=``), where ``key`` is a dotted path of the record (``status``,
  ``config.env.tol``, ``metrics.final_s_com``, ``machine.hostname``) or a short name looked up
  in the overrides, then the config, then the metrics (``agent``, ``env.tol``,
  ``final_s_com``);
- :func:`compare`: two records side by side (the overrides that differ, the config values
  that differ, every metric with its difference);
- :func:`frame`: one row per run, flattened config and metrics (``runs export --csv``).
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

SUMMARY = ("id", "kind", "experiment", "status", "revision", "dirty", "started", "ended", "seconds")
"""The record's top-level fields every listing shows."""


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Nested dicts as one level of dotted keys (lists are kept as values)."""
    out: dict[str, Any] = {}
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            key = f"{prefix}.{k}" if prefix else str(k)
            if isinstance(v, Mapping) and v:
                out.update(flatten(v, key))
            else:
                out[key] = v
    else:
        out[prefix] = obj
    return out


def override_map(overrides: Iterable[str]) -> dict[str, str]:
    """``["agent=greedy", "+agent_run=ppo"]`` as ``{"agent": "greedy", "variant": "ppo"}``."""
    out = {}
    for ov in overrides:
        key, sep, value = str(ov).partition("=")
        if sep:
            out[key.lstrip("+~")] = value
    return out


def lookup(record: Mapping[str, Any], key: str) -> tuple[bool, Any]:
    """``(found, value)`` of ``key`` in ``record`` (see the module docstring)."""
    flat = flatten({k: v for k, v in record.items() if k != "overrides"})
    if key in flat:
        return True, flat[key]
    ov = override_map(record.get("overrides") or [])
    if key in ov:
        return True, ov[key]
    if key.startswith("overrides.") and key[len("overrides."):] in ov:
        return True, ov[key[len("overrides."):]]
    for section in ("config", "metrics"):
        if f"{section}.{key}" in flat:
            return True, flat[f"{section}.{key}"]
    return False, None


# --- --where --------------------------------------------------------------------------------
_OPS: dict[str, Callable[[Any, Any], bool]] = {
    "!=": operator.ne, "<=": operator.le, ">=": operator.ge, "=": operator.eq, "<": operator.lt, ">": operator.gt,
}
_WHERE = re.compile(r"^\s*([A-Za-z_+~][\w.\-+~]*)\s*(!=|<=|>=|==|=|<|>)(.*)$", re.S)


@dataclass(frozen=True)
class Condition:
    key: str
    op: str
    value: str

    def __str__(self) -> str:
        return f"{self.key}{self.op}{self.value}"

    def test(self, record: Mapping[str, Any]) -> bool:
        found, v = lookup(record, self.key)
        if not found:
            return self.op == "!="
        a, b = _comparable(v, self.value)
        try:
            return bool(_OPS[self.op](a, b))
        except TypeError:  # an ordering between a number and a word
            return False


def _text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    return str(v)


def _number(text: str) -> float | None:
    try:
        x = float(text)
    except ValueError:
        return None
    return x if math.isfinite(x) else None


def _comparable(value: Any, wanted: str) -> tuple[Any, Any]:
    """Both as numbers where both read as numbers, else as text (``true``/``false``/``null``
    for booleans and null)."""
    if not isinstance(value, bool) and isinstance(value, (int, float)):
        w = _number(wanted)
        if w is not None:
            return float(value), w
    text = _text(value)
    a, b = _number(text), _number(wanted)
    if a is not None and b is not None:
        return a, b
    return text, wanted.strip()


def parse_where(text: str) -> Condition:
    """``key=value`` (or ``!=``, ``<``, ``<=``, ``>``, ``>=``) as a :class:`Condition`;
    ``ValueError`` naming the argument otherwise."""
    m = _WHERE.match(text)
    if not m:
        raise ValueError(f"--where {text!r}: expected KEY=VALUE (or KEY!=VALUE, KEY<VALUE, KEY<=VALUE, KEY>VALUE, "
                         "KEY>=VALUE), e.g. status=failed or config.env.tol=1")
    op = "=" if m.group(2) == "==" else m.group(2)
    if op in ("<", "<=", ">", ">=") and _number(m.group(3)) is None:
        raise ValueError(f"--where {text!r}: {op} compares numbers, got {m.group(3)!r}")
    return Condition(m.group(1), op, m.group(3))


def select(records: Sequence[Mapping[str, Any]], conditions: Sequence[Condition]) -> list[Mapping[str, Any]]:
    """The records that meet every condition. ``ValueError`` for a key that no record has
    (a typo would otherwise silently match nothing)."""
    for c in conditions:
        if records and not any(lookup(r, c.key)[0] for r in records):
            raise ValueError(f"--where {c}: no run has the key {c.key!r} (keys are dotted paths of "
                             "`assemblycomplete runs show ID --json`, e.g. status, config.env.tol, metrics.final_s_com)")
    return [r for r in records if all(c.test(r) for c in conditions)]


# --- compare --------------------------------------------------------------------------------
def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def compare(a: Mapping[str, Any], b: Mapping[str, Any]) -> dict[str, Any]:
    """Two records side by side: ``overrides`` (the keys whose values differ, or that only one
    run sets), ``config`` (every flattened config value that differs), ``metrics`` (every
    metric of either run, with ``delta`` = b - a for numbers and ``same``), and ``run`` (the
    summary fields that differ: status, revision, ...)."""
    oa, ob = override_map(a.get("overrides") or []), override_map(b.get("overrides") or [])
    overrides = [{"key": k, "a": oa.get(k), "b": ob.get(k)} for k in sorted(set(oa) | set(ob))
                 if oa.get(k) != ob.get(k)]
    ca, cb = flatten(a.get("config") or {}), flatten(b.get("config") or {})
    config = [{"key": k, "a": ca.get(k), "b": cb.get(k)} for k in sorted(set(ca) | set(cb))
              if not _same(ca.get(k), cb.get(k))]
    ma, mb = flatten(a.get("metrics") or {}), flatten(b.get("metrics") or {})
    metrics = []
    for k in sorted(set(ma) | set(mb)):
        va, vb = ma.get(k), mb.get(k)
        delta = None
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (va, vb)):
            delta = vb - va
        metrics.append({"key": k, "a": va, "b": vb, "delta": delta, "same": _same(va, vb)})
    run = [{"key": k, "a": a.get(k), "b": b.get(k)} for k in ("kind", "experiment", "status", "revision", "dirty")
           if a.get(k) != b.get(k)]
    ea, eb = (a.get("error") or {}).get("message"), (b.get("error") or {}).get("message")
    if ea != eb:
        run.append({"key": "error", "a": ea, "b": eb})
    return {"a": a.get("id"), "b": b.get("id"), "run": run, "overrides": overrides, "config": config,
            "metrics": metrics}


# --- export ---------------------------------------------------------------------------------
def row(record: Mapping[str, Any]) -> dict[str, Any]:
    """One flat row of a run: the summary fields, the error message, the sweep, the
    overrides (space-separated), ``config.*`` and ``metrics.*`` flattened, ``artifacts.*``."""
    out: dict[str, Any] = {k: record.get(k) for k in SUMMARY}
    err = record.get("error") or {}
    out["error"] = err.get("message")
    sweep = record.get("sweep") or {}
    out["sweep_dir"] = sweep.get("dir")
    out["job"] = sweep.get("job")
    out["overrides"] = " ".join(record.get("overrides") or [])
    out["hostname"] = (record.get("machine") or {}).get("hostname")
    for section in ("config", "metrics", "artifacts"):
        for k, v in flatten(record.get(section) or {}, section).items():
            out[k] = v if not isinstance(v, (list, tuple, dict)) else _json(v)
    return out


def _json(v: Any) -> str:
    from assemblycomplete.core import jsonio

    return jsonio.dumps(v, indent=None)


def frame(records: Sequence[Mapping[str, Any]]):
    """A pandas DataFrame, one row per run (:func:`row`), columns in a stable order: the
    summary first, then config, metrics, artifacts (each sorted)."""
    import pandas as pd

    rows = [row(r) for r in records]
    head = [*SUMMARY, "error", "sweep_dir", "job", "overrides", "hostname"]
    rest = sorted({k for r in rows for k in r} - set(head),
                  key=lambda k: (("config.", "metrics.", "artifacts.").index(k.split(".")[0] + "."), k))
    return pd.DataFrame(rows, columns=[*head, *rest])
