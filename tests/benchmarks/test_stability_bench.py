"""The stability benchmark (``assemblycomplete bench stability``): its clutch cases at small size."""

from __future__ import annotations

from assemblycomplete.geometry.stability.certificate import compression_forces
from assemblycomplete.geometry.stability.model import BrickArrays, geometry


def test_bench_table_and_shelf_need_clutch_and_cases_agree_with_reference():
    """The benchmark's other clutch cases at small size: no certificate, stable under both
    rules, and its case helpers report the fast path beside the reference with the same answer."""
    from assemblycomplete.benchmarks.stability import clutch_case, shelf, table

    small_table = table(width=12, depth=8, leg_height=2, top=2)
    small_shelf = shelf(length=8, depth=6, height=10, shelves=(4,))
    for asm in (small_table, small_shelf):
        ba = BrickArrays.from_bricks(asm.bricks)
        assert compression_forces(ba, geometry(ba, asm.index)) is None
    figures = clutch_case("t_", small_table, small_table) | clutch_case("s_", small_shelf, small_shelf)
    same = {k: v for k, v in figures.items() if k.endswith("same_answer")}
    assert len(same) == 8 and all(same.values())
    assert figures["t_oneshot_stable"] and figures["s_lower_bound_oneshot_stable"]
    assert figures["t_incremental_pushes"] == min(20, len(small_table) - 1)
    assert len(table()) == 642 and len(shelf()) == 547
