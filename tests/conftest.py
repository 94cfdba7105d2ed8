"""Shared fixtures."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import assemblycomplete.geometry  # noqa: F401 - first: pins the BLAS kernels before NumPy loads
import pytest
from hypothesis import HealthCheck, settings

os.environ.setdefault("MPLBACKEND", "Agg")

# Every run the tests start (the CLI, experiment subprocesses, which inherit the environment) is
# recorded in a store of their own, never in the user's (docs/tracking.md); removed at the end.
TEST_RUNS = tempfile.mkdtemp(prefix="assemblycomplete-test-runs-")
os.environ["ASSEMBLYCOMPLETE_RUNS"] = TEST_RUNS
os.environ.pop("ASSEMBLYCOMPLETE_RUNS_INDEX", None)

# Property-based tests: a bounded example count in the default run (the whole suite stays under
# 10 minutes on 2 cores); HYPOTHESIS_PROFILE=fuzz for a long hunt (e.g. before a release).
settings.register_profile("default", max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("fuzz", max_examples=5000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

REPO = Path(__file__).resolve().parents[1]
STABLELEGO = REPO / "tests" / "data" / "stablelego"
"""The public StableLego test structures (MIT licence, copied into the repository with it)."""


@pytest.fixture(scope="session")
def stablelego_dir() -> Path:
    if not STABLELEGO.is_dir():
        pytest.fail(f"StableLego test data not found at {STABLELEGO}")
    return STABLELEGO


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(TEST_RUNS, ignore_errors=True)
