"""Inventories with repairs and the stage memo: the bricks a repair takes off and puts back are
the input's own (their colours, never the stock's), the instructions show the removals first and
the inventory left per step, and a stage run before with another inventory is not read back."""

from __future__ import annotations

import csv
import json

from assemblycomplete.evaluation.instructions import Instructions
from assemblycomplete.evaluation.instructions.inventory import Inventory
from assemblycomplete.geometry import Brick
from assemblycomplete.geometry.formats import ldraw
from assemblycomplete.geometry.stability.removal import without
from assemblycomplete.library import find

from assemblycomplete.cli.main import main
from assemblycomplete.pipeline.complete import run_completion
from assemblycomplete.pipeline.hydra_config import compose
from assemblycomplete.pipeline.inventory import Given, report
from tests.conftest import LDRAW_DATA
from tests.geometry.test_stability_removal import cantilever

RED, BLUE, WHITE = 4, 1, 15


def _put_back_case():
    """The cantilever with its tip taken off, a 1x1 pillar under the arm built, the tip put back."""
    asm = cantilever(8)
    tip = asm[10]
    final = without(asm, [10])
    for z in range(3):
        final.add(Brick("1x1", 12, 0, z))
    final.add(tip)
    colours = [RED] * 3 + [BLUE] * 8
    return asm, tip, final, colours


def test_a_brick_put_back_keeps_its_colour_and_takes_nothing_from_the_stock():
    asm, tip, final, colours = _put_back_case()
    inv = Inventory(file="mine.csv")
    inv.add("1x1", WHITE, 3)
    rep = report(final, Given(list(asm.bricks), colours, [tip], 1), [], inv)
    assert rep.n_given == 10 and rep.n_back == 1
    assert rep.colouring.colours == [RED] * 3 + [BLUE] * 7 + [WHITE] * 3 + [BLUE]
    assert rep.colouring.taken[-1] is None and rep.short == []  # the tip: not the stock's, not short
    assert rep.taken_off_colours == [BLUE]
    m = rep.metrics(final)["inventory"]
    assert m["used"]["1x1"] == 3 and m["used"]["1x4"] == 0
    assert m["left"]["1x1"] == 0 and m["left"]["1x4"] == 0 and m["shortfall_bricks"] == 0
    # the instructions: the tip off first, the pillar from the stock, the tip back in its own step
    ins = Instructions.plan(final, rep.colouring.colours, rep.n_given, taken_off=[tip],
                            taken_off_colours=rep.taken_off_colours, put_back=1, stock=rep.stock,
                            taken=rep.colouring.taken)
    lefts = ins.left_after_steps()
    assert len(lefts) == len(ins.steps) and ins.is_put_back(len(ins.steps))
    assert lefts[-1] == lefts[-2] == {("1x1", WHITE): 0}
    rows = list(csv.DictReader(ins.steps_csv().splitlines()))
    assert (rows[0]["action"], rows[0]["ldraw_part"], rows[0]["ldraw_colour"]) == ("take_off", "3010", str(BLUE))
    assert [r["action"] for r in rows if r["step"] == str(len(ins.steps))] == ["put_back"]
    arm = next(r for r in ins.rows() if r.piece.brick == "1x4")
    assert (arm.given, arm.added, arm.taken_off, arm.put_back, arm.total) == (8, 0, 1, 1, 8)


def test_a_brick_the_removal_action_took_off_goes_back_into_the_stock():
    """``env.removal``: the input's brick taken off is the builder's again, in its colour."""
    asm, tip, _, colours = _put_back_case()
    final = without(asm, [10])
    final.add(Brick("1x4", 20, 0, 0, ori=1))  # elsewhere: the brick taken off, placed again
    rep = report(final, Given(list(asm.bricks), colours), [tip], Inventory(file="none.csv"))
    assert rep.n_given == 10 and rep.colouring.colours[-1] == BLUE and rep.short == []
    m = rep.metrics(final)["inventory"]
    assert m["used"]["1x4"] == 1 and m["left"]["1x4"] == 0


