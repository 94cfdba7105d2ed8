"""``complete --inventory``: the bundled chair completed with only the bricks a BrickLink XML lists,
their colours, the shortfall, the inventory left per step, and an unreadable inventory refused."""

from __future__ import annotations

import csv
import json
from collections import Counter
from pathlib import Path

from assemblycomplete.evaluation.instructions.inventory import read_inventory

from assemblycomplete.cli.main import main

REPO = Path(__file__).resolve().parents[2]
CHAIR = REPO / "examples" / "chair_no_backrest.ldr"
# the chair's backrest is 4 x 1x4 and 6 x 1x2; greedy towards the whole chair uses 5 x 1x4 and 2 x 2x4
XML = """<INVENTORY>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3004</ITEMID><COLOR>11</COLOR><MINQTY>6</MINQTY><CONDITION>X</CONDITION></ITEM>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3010</ITEMID><COLOR>5</COLOR><MINQTY>2</MINQTY><CONDITION>X</CONDITION></ITEM>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3010</ITEMID><COLOR>7</COLOR><MINQTY>1</MINQTY><CONDITION>X</CONDITION></ITEM>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3023</ITEMID><COLOR>5</COLOR><MINQTY>4</MINQTY><CONDITION>X</CONDITION></ITEM>
</INVENTORY>
"""
PLAN = ["--reference", "chair", "--no-progress", "--", "complete.target_source=library", "complete.evidence=[]"]


def _complete(capsys, *args):
    code = main(["complete", str(CHAIR), *map(str, args)])
    return code, *capsys.readouterr()


def test_bricklink_inventory_completes_with_only_the_listed_bricks(tmp_path, capsys):
    inv = tmp_path / "mine.xml"
    inv.write_text(XML, encoding="utf-8")
    out = tmp_path / "o"
    code, text, err = _complete(capsys, "--inventory", inv, "--json", "--out", out, "--instructions", "--renderer",
                                "builtin", *PLAN)
    assert code == 0, err
    summary = json.loads(text)
    assert summary["bricks_added"] > 0 and summary["final_s_com"] > summary["initial_s_com"]
    stock = read_inventory(inv).stock  # {(type, LDraw colour): count}
    with open(out / "parts.csv", newline="") as f:
        added = Counter({(r["brick"], int(r["ldraw_colour"])): int(r["added"]) for r in csv.DictReader(f)
                         if int(r["added"])})
    assert sum(added.values()) == summary["bricks_added"]
    assert all(stock.get(key, 0) >= n for key, n in added.items()), (added, stock)  # only listed bricks, colours
    # the .ldr carries the same colours: every added line's colour is one the inventory lists for its part
    ldr = [ln.split() for ln in (out / "completed.ldr").read_text().splitlines() if ln.startswith("1 ")]
    listed = {("3004", "0"), ("3010", "4"), ("3010", "1")}
    assert all((p[-1][:-4], p[1]) in listed for p in ldr[70:]) and len(ldr) == 70 + summary["bricks_added"]
    m = json.loads((out / "metrics.json").read_text())["metrics"]["inventory"]
    assert m["counts"]["1x2"] == 6 and m["counts"]["1x4"] == 3 and m["counts"]["2x4"] == 0
    assert [(u["part"], u["count"], u["line"]) for u in m["unusable"]] == [("3023", 4, 5)]
    assert m["left"] == {k: m["counts"][k] - m["used"][k] for k in m["counts"]}
    # a type ran out, so the shortfall is what the unlimited completion needs beyond the stock
    assert m["shortfall_bricks"] == sum(m["shortfall"].values()) > 0
    short = read_inventory(out / "shortfall.xml")  # a BrickLink wanted list, readable as an inventory
    assert short.counts() == {k: m["shortfall"].get(k, 0) for k in m["counts"]}
    from assemblycomplete.evaluation.episode_log import read_episode

    steps = read_episode(out / "episode.mcap").steps
    assert len(steps) == summary["bricks_added"]
    left = [s["inventory_left"] for s in steps]
    assert left[-1] == m["left"] and sum(left[0].values()) == sum(m["counts"].values()) - 1
    # the instructions say under each step what is left, by colour: at the end what metrics.json says
    page = (out / "instructions.html").read_text()
    lines = [ln.split("left in the inventory: ")[1].split("<")[0] for ln in page.split("\n") if "left in the inventory" in ln]
    assert len(lines) == page.count('class="step" id="step-') and lines
    assert lines[-1].startswith(f"1x2: {m['left']['1x2']} (Black {m['left']['1x2']}); 1x4: {m['left']['1x4']} (")


def test_unreadable_inventory_is_an_error_naming_file_and_line(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("part,colour,count\n3004,Red,2\n3010,Red,lots\n", encoding="utf-8")
    out = tmp_path / "o"
    code, text, err = _complete(capsys, "--inventory", bad, "--out", out, *PLAN)
    assert code == 2 and text == ""
    assert err.strip() == f"error: {bad}: line 3: the count must be a whole number, got 'lots'"
    assert not out.exists()  # nothing written
