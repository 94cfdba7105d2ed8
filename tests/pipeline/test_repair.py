"""Repair in the main job: an input that does not stand loses the fewest bricks, is completed and
gets them back where they stand; a fixed part is never taken off; a standing input is untouched."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from assemblycomplete.geometry import Assembly, Brick, formats
from assemblycomplete.geometry.formats import ldraw
from assemblycomplete.geometry.stability import analyze

from assemblycomplete.cli.main import main
from tests.conftest import LDRAW_DATA
from tests.geometry.test_stability_removal import cantilever, tower_on_tip, with_plate_on

GRID = (48, 48, 48)


def _write(asm: Assembly, path: Path) -> Path:
    path.write_text(ldraw.dumps(asm), encoding="utf-8")
    return path


def _complete(capsys, src: Path, target: Path, out: Path, *extra: str, overrides: tuple[str, ...] = ()) -> dict:
    code = main(["complete", str(src), "--target", str(target), "--json", "--out", str(out), "--no-progress",
                 "--ldraw-library", str(LDRAW_DATA / "library"), *extra, "--", "env.tol=0", *overrides])
    text, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(text)


def test_a_collapsing_cantilever_is_repaired_with_the_fewest_removals(tmp_path, capsys):
    """The arm collapses at its root, the target is the cantilever itself and no columns may be
    added (``complete.repair_supports=false``): the tip comes off (the fewest), and its cells are
    built as far as they stand."""
    asm = cantilever(8, grid=GRID, x0=10, y0=10)
    target = asm.copy()
    src = _write(asm, tmp_path / "cantilever.ldr")
    tgt = _write(target, tmp_path / "target.ldr")
    res = _complete(capsys, src, tgt, tmp_path / "o", "--instructions", "--renderer", "builtin",
                    overrides=("complete.repair_supports=false",))
    assert res["input_stable"] is False and res["stable"] is True
    assert res["repair"]["method"] == "removal" and res["repair"]["removed"] == 1  # the fewest: the tip alone
    o = tmp_path / "o"
    m = json.loads((o / "metrics.json").read_text())
    rep = m["metrics"]["repair"]
    assert rep["repaired"] and rep["minimal"] and rep["removed"] == [{"type": "1x4", "x": 24, "y": 10, "z": 4, "ori": 1}]
    assert len(rep["put_back"]) + len(rep["not_put_back"]) == 1
    # the re-imported model stands, and holds the input less what did not go back
    back = formats.load(o / "completed.ldr")
    assert analyze(back).stable
    kept = {b.pose() for b in asm} - {Brick(**r).pose() for r in rep["not_put_back"]}
    assert kept <= {b.pose() for b in back}
    assert back.metadata["bricks_given"] == len(asm) - 1 and back.metadata["bricks_taken_off"] == rep["removed"]
    # the instructions: the removals first
    steps = list(csv.DictReader((o / "steps.csv").open()))
    assert steps[0]["action"] == "take_off" and steps[0]["step"] == "0" and steps[0]["ldraw_part"] == "3010"
    assert [s["action"] for s in steps[1:]].count("take_off") == 0
    html = (o / "instructions.html").read_text()
    assert html.index("First: take these bricks off") < html.index("Start: the given structure")
    parts = list(csv.DictReader((o / "parts.csv").open()))
    assert sum(int(r["taken_off"]) for r in parts) == 1
    assert sum(int(r["total"]) for r in parts) == len(back)
    from assemblycomplete.evaluation.episode_log import read_episode

    log = read_episode(o / "episode.mcap")
    assert log.episode["input"]["taken_off"] == rep["removed"] and log.result["repair"]["removed"] == rep["removed"]


def test_a_house_like_input_is_propped_up_or_loses_only_its_tower(tmp_path, capsys):
    """Twelve bricks hang on the one collapsing brick and the target is the input itself (nothing
    it holds can be added). With columns allowed (the default) a column under the arm makes it
    stand and nothing is taken off; without, the fewest bricks a builder can lift off come off,
    the tower on the tip (five), not the arm, and none can go back. Both results stand."""
    asm = tower_on_tip(grid=GRID, x0=10, y0=10)
    src = _write(asm, tmp_path / "house.ldr")
    res = _complete(capsys, src, src, tmp_path / "on")
    assert res["input_stable"] is False and res["stable"] is True
    rep = json.loads((tmp_path / "on" / "metrics.json").read_text())["metrics"]["repair"]
    assert rep["method"] == "supports" and rep["removed"] == [] and rep["repaired"] and rep["supports"]
    back = formats.load(tmp_path / "on" / "completed.ldr")
    assert analyze(back).stable and {b.pose() for b in asm} <= {b.pose() for b in back}
    column = {Brick(**r).pose() for r in rep["supports"]}
    assert column <= {b.pose() for b in back} and not column & {b.pose() for b in asm}
    assert res["bricks_added"] >= len(column)

    res = _complete(capsys, src, src, tmp_path / "off", overrides=("complete.repair_supports=false",))
    assert res["input_stable"] is False and res["stable"] is True
    rep = json.loads((tmp_path / "off" / "metrics.json").read_text())["metrics"]["repair"]
    tower = [b.pose() for b in asm.bricks[-5:]]
    off = [Brick(**r).pose() for r in rep["removed"]]
    assert rep["method"] == "removal" and rep["reason"] == "" and rep["collapsing_input"] == 1 and rep["bound"] == 12
    assert set(off) == set(tower)  # the tower, not the arm
    assert rep["put_back"] == [] and len(rep["not_put_back"]) == len(off)
    back = formats.load(tmp_path / "off" / "completed.ldr")
    assert analyze(back).stable and {b.pose() for b in asm} - set(off) <= {b.pose() for b in back}
    from assemblycomplete.pipeline.repair import Repair, repair_line

    line = repair_line(Repair(collapsing_input=1, removed=list(asm.bricks[-len(off):]), method="removal",
                              minimal=rep["minimal"], repaired=True))
    assert line.startswith(f"repair: 1 brick of the input collapsed; took {len(off)} off") and "the result stands" in line


def test_supports_where_the_target_holds_them_take_nothing_off(tmp_path, capsys):
    """A cantilever that collapses at its root, and a target with a pillar under the tip: the
    completion adds the pillar (step 1), the result stands, and no brick is taken off or added
    beyond the target."""
    asm = cantilever(8, grid=GRID, x0=10, y0=10)
    target = asm.copy()
    for z in range(4):
        target.add(Brick("1x2", 26, 10, z, ori=1))
    src, tgt = _write(asm, tmp_path / "c.ldr"), _write(target, tmp_path / "target.ldr")
    res = _complete(capsys, src, tgt, tmp_path / "o")
    assert res["input_stable"] is False and res["stable"] is True and res["bricks_added"] >= 1
    assert res["repair"] == {"method": "additions", "repaired": True, "removed": 0, "put_back": 0}
    back = formats.load(tmp_path / "o" / "completed.ldr")
    assert {b.pose() for b in asm} <= {b.pose() for b in back} and analyze(back).stable
    assert not (back.occupancy & ~target.occupancy).any()


@pytest.mark.parametrize("key,value", [("complete.repair_checks", "0"), ("complete.repair_share", "-1"),
                                       ("complete.repair", "maybe"), ("complete.repair_supports", "3")])
def test_bad_repair_settings_are_one_error(tmp_path, capsys, key, value):
    asm = cantilever(8, grid=GRID, x0=10, y0=10)
    src = _write(asm, tmp_path / "c.ldr")
    code = main(["complete", str(src), "--target", str(src), "--out", str(tmp_path / "o"), "--no-progress",
                 "--", f"{key}={value}"])
    err = capsys.readouterr().err
    assert code == 2 and key in err and not (tmp_path / "o").exists()


def test_no_repair_keeps_the_papers_behaviour(tmp_path, capsys):
    asm = cantilever(8, grid=GRID, x0=10, y0=10)
    src = _write(asm, tmp_path / "cantilever.ldr")
    res = _complete(capsys, src, src, tmp_path / "o", "--no-repair")
    assert res["repair"] is None and res["stable"] is False and res["bricks_added"] == 0


def test_a_fixed_part_is_never_taken_off(tmp_path, capsys):
    """A plate (a fixed foreign part) on the cantilever's tip: the tip stays, and so does the plate."""
    base = cantilever(8, grid=GRID, x0=10, y0=10)
    asm = with_plate_on(base, base[10])
    src = _write(asm, tmp_path / "cantilever.ldr")
    res = _complete(capsys, src, src, tmp_path / "o")
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    rep = m["metrics"]["repair"]
    tip = {"type": "1x4", "x": 24, "y": 10, "z": 4, "ori": 1}
    assert res["input_stable"] is False and tip not in rep["removed"]
    back = formats.load(tmp_path / "o" / "completed.ldr", ldraw_library=str(LDRAW_DATA / "library"))
    assert [f.pose() for f in back.fixed] == [f.pose() for f in asm.fixed]
    assert Brick(**tip).pose() in {b.pose() for b in back}


