"""Helpers shared by the subcommands: JSON output, atomic writes, model loading."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.geometry.atomic import atomic_write, atomic_write_text

__all__ = ["CliError", "atomic_write", "atomic_write_text", "dumps", "print_json"]


class CliError(Exception):
    """An error the CLI reports as ``error: <message>`` with exit code 2."""


def _default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def dumps(obj: Any) -> str:
    return json.dumps(obj, indent=2, default=_default)


def print_json(obj: Any) -> None:
    sys.stdout.write(dumps(obj) + "\n")
