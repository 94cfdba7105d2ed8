"""Building instructions of a model: plan the steps, draw them, list the parts, write the page.

:class:`Instructions` holds a model in instruction order -- the given structure first, then the
bricks of each step together -- with each brick's LDraw colour. :func:`write_instructions`
writes into a folder (the caller's staging folder, so that nothing is left half written):

- ``instructions.html`` -- the page (:mod:`.page`);
- ``steps/step_00.png`` (the given structure, when there is one), ``steps/step_01.png``, ... --
  one picture per step (:mod:`.leocad` or :mod:`.builtin`);
- ``instructions.ldr`` -- the model with one ``0 STEP`` per instruction step (the given structure
  as the first), the file LeoCAD draws the pictures from; open it in any LDraw editor to step
  through the same instructions;
- ``steps.csv`` -- the parts of each step (``step, ldraw_part, description, ldraw_colour,
  colour_name, count``; step 0 is the given structure). A repaired model's (bricks of the given
  structure taken off first and put back in the last steps) has a seventh column, ``action``:
  ``take_off`` (step 0: these come off the given structure first), ``given`` (step 0: what stays),
  ``add``, ``put_back``;
- ``parts.csv`` and ``wanted.xml`` -- the total parts list and the BrickLink wanted list
  (:mod:`.parts`).

Which bricks are given: :func:`load_model` reads it from the model's metadata
(``bricks_given``, which ``assemblycomplete complete`` records in the completed model) unless
told; a model without it is built from nothing.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from assemblycomplete.core.errors import AssemblyError
from assemblycomplete.core.limits import read_bytes
from assemblycomplete.geometry import Assembly, Brick, formats
from assemblycomplete.geometry.formats import ldraw

from .builtin import render_builtin_steps
from .colours import colour
from .leocad import RenderError, find_leocad, render_ldraw_steps
from .page import instructions_html
from .parts import PartRow, Piece, fixed_pieces, moved_rows, part_rows, parts_csv, pieces_of, wanted_xml
from .steps import plan_steps

__all__ = ["FILES", "GIVEN_KEY", "RENDERERS", "Instructions", "load_model", "resolve_renderer", "stock_text",
           "write_instructions"]

RENDERERS = ("auto", "leocad", "builtin")
GIVEN_KEY = "bricks_given"
"""The model metadata key that says how many of its first bricks are the given structure."""
FILES = ("instructions.html", "instructions.ldr", "steps.csv", "parts.csv", "wanted.xml")
"""The files :func:`write_instructions` writes (besides the pictures in ``steps/``)."""


@dataclass
class Instructions:
    model: Assembly
    """The bricks in instruction order: the given ones, then step by step."""
    colours: list[int]
    """LDraw colour code per brick of ``model``."""
    n_given: int
    steps: list[int]
    """Bricks per step."""
    title: str = "model"
    taken_off: list[Brick] = field(default_factory=list)
    """Bricks of the given structure to take off before the first step (a repaired input)."""
    taken_off_colours: list[int] = field(default_factory=list)
    put_back: int = 0
    """The last this many bricks of ``model`` are taken-off bricks put back (their own last steps)."""
    stock: dict | None = None
    """The inventory by (brick type, LDraw colour or None) before the first step; None: no inventory."""
    taken: list | None = None
    """Per brick of ``model``: the ``stock`` entry it was taken from (None: given, put back, or not
    in the stock)."""
    pieces: list[Piece] = field(init=False)
    fixed: list[Piece] = field(init=False)

    def __post_init__(self) -> None:
        self.pieces = pieces_of(self.model, self.colours)
        self.fixed = fixed_pieces(self.model)  # the model's fixed parts: given, in the first picture
        off = Assembly(self.model.grid_size, self.taken_off)
        self.taken_off_pieces = pieces_of(off, self.taken_off_colours or ldraw.brick_colours(off))

    @property
    def moved(self) -> bool:
        """Whether a repair takes bricks off (and perhaps puts them back)."""
        return bool(self.taken_off or self.put_back)

    @classmethod
    def plan(cls, assembly: Assembly, colours: Sequence[int], n_given: int, *, bricks_per_step: int | None = None,
             title: str | None = None, taken_off: Sequence[Brick] = (), taken_off_colours: Sequence[int] = (),
             put_back: int = 0, stock: dict | None = None, taken: Sequence | None = None) -> "Instructions":
        """Group the bricks after the first ``n_given`` into steps (:func:`.steps.plan_steps`).
        ``taken_off``: bricks of the given structure to take off first (not in ``assembly``), in
        ``taken_off_colours`` (empty: the LDraw writer's colours); ``put_back``: the last this many
        bricks of ``assembly`` are taken-off ones going back on, in their own steps after the
        others (a layer at a time, lowest first); ``stock`` and ``taken`` as the fields say
        (``taken`` per brick of ``assembly``)."""
        n = len(assembly)
        head = Assembly(assembly.grid_size, assembly.bricks[: n - put_back])
        groups = plan_steps(head, n_given, bricks_per_step)
        bricks = assembly.bricks
        back = list(range(n - put_back, n))
        groups += [[i for i in back if bricks[i].z == z] for z in sorted({bricks[i].z for i in back})]
        order = list(range(n_given)) + [i for g in groups for i in g]
        model = Assembly(assembly.grid_size, [bricks[i] for i in order], name=assembly.name,
                         category=assembly.category, metadata=dict(assembly.metadata), fixed=assembly.fixed)
        return cls(model, [int(colours[i]) for i in order], n_given, [len(g) for g in groups],
                   title or assembly.name or "model", taken_off=list(taken_off),
                   taken_off_colours=[int(c) for c in taken_off_colours], put_back=put_back,
                   stock=None if stock is None else dict(stock), taken=None if taken is None else [taken[i] for i in order])

    def left_after_steps(self) -> list[dict] | None:
        """The stock left after each step (None without an inventory)."""
        if self.stock is None:
            return None
        left, out = dict(self.stock), []
        for a, b in self.bounds():
            for key in (self.taken or [None] * len(self.model))[a:b]:
                if key is not None:
                    left[key] -= 1
            out.append(dict(left))
        return out

    def bounds(self) -> list[tuple[int, int]]:
        """``(start, stop)`` brick indices of each step."""
        out, start = [], self.n_given
        for n in self.steps:
            out.append((start, start + n))
            start += n
        return out

    def rows(self, start: int = 0, stop: int | None = None, *, split: bool = True) -> list[PartRow]:
        """Parts of bricks ``start:stop``: given vs added (``split``), or all as added. A range
        from the first brick includes the model's fixed parts, which are given."""
        stop = len(self.model) if stop is None else stop
        given = [split and i < self.n_given for i in range(start, stop)]
        fixed = self.fixed if start == 0 else []
        rows = part_rows([*fixed, *self.pieces[start:stop]], [split] * len(fixed) + given)
        if split and self.moved and start == 0 and stop == len(self.model):  # the total: what moved, too
            rows = moved_rows(rows, self.taken_off_pieces, self.pieces[len(self.model) - self.put_back:])
        return rows

    def taken_off_rows(self) -> list[PartRow]:
        """The parts taken off the given structure before the first step."""
        return part_rows(self.taken_off_pieces, [False] * len(self.taken_off_pieces))

    def is_put_back(self, k: int) -> bool:
        """Whether step ``k`` (1-based) puts taken-off bricks back."""
        return self.put_back > 0 and self.bounds()[k - 1][0] >= len(self.model) - self.put_back

    def ldraw(self) -> str:
        sizes = ([self.n_given] if self.n_given else []) + self.steps
        return ldraw.dumps(self.model, filename="instructions.ldr", steps=sizes, colours=self.colours)

    def steps_csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["step", "ldraw_part", "description", "ldraw_colour", "colour_name", "count"]
                   + (["action"] if self.moved else []))

        def put(k: int, rows: Sequence[PartRow], action: str) -> None:
            for r in rows:
                w.writerow([k, r.piece.part, r.piece.description, r.piece.colour, colour(r.piece.colour).name, r.total]
                           + ([action] if self.moved else []))

        put(0, self.taken_off_rows(), "take_off")  # (first: what comes off the given structure)
        if self.n_given:
            put(0, self.rows(0, self.n_given, split=False), "given")
        for k, (a, b) in enumerate(self.bounds(), start=1):
            put(k, self.rows(a, b, split=False), "put_back" if self.is_put_back(k) else "add")
        return buf.getvalue()