@pytest.mark.parametrize("arm", [5])
def test_a_standing_input_gives_the_same_result_with_repair_on_and_off(tmp_path, capsys, arm):
    asm = cantilever(arm, grid=GRID, x0=10, y0=10)
    target = cantilever(arm + 2, grid=GRID, x0=10, y0=10)
    src = _write(asm, tmp_path / "c.ldr")
    tgt = _write(target, tmp_path / "t.ldr")
    on = _complete(capsys, src, tgt, tmp_path / "on")
    off = _complete(capsys, src, tgt, tmp_path / "off", "--no-repair")
    assert on["input_stable"] is True and on["repair"] is None and on["bricks_added"] > 0
    drop = ("seconds", "outputs")
    assert {k: v for k, v in on.items() if k not in drop} == {k: v for k, v in off.items() if k not in drop}
    assert (tmp_path / "on" / "completed.ldr").read_bytes() == (tmp_path / "off" / "completed.ldr").read_bytes()
    m_on, m_off = (json.loads((tmp_path / d / "metrics.json").read_text())["metrics"] for d in ("on", "off"))
    timing = {"stage_seconds"}
    assert {k: v for k, v in m_on.items() if k not in timing} == {k: v for k, v in m_off.items() if k not in timing}


def test_bricks_go_back_once_what_holds_them_is_built():
    from assemblycomplete.pipeline.repair import put_back

    asm = cantilever(8)
    tip = asm[10]
    built = asm.copy()
    built.pop()
    assert put_back(built.copy(), [tip], "stablelego") == []  # nothing holds it yet
    for z in range(3):  # a pillar under the arm's last brick but one
        built.add(Brick("1x1", 12, 0, z))
    done = built.copy()
    assert put_back(done, [tip], "stablelego") == [tip] and done[len(done) - 1] == tip and analyze(done).stable
    covered = built.copy()
    covered.add(Brick("1x2", 14, 0, 4, ori=1))  # the tip's cells built over: it cannot go back
    assert put_back(covered, [tip], "stablelego") == []


