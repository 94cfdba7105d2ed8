"""The similarity benchmark (``assemblycomplete bench similarity``): its structures and a tiny run."""

from __future__ import annotations

from assemblycomplete.geometry.similarity import connected_components, density

from assemblycomplete.benchmarks.similarity import build_structure


def test_structures_are_deterministic_and_realistic():
    a = build_structure("house", 5, bricks=200)
    assert a == build_structure("house", 5, bricks=200)
    assert a != build_structure("house", 6, bricks=200)
    assert 200 <= len(a) < 260
    assert connected_components(a.occupancy) == 1  # solid walls on a floor: one piece
    assert density(a.occupancy) > 0.15


def test_benchmark_runs_and_agrees():
    from assemblycomplete.benchmarks.similarity import run

    figures = run(repeats=1, reference_repeats=1, reference_candidates=3)
    for key in ("median_ms", "reference_median_ms", "ratio", "same_answer", "bricks", "voxels", "repeats"):
        assert key in figures
    assert figures["same_answer"] is True and figures["candidates_same_answer"] is True
    assert all(700 <= n <= 900 for n in figures["bricks"])
    assert figures["bricks"][0] != figures["bricks"][1] or figures["voxels"][0] != figures["voxels"][1]
    assert figures["candidates"] > 1000 and figures["state_bricks"] == 600
    assert 0.0 < figures["s_com"] < 1.0