def stock_text(left: dict) -> str:
    """A stock by (brick type, colour) as one line: ``1x2: 3 (Red 2, any colour 1); 2x4: 0``."""
    from assemblycomplete.geometry.bricks import INDEX

    by_type: dict[str, list] = {}
    for (brick, c), n in sorted(left.items(), key=lambda kv: (INDEX[kv[0][0]], kv[0][1] is None, kv[0][1] or 0)):
        by_type.setdefault(brick, []).append((c, n))
    parts = []
    for brick, entries in by_type.items():
        inner = ", ".join(f"{'any colour' if c is None else colour(c).name.replace('_', ' ')} {n}" for c, n in entries)
        parts.append(f"{brick}: {sum(n for _, n in entries)} ({inner})")
    return "; ".join(parts) if parts else "nothing"


def load_model(path: str | os.PathLike, *, given: int | None = None,
               ldraw_library: str | os.PathLike | None = None) -> tuple[Assembly, list[int], int]:
    """A model file (any format the project reads), its bricks' LDraw colours and how many of
    its first bricks are given: ``given`` if not None, else the model's ``bricks_given``
    metadata, else 0. Colours: an LDraw file's own; for other formats those the project's LDraw
    writer would give (:func:`~assemblycomplete.geometry.formats.ldraw.brick_colours`).
    ``ldraw_library``: the LDraw parts library for parts beyond the catalogue (fixed parts)."""
    p = Path(path)
    lib = None if ldraw_library is None else str(ldraw_library)
    assembly = formats.load(p, ldraw_library=lib)
    if formats.detect_format(p) == "ldraw":
        colours = ldraw.loads_colours(read_bytes(p).decode("utf-8-sig"), file=str(p), ldraw_library=lib)
    else:
        colours = ldraw.brick_colours(assembly)
    if given is None:
        meta = assembly.metadata.get(GIVEN_KEY, 0)
        if isinstance(meta, bool) or not isinstance(meta, int) or not 0 <= meta <= len(assembly):
            raise AssemblyError(f"metadata {GIVEN_KEY}={meta!r} is not a brick count from 0 to {len(assembly)}",
                                file=str(p))
        given = meta
    elif not 0 <= given <= len(assembly):
        raise AssemblyError(f"--given {given}: the model has {len(assembly)} bricks", file=str(p))
    return assembly, colours, given