def test_a_repaired_input_with_an_inventory(tmp_path, capsys):
    """Without columns (``complete.repair_supports=false``) the cantilever loses its tip (the
    input's, a red 1x4): the inventory's one blue 1x4 stays
    unused, the added bricks are the stock's, removals first, the stock left under each step."""
    asm = cantilever(8, grid=(48, 48, 48), x0=10, y0=10)
    src, tgt = tmp_path / "c.ldr", tmp_path / "t.ldr"
    src.write_text(ldraw.dumps(asm), encoding="utf-8")
    target = asm.copy()
    for z in range(3):  # a tower of 1x2s beside the column: bricks the inventory has
        target.add(Brick("1x2", 10, 12, z))
    tgt.write_text(ldraw.dumps(target), encoding="utf-8")
    inv = tmp_path / "mine.csv"
    inv.write_text("part,colour,count\n1x4,Blue,1\n1x2,Green,5\n2x2,Red,5\n", encoding="utf-8")
    out = tmp_path / "o"
    code = main(["complete", str(src), "--target", str(tgt), "--json", "--out", str(out), "--no-progress",
                 "--ldraw-library", str(LDRAW_DATA / "library"), "--inventory", str(inv), "--instructions",
                 "--renderer", "builtin", "--", "env.tol=0", "complete.repair_supports=false"])
    text, err = capsys.readouterr()
    assert code == 0, err
    res = json.loads(text)
    assert res["repair"]["method"] == "removal" and res["repair"]["removed"] == 1 and res["bricks_added"] > 0
    m = json.loads((out / "metrics.json").read_text())["metrics"]["inventory"]
    assert m["used"]["1x4"] == 0 and m["left"]["1x4"] == 1  # the tip taken off is not the stock's
    assert sum(m["used"].values()) == res["bricks_added"] and m["left"] == {k: m["counts"][k] - m["used"][k]
                                                                            for k in m["counts"]}
    steps = list(csv.DictReader((out / "steps.csv").open()))
    assert (steps[0]["action"], steps[0]["ldraw_part"], steps[0]["ldraw_colour"]) == ("take_off", "3010", str(RED))
    added = [r for r in steps if r["action"] == "add"]
    assert added and all(r["ldraw_part"] == "3004" and r["ldraw_colour"] == "2" for r in added)  # green 1x2s
    page = (out / "instructions.html").read_text()
    assert page.index("First: take these bricks off") < page.index("Start: the given structure")
    lefts = [ln.split("left in the inventory: ")[1].split("<")[0] for ln in page.split("\n") if "left in the inventory" in ln]
    assert len(lefts) == page.count('class="step" id="step-')
    assert lefts[-1].startswith(f"1x2: {m['left']['1x2']} (Green {m['left']['1x2']}); 1x4: 1 (Blue 1)")
    from assemblycomplete.evaluation.episode_log import read_episode

    log = read_episode(out / "episode.mcap")
    assert len(log.steps) == res["bricks_added"] >= 3  # (logged as each step was made, not as the run ended)
    assert [s["inventory_left"]["1x2"] for s in log.steps] == list(range(4, 4 - len(log.steps), -1))


def test_a_stage_run_with_another_inventory_is_not_read_back(tmp_path):
    from assemblycomplete.pipeline.stages import forget_episodes

    forget_episodes()
    pick = [f"complete.input='{find('chair_tiny_no_backrest').path}'", "experiment=complete", "env.stability=off",
            "complete.log=false", "complete.jobs=1", "complete.reference=chair_tiny"]
    free = run_completion(compose(pick))
    inv = tmp_path / "few.csv"
    inv.write_text("part,colour,count\n1x2,Red,1\n", encoding="utf-8")
    few = run_completion(compose([*pick, f"complete.inventory='{inv}'"]))
    added = few.final.bricks[few.bricks_kept:]
    assert len(added) <= 1 and all(b.type == "1x2" for b in added)
    assert free.metrics["bricks_added"] > len(added)
    forget_episodes()

