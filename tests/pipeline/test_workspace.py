"""Placing an input on the workspace: files that state their grid keep their coordinates,
others are centred on the baseplate and stand on layer 0."""

from __future__ import annotations

from assemblycomplete.geometry import Assembly, Brick, formats

from assemblycomplete.pipeline.workspace import load_input, place_input

GRID = (48, 48, 48)


def _model() -> Assembly:
    return Assembly(GRID, [Brick("2x4", 2, 3, 0), Brick("2x4", 2, 3, 1)], name="corner")


def test_a_native_file_keeps_its_coordinates(tmp_path):
    path = tmp_path / "m.json"
    formats.save(_model(), path)
    model, declared = load_input(str(path))
    assert declared
    placed, offset = place_input(model, GRID, file=str(path), keep=declared)
    assert offset == (0, 0, 0) and placed.bricks == _model().bricks


def test_ldraw_without_the_grid_line_is_centred(tmp_path):
    ours = tmp_path / "ours.ldr"
    formats.save(_model(), ours)  # our LDraw writes the GRID line: kept
    assert load_input(str(ours))[1]
    editor = tmp_path / "editor.ldr"  # as an LDraw editor writes it: no project metadata
    editor.write_text("\n".join(line for line in ours.read_text().splitlines() if "!ASSEMBLYCOMPLETE" not in line))
    model, declared = load_input(str(editor))
    assert not declared
    placed, offset = place_input(model, GRID, file=str(editor), keep=declared)
    lo, hi = placed.bounding_box()
    assert lo[2] == 0 and abs((lo[0] + hi[0]) - GRID[0]) <= 1 and abs((lo[1] + hi[1]) - GRID[1]) <= 1