def resolve_renderer(renderer: str) -> str:
    """``leocad`` or ``builtin`` for ``renderer`` (``auto``: LeoCAD where it is installed);
    ``leocad`` without LeoCAD is a :class:`RenderError` saying how to install it."""
    if renderer not in RENDERERS:
        raise ValueError(f"renderer must be one of {', '.join(RENDERERS)}, got {renderer!r}")
    if renderer == "auto":
        return "leocad" if find_leocad() is not None else "builtin"
    if renderer == "leocad" and find_leocad() is None:
        render_ldraw_steps("instructions.ldr", [])  # raises the error naming what to install
    return renderer


def _image_name(k: int, width: int) -> str:
    return f"steps/step_{k:0{width}d}.png"


def write_instructions(instr: Instructions, folder: str | os.PathLike, *, renderer: str = "auto",
                       size: tuple[int, int] = (400, 400), progress: Callable[[int, int], None] | None = None
                       ) -> dict[str, object]:
    """Write the instructions into ``folder`` (existing; see the module docstring). ``progress(done,
    total)`` is called as pictures are drawn. Returns ``{"renderer", "steps", "files"}``."""
    used = resolve_renderer(renderer)
    folder = Path(folder)
    (folder / "steps").mkdir(exist_ok=True)
    n_steps = len(instr.steps)
    width = max(2, len(str(n_steps)))
    start = _image_name(0, width) if instr.n_given else None
    images = [_image_name(k, width) for k in range(1, n_steps + 1)]
    total_images = len(images) + (1 if start else 0)
    ldr = folder / "instructions.ldr"
    ldr.write_text(instr.ldraw(), encoding="utf-8")
    done = 0

    def tick(n: int) -> None:
        if progress is not None:
            progress(done + n, total_images)

    if used == "leocad":
        if start:
            render_ldraw_steps(ldr, [folder / start], first=1, size=size, fade=False, highlight=False, on_image=tick)
            done = 1
        render_ldraw_steps(ldr, [folder / im for im in images], first=1 + (1 if start else 0), size=size,
                           on_image=tick)
    else:
        shown = ([(0, instr.n_given, False)] if start else []) + [(a, b - a, True) for a, b in instr.bounds()]
        render_builtin_steps(instr.model, instr.colours, shown, [folder / im for im in ([start] if start else []) + images],
                             size=size, on_image=tick)
    total = instr.rows()
    (folder / "parts.csv").write_text(parts_csv(total), encoding="utf-8")
    (folder / "wanted.xml").write_text(wanted_xml(total), encoding="utf-8")
    (folder / "steps.csv").write_text(instr.steps_csv(), encoding="utf-8")
    page_start = (start, instr.rows(0, instr.n_given, split=False)) if start else None
    page_steps = [(im, instr.rows(a, b, split=False)) for im, (a, b) in zip(images, instr.bounds())]
    lefts = instr.left_after_steps()
    label = {"leocad": "LeoCAD", "builtin": "the built-in renderer (matplotlib)"}[used]
    html = instructions_html(title=instr.title, renderer=label, total=total, start=page_start, steps=page_steps,
                             files=["parts.csv", "wanted.xml", "steps.csv", "instructions.ldr"], size=size,
                             taken_off=[f"{p.description} ({colour(p.colour).name}) at stud ({b.x}, {b.y}), layer {b.z}"
                                        for b, p in zip(instr.taken_off, instr.taken_off_pieces)],
                             put_back=[k for k in range(1, n_steps + 1) if instr.is_put_back(k)],
                             lefts=None if lefts is None else [stock_text(left) for left in lefts])
    (folder / "instructions.html").write_text(html, encoding="utf-8")
    return {"renderer": used, "steps": n_steps, "files": [*FILES, *([start] if start else []), *images]}


__all__ += ["RenderError"]
