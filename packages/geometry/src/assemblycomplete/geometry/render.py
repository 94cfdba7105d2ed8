"""Matplotlib (Agg) 3-D renders of assemblies: one box per brick, outlined.

Only the faces of a brick that are not covered by a neighbouring cell are drawn (a face
is dropped when every cell beyond it is filled), so a contact sheet of ~50 objects
renders in seconds. Bricks are coloured by part label (default), by brick type, or by
colours the caller gives (one per brick, e.g. stability scores through a colormap);
a dark outline on every face keeps single bricks visible. Heights use the real brick
proportions (9.6 mm high on a 7.8 mm stud pitch).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from assemblycomplete.core.atomic import atomic_write, check_output
from assemblycomplete.core.errors import FormatError

from .assembly import Assembly
from .render_cells import FACES, MAX_FACES, SHADE, draw_cells

HEIGHT_RATIO = 9.6 / 7.8
"""Brick height over stud pitch."""

PART_PALETTE = (
    "#c91a09",  # red
    "#0055bf",  # blue
    "#f2cd37",  # yellow
    "#237841",  # green
    "#fe8a18",  # orange
    "#a0a5a9",  # light grey
    "#582a12",  # brown
    "#6c6e68",  # dark grey
    "#81007b",  # magenta
    "#9ba19d",  # sand
    "#36aebf",  # teal
    "#f6d7b3",  # tan
)
"""LEGO-like colours, handed out to part labels (or brick types) in order of appearance."""

TYPE_COLOURS = {
    "1x1": "#f2cd37",
    "1x2": "#fe8a18",
    "1x4": "#c91a09",
    "1x6": "#81007b",
    "1x8": "#582a12",
    "2x2": "#36aebf",
    "2x4": "#0055bf",
    "2x6": "#237841",
    "load2x2": "#05131d",
}



def brick_colours(assembly: Assembly, colors=None) -> list:
    """One matplotlib colour per brick.

    ``colors``: None or ``"part"`` (by part label, brick type where unlabelled),
    ``"type"`` (by brick type), a mapping from part label or type name to colour, or a
    sequence with one colour per brick.
    """
    bricks = assembly.bricks
    if isinstance(colors, np.ndarray):
        colors = list(colors)
    if colors is None or (isinstance(colors, str) and colors == "part"):
        labels = [b.part if b.part is not None else b.type for b in bricks]
        order = list(dict.fromkeys(labels))
        table = {lab: PART_PALETTE[i % len(PART_PALETTE)] for i, lab in enumerate(order)}
        return [table[lab] for lab in labels]
    if isinstance(colors, str) and colors == "type":
        return [TYPE_COLOURS.get(b.type, "#888888") for b in bricks]
    if isinstance(colors, Mapping):
        return [colors.get(b.part, colors.get(b.type, "#888888")) for b in bricks]
    if isinstance(colors, str):
        return [colors] * len(bricks)
    if isinstance(colors, Sequence):
        if len(colors) != len(bricks):
            raise ValueError(f"{len(colors)} colours given for {len(bricks)} bricks")
        return list(colors)
    raise ValueError(f"colors must be None, 'part', 'type', a mapping or one colour per brick, got {colors!r}")


FIXED_COLOUR = (0.80, 0.76, 0.62)
"""Cells of fixed parts (foreign LDraw parts) are drawn as unit cells in this colour."""


def brick_polygons(assembly: Assembly, colours: list) -> tuple[list, list]:
    """``(polygons, face colours)``: the faces of every brick (one colour per brick, any
    matplotlib colour) and of every fixed-part cell that no neighbouring cell covers, shaded by
    direction (:data:`~.render_cells.SHADE`); bottoms on the baseplate are left out."""
    from matplotlib.colors import to_rgba

    occ = np.pad(assembly.occupancy, 1)
    polys: list = []
    faces: list = []
    boxes = [((b.x, b.y, b.z), b.footprint, col) for b, col in zip(assembly.bricks, colours)]
    if assembly.fixed:
        boxes += [(tuple(int(v) for v in c), (1, 1), FIXED_COLOUR) for c in np.argwhere(assembly.fixed_occupancy)]
    for (x0, y0, z0), (sx, sy), col in boxes:
        rgba = np.array(to_rgba(col))
        lo = np.array([x0, y0, z0], dtype=float)
        ext = np.array([sx, sy, 1], dtype=float)
        for (axis, side), corners in FACES.items():
            # cells just beyond this face (padded coordinates: +1)
            sl = [slice(x0 + 1, x0 + 1 + sx), slice(y0 + 1, y0 + 1 + sy), slice(z0 + 1, z0 + 2)]
            pos = (x0, y0, z0)[axis] + 1 + (-1 if side == 0 else (sx, sy, 1)[axis])
            sl[axis] = slice(pos, pos + 1)
            if occ[tuple(sl)].all():
                continue
            if axis == 2 and side == 0 and z0 == 0:
                continue  # on the baseplate
            pts = lo + np.array(corners, dtype=float) * ext
            pts[:, 2] *= HEIGHT_RATIO
            polys.append(pts)
            shade = SHADE[(axis, side)]
            faces.append((rgba[0] * shade, rgba[1] * shade, rgba[2] * shade, rgba[3]))
    return polys, faces


def draw_assembly(ax, assembly: Assembly, *, colors=None, title: str | None = None, elev: float = 28,
                  azim: float = -58, edge: str = "#1b1b1b", linewidth: float = 0.35, alpha: float | None = None,
                  box: Assembly | None = None) -> int:
    """Draw ``assembly`` into the 3-D axes ``ax`` (the cells of its fixed parts in
    :data:`FIXED_COLOUR`); ``box`` (default: the assembly itself) fixes the region shown, so
    overlays can share one frame. A model with more brick faces than
    :data:`~.render_cells.MAX_FACES` is drawn as its outer surface, in blocks of cells where
    needed (:mod:`.render_cells`: bounded cost), and the title says so. Returns the block size
    (0: every brick drawn as a box)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    colours = brick_colours(assembly, colors)
    k = 0
    if 6 * (len(assembly) + int(assembly.fixed_occupancy.sum())) > MAX_FACES:
        labels = assembly.index.astype(np.int64)
        labels[assembly.fixed_occupancy] = len(assembly)
        k = draw_cells(ax, labels, [*colours, FIXED_COLOUR], height=HEIGHT_RATIO, edge=edge,
                       linewidth=linewidth * 0.5, alpha=alpha)
        note = "outer surface" + (f", blocks of {k}x{k}x{k} cells" if k > 1 else " of the cells")
        title = f"{title}\n(drawn simplified: {note})" if title else f"(drawn simplified: {note})"
        polys = []
    else:
        polys, faces = brick_polygons(assembly, colours)
    if polys:
        if alpha is not None:
            faces = [(r, g, b, alpha) for r, g, b, _ in faces]
        coll = Poly3DCollection(polys, facecolors=faces, edgecolors=edge, linewidths=linewidth)
        ax.add_collection3d(coll)
    frame = box if box is not None else assembly
    if frame.occupancy.any():
        lo, hi = frame.bounding_box()
    else:
        lo, hi = np.zeros(3, int), np.array(frame.grid_size)
    span = np.maximum(hi - lo, 1).astype(float)
    span[2] *= HEIGHT_RATIO
    ax.set_xlim(lo[0], lo[0] + span[0])
    ax.set_ylim(lo[1], lo[1] + span[1])
    ax.set_zlim(lo[2] * HEIGHT_RATIO, lo[2] * HEIGHT_RATIO + span[2])
    ax.set_box_aspect(tuple(span))
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=8, pad=0)
    return k


