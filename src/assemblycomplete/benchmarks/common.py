"""What the episode harnesses (:mod:`.masks`, :mod:`.policy`, :mod:`.complete`) share."""

from __future__ import annotations

import os
import statistics
from typing import Any


def median_ms(values) -> float:
    """The median of ``values`` (seconds) in milliseconds."""
    return 1000.0 * statistics.median(values)


def library_file(name: str):
    """The library object ``name`` (:func:`assemblycomplete.library.find`)."""
    from assemblycomplete.library import find

    return find(name)


def machine_load() -> dict[str, Any]:
    """How busy the machine is as a benchmark starts: the 1-, 5- and 15-minute load averages
    and the CPUs this process may use. A figure from a shared machine is read against them (a
    load above the CPUs means the wall times include waiting; the CPU times do not)."""
    from assemblycomplete.core.processes import available_cpus

    return {"load_average_at_start": [round(x, 2) for x in os.getloadavg()], "cpus_available": available_cpus()}
