"""Inventory files (BrickLink XML, parts.csv, part,colour,count CSV) and the colour rule of added bricks."""

from __future__ import annotations

import pytest
from assemblycomplete.core.errors import FormatError
from assemblycomplete.evaluation.instructions import stock_text
from assemblycomplete.evaluation.instructions.colouring import DEFAULT_COLOUR, colour_added, contact_colours
from assemblycomplete.evaluation.instructions.inventory import read_inventory
from assemblycomplete.geometry import Assembly, Brick

XML = """<INVENTORY>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3001</ITEMID><COLOR>5</COLOR><QTY>3</QTY></ITEM>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3001</ITEMID><COLOR>11</COLOR><MINQTY>2</MINQTY></ITEM>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3001</ITEMID><COLOR>5</COLOR><MINQTY>1</MINQTY></ITEM>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3005</ITEMID><MINQTY>4</MINQTY></ITEM>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3023</ITEMID><COLOR>5</COLOR><MINQTY>7</MINQTY></ITEM>
  <ITEM><ITEMTYPE>S</ITEMTYPE><ITEMID>10696-1</ITEMID><MINQTY>1</MINQTY></ITEM>
</INVENTORY>
"""


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_bricklink_xml_counts_per_type_are_sums_over_colours(tmp_path):
    inv = read_inventory(_write(tmp_path, "inv.xml", XML))
    assert inv.stock == {("2x4", 4): 4, ("2x4", 0): 2, ("1x1", None): 4}  # BrickLink 5 = Red (4), 11 = Black (0)
    counts = inv.counts()
    assert counts["2x4"] == 6 and counts["1x1"] == 4 and counts["1x2"] == 0 and len(counts) == 8
    assert [(u.part, u.count, u.line) for u in inv.unusable] == [("3023", 7, 6), ("10696-1", 1, 7)]
    assert inv.summary()["unusable"][0]["why"] == "not one of the 8 catalogue bricks"


def test_parts_csv_and_simple_csv(tmp_path):
    parts = ("ldraw_part,description,brick,ldraw_colour,colour_name,bricklink_colour,given,added,total\n"
             "3005,Brick 1 x 1,1x1,2,Green,6,12,0,12\n3004,Brick 1 x 2,1x2,4,Red,5,0,2,2\n")
    inv = read_inventory(_write(tmp_path, "parts.csv", parts))
    assert inv.stock == {("1x1", 2): 12, ("1x2", 4): 2}
    simple = "part,colour,count\n3001.dat,Light Bluish Gray,2\n2x4,Light_Bluish_Grey,1\n3010,,5\n3039,Red,1\n"
    inv = read_inventory(_write(tmp_path, "mine.csv", simple))
    assert inv.stock == {("2x4", 71): 3, ("1x4", None): 5}
    assert [u.part for u in inv.unusable] == ["3039"]
    inv = read_inventory(_write(tmp_path, "noheader.csv", "3003,15,4\n"))
    assert inv.stock == {("2x2", 15): 4}


@pytest.mark.parametrize("name,text,line,words", [
    ("bad.xml", "<INVENTORY>\n<ITEM><ITEMID>3001</ITEMID><MINQTY>2</MINQTY>\n</INVENTORY>\n", 3, "not well-formed"),
    ("bad.xml", "<INVENTORY>\n\n<ITEM><ITEMID>3001</ITEMID></ITEM></INVENTORY>", 3, "without QTY"),
    ("bad.xml", "<INVENTORY>\n<ITEM><ITEMID>3001</ITEMID>\n<MINQTY>two</MINQTY></ITEM></INVENTORY>", 3, "whole number"),
    ("bad.xml", "<?xml version='1.0'?>\n<html><body/></html>", 2, "the root element is <html>"),
    ("bad.xml", "<!DOCTYPE INVENTORY [\n<!ENTITY a 'aaaa'>]>\n<INVENTORY>&a;</INVENTORY>", 2, "entity declarations"),
    ("empty.csv", "\n  \n", 1, "the file is empty"),
    ("bad.csv", "part,colour,count\n3001,4,2\n3001,4\n", 3, "2 fields"),
    ("bad.csv", "part,colour,count\n3001,Octarine,2\n", 2, "unknown colour"),
    ("bad.csv", "part,colour,count\n3001,4,-1\n", 2, "whole number"),
    ("bad.csv", "part,colour,count\n3001,4,\u0663\n", 2, "whole number"),  # (Arabic-Indic three: ASCII digits only)
])
def test_unreadable_inventory_names_file_and_line(tmp_path, name, text, line, words):
    p = _write(tmp_path, name, text)
    with pytest.raises(FormatError) as err:
        read_inventory(p)
    assert err.value.file == str(p) and err.value.line == line and words in str(err.value)
    assert str(err.value).startswith(f"{p}: line {line}: ")