def figure_format(path: str | os.PathLike) -> str:
    """The image format the extension of ``path`` names (``"png"``, ``"pdf"``, ``"svg"``, ...),
    or a :class:`~.errors.FormatError` naming the path when matplotlib cannot write it."""
    from matplotlib.backend_bases import FigureCanvasBase

    supported = FigureCanvasBase.get_supported_filetypes()
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in supported:
        known = ", ".join(f".{k}" for k in sorted(supported))
        what = f"extension .{ext}" if ext else "no extension"
        raise FormatError(f"cannot write an image with {what} (known: {known})", file=str(path))
    return ext


def check_figure_path(path: str | os.PathLike) -> Path:
    """Check, before any work, that a figure can be written to ``path`` (format and folder)."""
    figure_format(path)
    return check_output(path)


def save_figure(fig, path: str | os.PathLike, *, dpi: int, bbox_inches: str | None = None,
                create_parents: bool = True) -> None:
    """Write ``fig`` to ``path`` atomically, in the format its extension names, with the
    provenance (revision, versions) as metadata where the format keeps it."""
    from assemblycomplete.core.provenance import figure_metadata

    fmt = figure_format(path)
    meta = figure_metadata(fmt)
    atomic_write(
        path,
        lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches=bbox_inches, metadata=meta),
        create_parents=create_parents,
    )


def _save(fig, path: str | os.PathLike, dpi: int) -> None:
    save_figure(fig, path, dpi=dpi, bbox_inches="tight")


def render_assembly(
    assembly: Assembly,
    path: str | os.PathLike | None = None,
    *,
    colors=None,
    title: str | None = None,
    ax=None,
    elev: float = 28,
    azim: float = -58,
    dpi: int = 120,
    size: tuple[float, float] = (5.0, 5.0),
):
    """Render ``assembly``; into ``ax`` if given, else a new figure (returned). With
    ``path`` the figure is written there (PNG, atomically) and closed."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig = None
    if ax is None:
        fig = plt.figure(figsize=size)
        ax = fig.add_subplot(111, projection="3d")
    draw_assembly(ax, assembly, colors=colors, title=title, elev=elev, azim=azim)
    if path is not None:
        target_fig = fig or ax.figure
        _save(target_fig, path, dpi)
        if fig is not None:
            plt.close(fig)
            return None
    return fig if fig is not None else ax


def render_sheet(
    assemblies: Sequence[Assembly],
    path: str | os.PathLike,
    *,
    titles: Sequence[str] | None = None,
    colors=None,
    ncols: int = 8,
    cell: float = 2.4,
    dpi: int = 90,
    suptitle: str | None = None,
) -> None:
    """A contact sheet: every assembly in its own panel, written to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    n = len(assemblies)
    if n == 0:
        raise ValueError("no assemblies to draw")
    ncols = max(1, min(ncols, n))
    nrows = (n + ncols - 1) // ncols
    fig = plt.figure(figsize=(cell * ncols, cell * nrows))
    for i, asm in enumerate(assemblies):
        ax = fig.add_subplot(nrows, ncols, i + 1, projection="3d")
        draw_assembly(ax, asm, colors=colors, title=titles[i] if titles else asm.name)
    if suptitle:
        fig.suptitle(suptitle, fontsize=11, y=1 + 0.3 / nrows)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=1, wspace=0.02, hspace=0.25)
    try:
        _save(fig, path, dpi)
    finally:
        plt.close(fig)


