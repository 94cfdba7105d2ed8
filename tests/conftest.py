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


LDRAW_LIBRARY = Path("/usr/share/ldraw")
"""The LDraw parts library of Debian's ldraw-parts package (tests that need it skip without it)."""
LDRAW_DATA = REPO / "tests" / "data" / "ldraw"
"""A few LDraw part files (CC BY 2.0, attribution in that folder) and models made of them."""


@pytest.fixture(autouse=True)
def no_default_ldraw_library(monkeypatch):
    """Every test runs without a parts library unless it passes one explicitly (the machine's
    /usr/share/ldraw and LDRAWDIR are not looked at), so results do not depend on the machine."""
    from assemblycomplete.geometry.parts import library

    monkeypatch.setattr(library, "DEFAULT_LOCATIONS", ())
    monkeypatch.delenv("LDRAWDIR", raising=False)


@pytest.fixture
def ldraw_library() -> Path:
    """The installed LDraw parts library (skips when it is not installed)."""
    if not (LDRAW_LIBRARY / "parts").is_dir():
        pytest.skip(f"no LDraw parts library at {LDRAW_LIBRARY} (Debian: apt-get install ldraw-parts)")
    return LDRAW_LIBRARY


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(TEST_RUNS, ignore_errors=True)


@pytest.fixture(scope="session")
def match_library(tmp_path_factory) -> tuple[Path, Path]:
    """A four-object library folder (chair, table, bench, plane, at 1.6 times their base size) and
    a query (that chair without half its backrest, 1.3 times larger): a ``match --jobs 2`` that
    runs long enough (about 5 s on 2 cores; at the base size it took 2.5 s, and its workers could
    end before a test signalled them) for a test to see its worker processes and signal them."""
    from assemblycomplete.geometry import formats
    from assemblycomplete.library import generate, make_incomplete

    root = tmp_path_factory.mktemp("match_library")
    lib = root / "lib"
    lib.mkdir()
    for cat in ("chair", "table", "bench", "plane"):
        formats.save(generate(cat, scale=1.6, trials=4), lib / f"{cat}.json")
    query = root / "query.json"
    formats.save(make_incomplete(generate("chair", scale=1.6, trials=4), ["backrest:0.5"], scale=1.3), query)
    return lib, query