def _tower() -> Assembly:
    """A red 2x4 on the plate, a blue 2x4 beside it; then two added bricks."""
    return Assembly((12, 12, 4), [Brick("2x4", 0, 0, 0), Brick("2x4", 2, 0, 0),
                                  Brick("2x4", 0, 0, 1), Brick("2x2", 8, 8, 0)])


def test_colour_rule_neighbours_then_most_plentiful():
    model = _tower()
    # the 2x4 on top touches the red one (8 faces below) and nothing else
    assert contact_colours(model, 2, [4, 1]) == [4]
    plain = colour_added(model, 2, [4, 1])
    assert plain.colours == [4, 1, 4, DEFAULT_COLOUR]  # no inventory: the touched colour, else red
    stock = {("2x4", 1): 1, ("2x4", 15): 3, ("2x2", 14): 2, ("2x2", 0): 2}
    c = colour_added(model, 2, [4, 1], stock)
    # no red 2x4 in the stock: the most plentiful 2x4 colour (White); the 2x2: Black and Yellow tie, lower code
    assert c.colours[2:] == [15, 0] and c.taken[2:] == [("2x4", 15), ("2x2", 0)]
    assert c.left[("2x4", 15)] == 2 and c.short(2) == []
    c = colour_added(model, 2, [4, 1], {("2x4", 4): 1})
    assert c.colours[2] == 4 and c.taken[2] == ("2x4", 4)  # the touched colour, in the stock
    c = colour_added(model, 2, [4, 1], {("2x4", 4): 0, ("2x4", 1): 2})
    assert c.colours[2] == 1 and c.short(2) == [3]  # no 2x2 at all: not from the stock
    assert stock_text(c.left) == "2x4: 1 (Blue 1, Red 0)"  # by LDraw code


_PIECES = ["<INVENTORY>", "</INVENTORY>", "<ITEM>", "</ITEM>", "<ITEMID>3001</ITEMID>", "<COLOR>5</COLOR>",
           "<MINQTY>", "</MINQTY>", "<QTY>2</QTY>", "<!ENTITY x 'y'>", "&x;", "part,colour,count\n", "3001,Red,2\n",
           "3001,,", "\n", ",", "\u0663", "\x00", "9" * 12, "Light Bluish Gray", "\"", "<ITEMTYPE>M</ITEMTYPE>"]


def test_any_input_is_an_inventory_or_a_located_format_error(tmp_path):
    """Fuzzed files: an :class:`Inventory` or a ``FormatError`` naming the file, never another exception."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    path = tmp_path / "fuzz.txt"

    @settings(max_examples=200, deadline=None)
    @given(st.lists(st.sampled_from(_PIECES) | st.text(max_size=4), max_size=12))
    def check(parts):
        path.write_bytes("".join(parts).encode("utf-8", "surrogatepass"))
        try:
            inv = read_inventory(path)
        except FormatError as exc:
            assert exc.file == str(path)
            return
        assert all(n >= 0 for n in inv.stock.values())

    check()
