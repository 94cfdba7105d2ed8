"""Shared fixtures."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
STABLELEGO = SHARED / "data" / "stablelego"


@pytest.fixture(scope="session")
def stablelego_dir() -> Path:
    if not STABLELEGO.is_dir():
        pytest.fail(f"StableLego test data not found at {STABLELEGO} (expected ../shared beside the repo)")
    return STABLELEGO
