"""Comparing a rebuilt library file with the committed one: exact on every decision, tolerant
on the floats a solver computes.

The library files are meant to rebuild byte for byte, and on the machine that made them they
do. Their floats come from the stability LP (``metadata.stability.max_score``, stored rounded to
3 decimals) and from ratios (``legolize.bridged_ratio``, 4 decimals); on another CPU the LP's
last bits can differ, and a value on a rounding boundary then prints one unit apart. So: the
same bytes pass; otherwise every key, string, integer, boolean and list length must be
identical (the bricks, which bricks collapse, ``stable``), and each float within
:data:`FLOAT_TOL` of the committed one.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

FLOAT_TOL = 1e-3 + 1e-9
"""One unit of the coarsest stored rounding (3 decimals), plus 1e-9 for the float's own
representation: a solver's noise moves a stored value by at most one rounding step."""


def differences(got: Any, want: Any, where: str = "") -> list[str]:
    """Where ``got`` and ``want`` (parsed JSON) differ beyond :data:`FLOAT_TOL`."""
    if isinstance(want, float) or isinstance(got, float):
        ok = (isinstance(got, (int, float)) and isinstance(want, (int, float)) and not isinstance(got, bool)
              and not isinstance(want, bool) and (got == want or abs(got - want) <= FLOAT_TOL))
        if isinstance(got, float) and isinstance(want, float) and math.isnan(got) and math.isnan(want):
            ok = True
        return [] if ok else [f"{where}: {got!r} != committed {want!r}"]
    if type(got) is not type(want):
        return [f"{where}: {got!r} != committed {want!r}"]
    if isinstance(want, dict):
        if sorted(got) != sorted(want):
            return [f"{where}: keys {sorted(got)} != committed {sorted(want)}"]
        return [d for k in want for d in differences(got[k], want[k], f"{where}.{k}")]
    if isinstance(want, list):
        if len(got) != len(want):
            return [f"{where}: {len(got)} items != committed {len(want)}"]
        return [d for i, (a, b) in enumerate(zip(got, want)) for d in differences(a, b, f"{where}[{i}]")]
    return [] if got == want else [f"{where}: {got!r} != committed {want!r}"]


def assert_same_library_file(got: Path, want: Path) -> None:
    a, b = Path(got).read_bytes(), Path(want).read_bytes()
    if a == b:
        return
    if Path(want).suffix != ".json":
        raise AssertionError(f"{got.name}: not byte-identical to the committed file")
    found = differences(json.loads(a), json.loads(b), Path(want).name)
    assert not found, "\n".join(found[:10])
