"""The time limit covers the whole run, large models are drawn at a bounded cost, and a run that
timed out says so (summary, ``--json``, ``metrics.json``, the run record).

Before: a 5,200-brick input spent minutes drawing ``before_after.png`` (``ax.voxels`` of the
target, a box per brick), outside the time limit; the stability analyses after the episode
were not limited either; a run stopped by its limit printed "... 0 added" like any other.
"""

from __future__ import annotations

import json
import time
from types import SimpleNamespace

import matplotlib
import pytest
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick

from assemblycomplete.cli.main import main
from assemblycomplete.pipeline.budget import NotAnalysed, analysed, forget_analyses, grace
from assemblycomplete.pipeline.hydra_config import REPO

matplotlib.use("Agg")

EXAMPLE = REPO / "examples" / "chair_no_backrest.ldr"
TARGET = REPO / "examples" / "chair.json"


def scattered(n: int, grid: int = 48, gap: int = 1) -> Assembly:
    """``n`` 2x4 bricks with gaps between them (every face of every brick visible: the worst
    case for drawing), layer upon layer."""
    a = Assembly(grid_size=(grid, grid, grid))
    sx, sy = Brick("2x4", 0, 0, 0, 0).footprint
    z = 0
    while len(a) < n:
        off = z % 2
        for x in range(off, grid - sx + 1, sx + gap):
            for y in range(off, grid - sy + 1, sy + gap):
                if len(a) < n:
                    a.add(Brick("2x4", x, y, z, 0))
        z += 1
    return a


def faces_drawn(ax) -> int:
    return sum(len(c.get_facecolor()) for c in ax.collections)


def test_a_large_model_is_drawn_within_the_face_budget():
    import matplotlib.pyplot as plt
    from assemblycomplete.geometry.render import draw_assembly
    from assemblycomplete.geometry.render_cells import MAX_FACES

    big = scattered(5200)
    fig = plt.figure()
    try:
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        k = draw_assembly(ax, big, title="big")
        assert k >= 1 and 0 < faces_drawn(ax) <= MAX_FACES  # a box per brick would be 6 x 5,200 faces
        assert "drawn simplified" in ax.get_title()
        ax = fig.add_subplot(1, 2, 2, projection="3d")
        small = scattered(40)
        assert draw_assembly(ax, small, title="small") == 0  # small models: every brick, as before
        assert faces_drawn(ax) > 40 and ax.get_title() == "small"
    finally:
        plt.close(fig)


def test_before_after_of_5200_bricks_takes_seconds_not_minutes(tmp_path):
    from assemblycomplete.pipeline.outputs import draw_before_after

    big = scattered(5200)
    result = SimpleNamespace(
        final=big, input=big.copy(), input_file="big.json", target=big.occupancy.copy(),
        reference=SimpleNamespace(name="big", source="file"),
        metrics={"initial_s_com": 1.0, "final_s_com": 1.0}, stability=SimpleNamespace(stable=True))
    t0 = time.perf_counter()
    draw_before_after(result, tmp_path / "before_after.png")
    took = time.perf_counter() - t0
    assert (tmp_path / "before_after.png").stat().st_size > 1000
    assert took < 60, took  # (over 100 s before, on a quiet machine; about 3 s now)


def test_the_final_analyses_are_cut_at_the_limit_and_its_grace():
    model = scattered(30)
    forget_analyses()
    assert isinstance(analysed(model, "stablelego", lambda: 0.0, 5.0), NotAnalysed)
    done = analysed(model, "stablelego", lambda: None, None)
    assert done.stable in (True, False) and len(done.scores) == 30
    assert grace(None) == 0.0 and grace(0.01) == 1.0 and grace(600) == pytest.approx(60.0)