def test_a_removal_whose_completion_does_not_stand_is_not_kept(tmp_path, capsys):
    """With the stability mode off nothing keeps the completion standing: the arm is built on past
    the tip that came off, so taking it off gained nothing and step 1's result is kept."""
    asm = cantilever(8, grid=GRID, x0=10, y0=10)
    src = _write(asm, tmp_path / "c.ldr")
    tgt = _write(cantilever(12, grid=GRID, x0=10, y0=10), tmp_path / "t.ldr")
    res = _complete(capsys, src, tgt, tmp_path / "o", "--stability", "off", overrides=("complete.repair_supports=false",))
    rep = json.loads((tmp_path / "o" / "metrics.json").read_text())["metrics"]["repair"]
    assert res["stable"] is False and rep["method"] == "additions" and rep["removed"] == []
    assert rep["reason"] == "taking 1 brick off did not make the result stand either"
    back = formats.load(tmp_path / "o" / "completed.ldr")
    assert {b.pose() for b in asm} <= {b.pose() for b in back}


def test_with_a_time_limit_the_first_attempt_leaves_the_repair_its_share():
    """``complete.repair_share`` (0.2) of a 60 s limit is the repair's: the first attempt at an input
    that does not stand runs under 48 s, the limit is the run's again afterwards; a standing input's
    run sees the whole limit."""
    from types import SimpleNamespace

    from assemblycomplete.pipeline.budget import forget_analyses
    from assemblycomplete.pipeline.repair import complete_with_repair

    class Clock:
        limit = 60.0

        def left(self):
            return self.limit

        def remaining(self):
            return None

        def total(self):
            return 1.0

    seen = []

    def run(start, hooks, removed):
        seen.append(clock.limit)
        final = start.copy()
        for z in range(4):  # a pillar under the tip: the result stands
            final.add(Brick("1x2", 16, 0, z, ori=1))
        return SimpleNamespace(timed_out=False), final, None, 0.0, 0.0, []

    forget_analyses()
    clock = Clock()
    outcome, res, repair = complete_with_repair(cantilever(8), run, (None, None, None), "stablelego", clock, True,
                                                (32, 0.2, True))
    assert seen == [pytest.approx(48.0)] and clock.limit == 60.0
    assert res.stable is False and repair.method == "additions" and analyze(outcome[1]).stable
    complete_with_repair(cantilever(5), run, (None, None, None), "stablelego", clock, True, (32, 0.2, True))
    assert seen[-1] == 60.0
