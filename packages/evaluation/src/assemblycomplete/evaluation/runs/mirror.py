"""Mirror run records into MLflow (for teams that already use it), where ``mlflow`` is installed.

Each record becomes one MLflow run in the experiment named by the record's ``experiment``
(or ``kind``) under a prefix: its flattened config as parameters (MLflow caps a value at 500
characters), its numeric metrics as metrics, and the record's fields as tags
(``assemblycomplete.run_id``, ``status``, ``revision``, ``dirty``, ``kind``, the overrides);
start and end times are the record's. Mirroring is idempotent: a run already carrying the tag
``assemblycomplete.run_id`` is skipped, so a store can be mirrored again after new runs.
``mlflow`` is not a dependency of the project (it is imported only here, when asked for).
"""

from __future__ import annotations

import datetime as _dt
import importlib
from collections.abc import Sequence
from typing import Any

from .query import flatten

TAG = "assemblycomplete.run_id"
_STATUS = {"finished": "FINISHED", "failed": "FAILED", "interrupted": "KILLED", "running": "RUNNING"}


def load_mlflow():
    """The ``mlflow`` module; ``ImportError`` saying how to install it otherwise."""
    try:
        return importlib.import_module("mlflow")  # optional: not in the project's lock
    except ImportError:
        raise ImportError("mlflow is not installed (it is optional: `.venv/bin/pip install mlflow`)") from None


def _ms(iso: str | None) -> int | None:
    if not iso:
        return None
    t = _dt.datetime.strptime(iso.rstrip("Z"), "%Y-%m-%dT%H:%M:%S.%f").replace(tzinfo=_dt.UTC)
    return int(t.timestamp() * 1000)


def export_mlflow(records: Sequence[dict[str, Any]], *, tracking_uri: str | None = None,
                  prefix: str = "assemblycomplete") -> dict[str, int]:
    """Mirror ``records`` into MLflow (``tracking_uri``: default MLflow's own, e.g. ``./mlruns``
    or ``$MLFLOW_TRACKING_URI``); returns ``{"exported": n, "skipped": m}``."""
    mlflow = load_mlflow()
    entities = importlib.import_module("mlflow.entities")
    Metric, Param = entities.Metric, entities.Param

    client = mlflow.tracking.MlflowClient(tracking_uri=tracking_uri)
    exported = skipped = 0
    experiments: dict[str, str] = {}
    for r in records:
        name = f"{prefix}/{r.get('experiment') or r.get('kind')}"
        if name not in experiments:
            exp = client.get_experiment_by_name(name)
            experiments[name] = exp.experiment_id if exp is not None else client.create_experiment(name)
        exp_id = experiments[name]
        if client.search_runs([exp_id], filter_string=f"tags.`{TAG}` = '{r['id']}'", max_results=1):
            skipped += 1
            continue
        tags = {TAG: r["id"], "mlflow.runName": r["id"], "status": str(r.get("status")),
                "revision": str(r.get("revision")), "dirty": str(bool(r.get("dirty"))), "kind": str(r.get("kind")),
                "overrides": " ".join(r.get("overrides") or [])[:5000]}
        if r.get("error"):
            tags["error"] = str(r["error"].get("message"))[:5000]
        run = client.create_run(exp_id, start_time=_ms(r.get("started")), tags=tags)
        rid = run.info.run_id
        params = [Param(k, str(v)[:500]) for k, v in flatten(r.get("config") or {}).items()]
        stamp = _ms(r.get("ended") or r.get("started")) or 0
        metrics = [Metric(k, float(v), stamp, 0) for k, v in flatten(r.get("metrics") or {}).items()
                   if isinstance(v, (int, float)) and not isinstance(v, bool)]
        for i in range(0, max(len(params), len(metrics)), 100):  # MLflow's batch limits
            client.log_batch(rid, metrics=metrics[i:i + 100] if i < len(metrics) else [],
                             params=params[i:i + 100] if i < len(params) else [])
        client.set_terminated(rid, status=_STATUS.get(str(r.get("status")), "FINISHED"), end_time=_ms(r.get("ended")))
        exported += 1
    return {"exported": exported, "skipped": skipped}
