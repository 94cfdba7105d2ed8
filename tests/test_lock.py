"""requirements.lock pins every distribution the set-up installs, and the environment follows it."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
LOCK = REPO / "requirements.lock"

_spec = importlib.util.spec_from_file_location("lock_check", REPO / "scripts" / "lock_check.py")
lock_check = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lock_check)


def test_lock_is_well_formed_and_pins_the_declared_dependencies():
    pins = lock_check.read_lock(LOCK)
    assert len(pins) > 50
    declared = set()
    for pyproject in [REPO / "pyproject.toml", *sorted((REPO / "packages").glob("*/pyproject.toml"))]:
        text = pyproject.read_text()
        for m in re.finditer(r'^\s*"([A-Za-z0-9._-]+)\s*(?:[<>=!~].*)?",?\s*$', text, re.MULTILINE):
            declared.add(lock_check.canonical(m.group(1)))
    declared = {d for d in declared if not d.startswith("assemblycomplete")}
    missing = sorted(d for d in declared if d not in pins)
    assert missing == [], f"declared but not locked (run bash scripts/lock.sh): {missing}"
    assert pins["torch"] == "2.13.0" and pins["rerun-sdk"] == "0.41.0"


def test_every_requirement_the_project_reaches_is_locked_at_a_version_that_satisfies_it():
    """A dependency added to a pyproject.toml without re-running scripts/lock.sh fails here."""
    errors, _ = lock_check.check(LOCK)
    stale = [e for e in errors if "not in the lock" in e or "does not satisfy" in e]
    assert stale == [], stale


@pytest.mark.skipif(not (Path(sys.prefix) / ".bootstrap-stamp").exists(), reason="not the venv scripts/bootstrap.sh made")
def test_this_environment_is_the_locked_one():
    errors, _ = lock_check.check(LOCK)
    assert errors == [], errors
