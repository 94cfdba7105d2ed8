"""Independent parameter draws for the library's objects.

Each drawn library object has its own :class:`Draw`, keyed by its name: every parameter
is a separate draw (``Draw("chair_3").integer("width", 5, 11)``), computed from the
SHA-256 of ``"<key>/<parameter>"``. The values depend on nothing but the strings, so they
are the same on every machine, Python and NumPy version (a rebuild of the library is byte
for byte the same), and no two objects share their parameters by construction (each name
gives its own stream). The per-category parameter spaces are the ``draw_<category>``
functions beside the generators (:data:`.generators.DRAWS`).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from typing import TypeVar

T = TypeVar("T")


class Draw:
    """Deterministic, independent draws for one object (``key``)."""

    def __init__(self, key: str) -> None:
        self.key = str(key)

    def unit(self, name: str) -> float:
        """A number in ``[0, 1)`` for the parameter ``name``."""
        digest = hashlib.sha256(f"{self.key}/{name}".encode()).digest()
        return int.from_bytes(digest[:8], "big") / 2.0**64

    def uniform(self, name: str, lo: float, hi: float) -> float:
        """Uniform on ``[lo, hi)``, rounded to 3 decimals (the value is stored in the library files)."""
        return round(lo + (hi - lo) * self.unit(name), 3)

    def log_uniform(self, name: str, lo: float, hi: float) -> float:
        """Log-uniform on ``[lo, hi)`` (sizes: as many halvings as doublings), 3 decimals."""
        return round(math.exp(math.log(lo) + (math.log(hi) - math.log(lo)) * self.unit(name)), 3)

    def integer(self, name: str, lo: int, hi: int) -> int:
        """Uniform on the integers ``lo .. hi`` (both included)."""
        lo, hi = int(lo), int(hi)
        if hi < lo:
            raise ValueError(f"empty range {lo}..{hi} for {name!r}")
        return lo + min(hi - lo, int(self.unit(name) * (hi - lo + 1)))

    def choice(self, name: str, options: Sequence[T]) -> T:
        return options[min(len(options) - 1, int(self.unit(name) * len(options)))]

    def chance(self, name: str, p: float) -> bool:
        return self.unit(name) < p
