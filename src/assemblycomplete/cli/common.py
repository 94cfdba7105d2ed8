"""Helpers shared by the subcommands: errors, argument types, output checks, signals, JSON.

Every command follows the same rules (``docs/architecture.md``, "Errors and interrupts"):

* a failure is ``error: <file or value>: <reason>`` on stderr and exit code 2, with nothing
  written: :class:`CliError` for the command line's own checks, the geometry package's
  ``AssemblyError`` family for files (``FormatError``, ``FileAccessError``, ``SettingError``);
* numbers on the command line are parsed by :func:`integer` and :func:`real` (ASCII digits
  only, range-checked, finite), so argparse reports a bad value before any work starts;
* every output path is checked before the work starts (:func:`check_output`,
  :func:`check_figure`) and written atomically (``atomic_write``/``atomic_write_text``);
* ``SIGTERM``/``SIGINT``/``SIGHUP`` stop the command and its worker processes
  (:func:`install_signal_watcher`, from :mod:`.signals`, installed by the console entry point
  before anything else is imported); the command exits 143/130/129 and leaves no partial output;
* ``--json`` output is strict JSON (:func:`dumps`: non-finite numbers become ``null``).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path
from typing import Any

from assemblycomplete.core import jsonio
from assemblycomplete.core.atomic import (
    atomic_write,
    atomic_write_text,
)
from assemblycomplete.core.atomic import check_output as _check_output
from assemblycomplete.core.staging import staged_folder
from assemblycomplete.geometry.render import check_figure_path

from .signals import STOP_SIGNALS, install_signal_watcher

__all__ = [
    "STOP_SIGNALS",
    "CliError",
    "atomic_write",
    "atomic_write_text",
    "check_figure",
    "check_output",
    "dumps",
    "install_signal_watcher",
    "integer",
    "print_json",
    "real",
    "staged_folder",
]


class CliError(Exception):
    """An error the CLI reports as ``error: <message>`` with exit code 2."""


# --------------------------------------------------------------------------- argument types
_INT = re.compile(r"[+-]?[0-9]+")
_REAL = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")


def _span(lo: float | None, hi: float | None) -> str:
    def fmt(v: float) -> str:
        return str(v) if isinstance(v, int) else f"{v:g}"

    if lo is not None and hi is not None:
        return f"from {fmt(lo)} to {fmt(hi)}"
    return f"at least {fmt(lo)}" if lo is not None else f"at most {fmt(hi)}"


def integer(lo: int | None = None, hi: int | None = None):
    """An argparse ``type``: an integer in ASCII digits within ``[lo, hi]``."""

    def parse(text: str) -> int:
        if not _INT.fullmatch(text.strip()) or len(text.strip()) > 30:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}")
        v = int(text)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"must be {_span(lo, hi)}, got {v}")
        return v

    parse.__name__ = "integer"
    return parse


def real(lo: float | None = None, hi: float | None = None):
    """An argparse ``type``: a finite decimal number in ASCII digits within ``[lo, hi]``."""

    def parse(text: str) -> float:
        if not _REAL.fullmatch(text.strip()):
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}")
        v = float(text)
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{text!r} is out of range")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"must be {_span(lo, hi)}, got {v:g}")
        return v

    parse.__name__ = "number"
    return parse


# --------------------------------------------------------------------------- outputs
def _library_dir(text: str) -> str:
    from assemblycomplete.geometry.parts.library import INSTALL_HINT, is_library

    if not is_library(Path(text).expanduser()):
        raise argparse.ArgumentTypeError(f"{text!r} is not an LDraw parts library (no parts/ folder in it); "
                                         + INSTALL_HINT)
    return text


def add_ldraw_library(p) -> None:
    """The ``--ldraw-library DIR`` option of every command that reads a model."""
    p.add_argument(
        "--ldraw-library", metavar="DIR", default=None, type=_library_dir,
        help="LDraw parts library that parts beyond the 8 catalogue bricks (plates, slopes, wheels, ...) are "
             "resolved in, as fixed parts (default: $LDRAWDIR, else /usr/share/ldraw)",
    )


def check_output(path: str | Path) -> Path:
    """Check before any work that ``path`` can be written (its folder must exist); the file
    that will be replaced (a symbolic link's target) is returned."""
    return _check_output(path, create_parents=False)


def check_figure(path: str | Path) -> Path:
    """:func:`check_output` for an image: also its extension must name a format matplotlib writes."""
    return check_figure_path(path)


# --------------------------------------------------------------------------- JSON
def dumps(obj: Any) -> str:
    """Strict JSON (two-space indent): NaN and infinities are written as ``null``."""
    return jsonio.dumps(obj, indent=2)


def print_json(obj: Any) -> None:
    sys.stdout.write(dumps(obj) + "\n")
