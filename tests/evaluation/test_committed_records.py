"""The committed tables regenerate from the committed run records (``results/runs/*.json``):
each record's metrics, as the job's ``metrics.json``, gives the committed csv byte for byte and
the committed markdown above its footer; the records hold the names of
:mod:`assemblycomplete.evaluation.metrics` as they are."""

from __future__ import annotations

import json
import os
from collections import defaultdict
from pathlib import Path

import pytest
from assemblycomplete.evaluation.metrics import EPISODE_METRICS, JOB_KEYS
from assemblycomplete.evaluation.tables import get_table

REPO = Path(__file__).resolve().parents[2]
RUNS = REPO / "results" / "runs"
FOLDER = {"missing_features": "figures"}
"""Where a table is committed (``results/<folder>/``), when not ``tables``."""
NOT_FROM_RECORDS = ("matching", "inventory", "completion_truth")
"""Tables whose rows are lists of each job (per query) that a run record leaves out (their csv
holds the rows)."""


def _records() -> dict[str, list[dict]]:
    by_experiment: dict[str, list[dict]] = defaultdict(list)
    for path in sorted(RUNS.glob("*.json")):
        record = json.loads(path.read_text(encoding="utf-8"))
        if record.get("experiment") is None:  # a single command's run (train-recognizer, the recognizer's table)
            continue
        by_experiment[record["experiment"]].append(record)
    return by_experiment


RECORDS = _records()


def _sweep_from_records(records: list[dict], root: Path) -> Path:
    """A multirun folder whose ``<job>/metrics.json`` are the records' metrics."""
    for r in records:
        job = os.path.relpath(Path(r["artifacts"]["metrics"]).parent, r["sweep"]["dir"])
        (root / job).mkdir(parents=True)
        (root / job / "metrics.json").write_text(json.dumps(r["metrics"]), encoding="utf-8")
    return root


@pytest.mark.parametrize("experiment", sorted(set(RECORDS) - set(NOT_FROM_RECORDS)))
def test_a_committed_table_regenerates_from_its_committed_records(experiment, tmp_path):
    table = get_table(experiment)
    frame = table.frame(_sweep_from_records(RECORDS[experiment], tmp_path / experiment))
    base = REPO / "results" / FOLDER.get(experiment, "tables") / table.name
    csv = frame.drop(columns=[c for c in table.csv_drop if c in frame]).to_csv(index=False)
    assert csv == base.with_suffix(".csv").read_text(encoding="utf-8")
    committed = base.with_suffix(".md").read_text(encoding="utf-8")
    body = committed[: committed.index("Produced by:" if "Produced by:" in committed else "Multirun directory")]
    assert "\n".join(table.markdown(frame)).rstrip() == body.rstrip()


JOB_DOCUMENT = ("seconds", "input", "fitted", "repair", "inventory")
"""The figures of a completion job's ``metrics.json`` beside its row and its episode metrics: the
run's seconds per phase (``complete --json``'s), the input file, the fitted parameters that
moved (``complete --json``'s ``fitted``: null without a fitted target, as the paper's target has),
the repair's summary (null when the input stands) and the inventory's (``complete --json``'s
``repair`` and ``inventory``; docs/completion.md)."""


def test_completion_records_hold_only_the_names_of_the_metrics():
    known = {*JOB_KEYS, *EPISODE_METRICS, *JOB_DOCUMENT}
    for experiment in ("table1", "table3", "missing_features", "ablation_masks", "agents"):
        for r in RECORDS[experiment]:
            assert set(r["metrics"]) <= known, (r["id"], sorted(set(r["metrics"]) - known))
            assert {"case", "agent", "final_s_com", "truth_initial_s_com", "refusals", "seconds_total"} <= set(r["metrics"])