def test_an_analysis_of_the_same_structure_is_read_back():
    """The same structure under the same rule: the same analysis, kept (also when the limit has
    passed since); another brick key, fewer bricks or another rule: analysed again."""
    import dataclasses

    forget_analyses()
    model = scattered(12)
    first = analysed(model, "stablelego", lambda: None, None)
    assert analysed(model.copy(), "stablelego", lambda: 0.0, 5.0) is first
    assert analysed(model, "lower_bound", lambda: None, None) is not first
    renamed = Assembly(model.grid_size)
    for i, b in enumerate(model.bricks):
        renamed.add(dataclasses.replace(b, key="other") if i == 0 else b)
    assert analysed(renamed, "stablelego", lambda: None, None) is not first
    assert analysed(scattered(11), "stablelego", lambda: None, None) is not first
    forget_analyses()
    again = analysed(model, "stablelego", lambda: None, None)
    assert again is not first and again.stable == first.stable and len(again.scores) == 12


@pytest.fixture
def store(tmp_path, monkeypatch):
    runs = tmp_path / "runs"
    monkeypatch.setenv("ASSEMBLYCOMPLETE_RUNS", str(runs))
    return runs


def test_a_timed_out_run_says_so_everywhere(capsys, tmp_path, store):
    out = tmp_path / "short"
    rc = main(["complete", str(EXAMPLE), "--target", str(TARGET), "--out", str(out), "--json", "--no-log",
               "--", "complete.time_limit=0.01"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err  # a partial result is a result (docs/completion.md, "Time limit")
    summary = json.loads(cap.out)
    assert summary["timed_out"] is True and summary["ended"] == "time_limit" and summary["time_limit"] == 0.01
    assert summary["bricks_added"] == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["timed_out"] is True and doc["metrics"]["ended"] == "time_limit"
    record = next(store.glob("*/run.json"))
    metrics = json.loads(record.read_text())["metrics"]
    assert metrics["timed_out"] is True and metrics["ended"] == "time_limit"

    rc = main(["complete", str(EXAMPLE), "--target", str(TARGET), "--out", str(tmp_path / "short2"), "--no-log",
               "--", "complete.time_limit=0.01"])
    text = capsys.readouterr().out
    assert rc == 0 and "stopped at the time limit of 0.01 s after 0 bricks" in text

    rc = main(["complete", str(EXAMPLE), "--target", str(TARGET), "--out", str(tmp_path / "full"), "--json",
               "--no-log"])
    summary = json.loads(capsys.readouterr().out)
    assert rc == 0 and summary["timed_out"] is False and summary["ended"] == "covered"
    assert summary["bricks_added"] > 0


def test_a_tiny_limit_ends_a_large_run_within_the_limit_and_a_small_margin(capsys, tmp_path, store):
    big = tmp_path / "slab.json"
    formats.save(scattered(2000, gap=0), big)  # its stability analysis alone takes tens of seconds here
    limit = 0.5
    t0 = time.perf_counter()
    rc = main(["complete", str(big), "--target", str(big), "--out", str(tmp_path / "o"), "--json", "--no-log",
               "--", f"complete.time_limit={limit}"])
    took = time.perf_counter() - t0
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    summary = json.loads(cap.out)
    assert summary["timed_out"] is True and summary["stable"] is None  # not analysed: the limit passed
    # loading and writing (a bounded figure) are the margin; before: two full analyses, minutes
    # (a generous margin: a loaded 2-core machine is several times slower; the old path took
    # 211 s unloaded)
    assert took < limit + grace(limit) + 90, took


def test_an_lp_solve_stops_at_the_deadline_and_later_solves_are_unlimited():
    from assemblycomplete.geometry.stability import analyze
    from assemblycomplete.geometry.stability.highs import SolveTimeLimit, solve_deadline

    model = scattered(200)  # two layers; shortcuts=False: always an LP (no compression certificate)
    with pytest.raises(SolveTimeLimit), solve_deadline(0.0):
        analyze(model, shortcuts=False)
    with solve_deadline(None):
        assert analyze(model, shortcuts=False).stable in (True, False)
    assert analyze(model, shortcuts=False).stable in (True, False)  # no deadline left behind
