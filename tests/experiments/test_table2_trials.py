"""A fresh run reproduces committed Table 2 trials: every decision exactly, every figure to a
stated tolerance.

``results/tables/table2_trials.csv`` holds every trial of the committed Table 2 as its job
computed it, with the job's Hydra overrides. This test re-runs the first trials of a few jobs
with the user's command (``experiments/align.py <the job's overrides> trial.count=K``): a table
is only a result if a fresh install reproduces it. The decisions (did the trial succeed, did
it fall back to another chain) and the trial's inputs (drawn from the seed by NumPy's
generator, integer arithmetic: the same bits on every CPU) must be identical; the figures the
registration computes (scale, its error, the IoUs) must agree to :data:`REL_TOL`. The jobs are
picked from whatever per-trial figures are committed (the RANSAC-only chair first: the column
that once moved between machines), so a regenerated table is tested without editing this file.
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
DRAWN = ("factor", "yaw_deg")
"""The trial's inputs, drawn from ``SeedSequence([seed, trial])``: compared exactly."""
COMPUTED = ("scale", "scale_error", "iou", "iou_truth")
"""Figures of the registration (ICP / RANSAC least squares, voxel IoU): compared to REL_TOL."""
REL_TOL = 1e-9
"""Relative tolerance of COMPUTED (absolute 1e-12 near 0). With the BLAS kernels pinned, two
CPUs still differ in the last bits of the least-squares sums (an AMD EPYC gave scale
1.52760261943371 where the committed trial, made on an Intel CPU, has 1.5276026194337051: a
relative difference of 3e-15); ICP converges to the same fixed point, so those bits do not grow.
1e-9 leaves six orders of magnitude above that noise and is far below any real change of the
method (the table prints 3 significant digits, the csv compares at 6 decimals); a voxel
flipped in the IoU (a step of 1/N, N the voxel count) is still caught."""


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
    code = "import assemblycomplete.core.blas as b; print(b.blas_core())"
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
def test_committed_table2_trials_are_reproduced(committed, tmp_path, index):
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
        assert (want.get("fallback") or "") == str(have.get("fallback") or ""), f"{where}: fallback"
        for k in DRAWN:
            assert float(want[k]) == have[k], f"{where}: {k} {have[k]!r} != committed {want[k]}"
        for k in COMPUTED:
            assert have[k] == pytest.approx(float(want[k]), rel=REL_TOL, abs=1e-12), (
                f"{where}: {k} {have[k]!r} != committed {want[k]} (relative tolerance {REL_TOL})")


def test_the_tolerance_admits_cpu_noise_and_catches_a_change():
    """REL_TOL passes the AMD EPYC scale of the bench's paper-chain trial and fails a change in
    the sixth significant digit or a voxel of a 10 000-voxel IoU."""
    committed, amd = 1.5276026194337051, 1.52760261943371
    assert amd == pytest.approx(committed, rel=REL_TOL, abs=1e-12)
    assert committed * (1 + 1e-6) != pytest.approx(committed, rel=REL_TOL, abs=1e-12)
    assert 0.3520 + 1 / 10_000 != pytest.approx(0.3520, rel=REL_TOL, abs=1e-12)
