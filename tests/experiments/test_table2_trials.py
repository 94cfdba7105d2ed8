"""A fresh run reproduces committed Table 2 trials exactly.

``results/tables/table2_trials.csv`` holds every trial of the committed Table 2 as its job
computed it, with the job's Hydra overrides. This test re-runs the first trials of a few jobs
with the user's command (``experiments/align.py <the job's overrides> trial.count=K``) and
requires the same numbers to the last bit: a table is only a result if a fresh install
reproduces it. The jobs are picked from whatever per-trial figures are committed (the
RANSAC-only chair first: the column that once moved between machines), so a regenerated
table is tested without editing this file.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TRIALS = REPO / "results" / "tables" / "table2_trials.csv"
JOBS = 3
"""How many jobs to re-run (each a subprocess of a few seconds)."""
PER_JOB = 2
"""Trials re-run per job (trials 0 .. PER_JOB-1: each trial is seeded on its own)."""
EXACT = ("factor", "yaw_deg", "scale", "scale_error", "iou", "iou_truth")


def _committed() -> dict[str, list[dict]]:
    if not TRIALS.is_file():
        pytest.fail(f"{TRIALS} is missing: regenerate Table 2 (experiments/align.py experiment=table2)")
    by_job: dict[str, list[dict]] = defaultdict(list)
    with open(TRIALS, newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            by_job[row["overrides"]].append(row)
    return by_job


def _pick(by_job: dict[str, list[dict]]) -> list[str]:
    """The RANSAC-only chair (if present), then jobs spread over the sorted rest."""
    keys = sorted(by_job)
    first = [k for k in keys if by_job[k][0]["object"] == "chair" and by_job[k][0]["method"] == "ransac"]
    rest = [k for k in keys if k not in first]
    step = max(1, len(rest) // max(1, JOBS - len(first)))
    return (first + rest[::step])[:JOBS]


def _blas_core() -> str:
    code = "import assemblycomplete.geometry.blas as b; print(b.blas_core())"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()


@pytest.fixture(scope="module")
def committed():
    by_job = _committed()
    cores = {r["blas_core"] for rows in by_job.values() for r in rows}
    here = _blas_core()
    if cores != {here}:
        pytest.skip(f"the committed trials were computed with OpenBLAS kernels {sorted(cores)}, this machine uses "
                    f"{here!r} (see docs/reproduce.md, 'Same numbers on every machine')")
    return by_job


@pytest.mark.parametrize("index", range(JOBS))
def test_committed_table2_trials_are_reproduced_exactly(committed, tmp_path, index):
    jobs = _pick(committed)
    if index >= len(jobs):
        pytest.skip("fewer committed jobs")
    key = jobs[index]
    rows = sorted(committed[key], key=lambda r: int(r["trial"]))[:PER_JOB]
    overrides = [o for o in key.split() if not o.startswith(("hydra.", "trial.count="))]
    cmd = [sys.executable, str(REPO / "experiments" / "align.py"), *overrides, f"trial.count={len(rows)}",
           "hydra.mode=RUN", f"hydra.run.dir={tmp_path}"]
    env = {**os.environ, "HYDRA_FULL_ERROR": "1"}
    done = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    got = json.loads((tmp_path / "metrics.json").read_text())["per_trial"]
    assert len(got) == len(rows)
    for want, have in zip(rows, got):
        assert int(want["trial"]) == have["trial"]
        where = f"{key}, trial {want['trial']}"
        assert (want["success"] == "True") == have["success"], where
        for k in EXACT:
            assert float(want[k]) == have[k], f"{where}: {k} {have[k]!r} != committed {want[k]}"
