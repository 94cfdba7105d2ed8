"""A library folder of a few committed library objects (their files and index rows copied), for
tests that run the whole pipeline over a library without matching against all of it."""

from __future__ import annotations

import json
import shutil
from collections.abc import Sequence
from pathlib import Path

from assemblycomplete.library import DATA_DIR

SMALL = ("chair_tiny", "chair_1", "table_11", "stool_10", "chair_tiny_no_backrest")
"""Four small complete objects of four categories and the tiny chair's variant without its backrest."""


def tiny_library(root: Path, names: Sequence[str] = SMALL) -> Path:
    """``root`` made a library folder holding ``names`` (in catalogue order); returns it."""
    index = json.loads((DATA_DIR / "index.json").read_text())
    rows = [r for r in index["objects"] if r["name"] in set(names)]
    assert len(rows) == len(set(names)), "every name is a committed library object"
    root.mkdir(parents=True, exist_ok=True)
    for r in rows:
        for key in ("file", "truth"):
            if r.get(key):
                shutil.copyfile(DATA_DIR / r[key], root / r[key])
    (root / "index.json").write_text(json.dumps({**index, "objects": rows}))
    return root
