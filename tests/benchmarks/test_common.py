"""What every benchmark reports beside its figures: how busy the machine was as it started."""

from __future__ import annotations

import os

from assemblycomplete.core.processes import available_cpus

from assemblycomplete.benchmarks.common import machine_load


def test_the_load_at_the_start_and_the_cpus_are_reported():
    load = machine_load()
    assert set(load) == {"load_average_at_start", "cpus_available"}
    one, five, fifteen = load["load_average_at_start"]
    assert all(isinstance(x, float) and x >= 0 for x in (one, five, fifteen))
    assert abs(one - os.getloadavg()[0]) < 5  # the 1-minute average, as the system reports it
    assert load["cpus_available"] == available_cpus() >= 1
