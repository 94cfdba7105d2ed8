"""Putting models on the workspace: the input, a given target, the ground truth.

Placement rule: a model whose file states the workspace's grid (native JSON, or LDraw with the
project's GRID line) keeps its coordinates; any other model (LDraw from an editor, StableLego,
BrickGPT, another grid size) is moved so that its footprint is centred on the baseplate and its
lowest brick stands on layer 0. A target or ground-truth file given beside the input is taken
in the input file's frame: it moves by the same offset.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.geometry import Assembly, Brick, formats


def _fmt(v) -> str:
    return "x".join(str(int(a)) for a in v)


def place_input(model: Assembly, grid_size, *, file: str | None = None, keep: bool = False
                ) -> tuple[Assembly, tuple[int, int, int]]:
    """``model`` on the workspace and the offset it was moved by (see the module's rule).

    ``keep``: whether the model's file stated its grid (:func:`load_input` says); only then, and
    only on the workspace's grid, do coordinates stay. ``file`` names the model in errors."""
    grid = tuple(int(v) for v in grid_size)
    model.require_nonempty(file=file)
    lo, hi = model.bounding_box()
    ext = hi - lo
    if (ext > np.array(grid)).any():
        raise AssemblyError(
            f"the model is {_fmt(ext)} cells, larger than the {_fmt(grid)} workspace", file=file
        )
    if keep and tuple(model.grid_size) == grid:
        return model.copy(), (0, 0, 0)
    offset = (
        int((grid[0] - ext[0]) // 2 - lo[0]),
        int((grid[1] - ext[1]) // 2 - lo[1]),
        int(-lo[2]),
    )
    return model.translated(*offset, grid_size=grid), offset


def move(model: Assembly, offset, grid_size, *, file: str | None = None, what: str = "model") -> Assembly:
    """``model`` moved by ``offset`` onto the workspace (an error naming ``file`` if it leaves it)."""
    try:
        return model.translated(*(int(v) for v in offset), grid_size=tuple(int(v) for v in grid_size))
    except AssemblyError as exc:
        raise AssemblyError(
            f"the {what} does not fit the {_fmt(grid_size)} workspace in the input's frame ({exc.reason})", file=file
        ) from None


def truth_from_metadata(model: Assembly, *, file: str | None = None) -> Assembly | None:
    """The complete original of a library incomplete variant (its bricks plus the recorded
    ``removed_bricks``), or None when the metadata does not say."""
    meta = model.metadata or {}
    removed = meta.get("removed_bricks")
    if meta.get("kind") != "incomplete" or not isinstance(removed, list):
        return None
    bricks = list(model.bricks)
    for i, row in enumerate(removed):
        if not (isinstance(row, list) and len(row) >= 5 and isinstance(row[0], str)
                and all(isinstance(v, int) and not isinstance(v, bool) for v in row[1:5])):
            raise AssemblyError(f"metadata removed_bricks[{i}] must be [type, x, y, z, ori, ...], got {row!r}", file=file)
        bricks.append(Brick(row[0], row[1], row[2], row[3], row[4]))
    try:
        return Assembly(model.grid_size, [replace(b, key=None) for b in bricks], name=meta.get("original"))
    except AssemblyError as exc:
        raise AssemblyError(f"the ground truth recorded in the metadata is not a valid model ({exc})", file=file) from None


def load_model(path: str, *, ldraw_library: str | None = None) -> Assembly:
    """A model file (any supported format), non-empty. ``ldraw_library``: the LDraw parts
    library for parts beyond the catalogue (fixed parts; default: ``LDRAWDIR``, else
    ``/usr/share/ldraw``)."""
    return load_input(path, ldraw_library=ldraw_library)[0]


def load_input(path: str, *, ldraw_library: str | None = None) -> tuple[Assembly, bool]:
    """:func:`load_model`, and whether the file states its grid (the ``keep`` of
    :func:`place_input`), from one read of the file."""
    model, declared = formats.load_declared(path, ldraw_library=ldraw_library)
    model.require_nonempty(file=str(path))
    return model, declared
