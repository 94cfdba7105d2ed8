"""The files a completion writes, all or none.

Into ``DIR`` (default ``outputs/complete/<input name>/``):

- ``completed.ldr`` — LDraw, the input's bricks as the first building step, then one
  ``0 STEP`` per added brick (LDraw viewers show the completion as instructions);
- ``completed.json`` — the same model as native JSON;
- ``parts.csv`` — per part and colour: LDraw part number, description, colour (LDraw code and
  name, BrickLink id), how many were given, added, in total;
- ``wanted.xml`` — the added parts as a BrickLink wanted list (what to order to finish the input);
- ``shortfall.xml`` — with an inventory file only: what the inventory lacks for the completion
  without its limit, as a BrickLink wanted list (:mod:`.inventory`);
- ``metrics.json`` — every figure of the run (similarity to the reference and, where known, to
  the ground truth; stability; timings; the configuration);
- ``before_after.png`` — the input, the aligned reference and the result side by side;
- with ``instructions`` (``complete --instructions``): the building instructions of the result,
  the input as the starting picture (``instructions.html``, ``steps/``, ``instructions.ldr``,
  ``steps.csv``; see :mod:`assemblycomplete.evaluation.instructions`).

Everything is written into a staging folder inside ``DIR`` first; only when every file is
complete are they moved into place, all or none (:mod:`assemblycomplete.core.staging`: one
run at a time per folder, a failed move undone, what a killed run left cleaned by the next). An
error, Ctrl-C or SIGTERM before that leaves ``DIR`` as it was and removes the staging folder.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.core import jsonio
from assemblycomplete.evaluation.instructions import Instructions, write_instructions
from assemblycomplete.evaluation.instructions import parts_csv as _parts_csv
from assemblycomplete.evaluation.instructions import wanted_xml as _wanted_xml
from assemblycomplete.evaluation.metrics import verdict
from assemblycomplete.geometry.formats import ldraw, native

FILES = ("completed.ldr", "completed.json", "parts.csv", "wanted.xml", "metrics.json", "before_after.png")


def default_out_dir(input_file: str) -> Path:
    return Path("outputs") / "complete" / Path(input_file).stem


def json_text(obj: Any) -> str:
    """Strict JSON with a final newline (NaN and infinities as null)."""
    return jsonio.dumps(obj, indent=2) + "\n"


def instructions_of(result, bricks_per_step: int | None = None) -> Instructions:
    """The building instructions of the result: the input as the given structure, the added
    bricks in steps, each brick in the colour ``completed.ldr`` gives it, with the inventory
    left after each step when there is an inventory file. A repaired result: the input's bricks
    taken off first (in their own colours), those put back in the last steps."""
    final, report = result.final, result.inventory
    return Instructions.plan(final, result.colours, result.bricks_kept, bricks_per_step=bricks_per_step,
                             title=final.name or Path(result.input_file).stem, taken_off=result.removed,
                             taken_off_colours=report.taken_off_colours, put_back=len(result.put_back),
                             stock=report.stock, taken=report.colouring.taken)


def shortfall_rows(short) -> list:
    """The parts-list rows of the shortfall's ``(brick type, colour)`` bricks, all as added."""
    from assemblycomplete.evaluation.instructions.parts import brick_piece, part_rows

    return part_rows([brick_piece(b, c) for b, c in short], [False] * len(short))


def metrics_document(result, outputs: dict[str, str]) -> dict[str, Any]:
    doc = dict(result.summary(outputs))
    doc.update(
        input=result.input_file,
        input_offset=list(result.offset),
        metrics=result.metrics,
        reference_alignment={
            "name": result.reference.name,
            "category": result.reference.category,
            "source": result.reference.source,
            "s_com": result.reference.s_com,
            "transform": None if result.reference.transform is None else np.asarray(result.reference.transform).tolist(),
            "ranking": result.reference.ranking,
        },
        stability={
            "stable": verdict(result.stability),
            "max_score": float(result.stability.max_score),
            "scores": [float(v) for v in result.stability.scores],
            "collapsing": list(result.stability.collapsing),
        },
        config=result.config,
    )
    return doc


def draw_before_after(result, path: Path) -> None:
    """``before_after.png`` of ``result`` (:func:`assemblycomplete.evaluation.figures.before_after`)."""
    from assemblycomplete.evaluation.figures import before_after

    before_after(path, given=result.input, final=result.final, target=result.target,
                 input_name=Path(result.input_file).name, reference=result.reference.name,
                 reference_source=result.reference.source, initial_s_com=result.metrics["initial_s_com"],
                 final_s_com=result.metrics["final_s_com"], stable=verdict(result.stability),
                 taken_off=getattr(result, "removed", []), put_back=len(getattr(result, "put_back", [])))


def write_outputs(result, out_dir: str | os.PathLike, *,
                  extra: dict[str, Callable[[Path], None]] | None = None,
                  listed: Sequence[str] = (), instructions: Mapping[str, Any] | None = None,
                  progress: Callable[[int, int], None] | None = None) -> dict[str, str]:
    """Write every output of ``result`` into ``out_dir`` (all or none; see the module docstring).

    ``extra``: more files, ``name -> writer(path)``; ``listed``: files of ``out_dir`` written by
    someone else (the episode log) that the outputs list should name too; ``instructions``: also
    the building instructions, ``{"renderer": "auto"|"leocad"|"builtin", "bricks_per_step": N or
    None}`` (``progress(done, total)`` as their pictures are drawn). Returns ``name -> final path``
    (the instructions' pictures are listed as one entry, ``steps/``)."""
    from assemblycomplete.core.staging import staged_folder

    with staged_folder(out_dir, replace=["steps"] if instructions is not None else []) as stage:
        return write_staged(result, stage, out_dir, extra=extra, listed=listed, instructions=instructions,
                            progress=progress)


def write_staged(result, stage: Path, out_dir: str | os.PathLike, *,
                 extra: dict[str, Callable[[Path], None]] | None = None,
                 listed: Sequence[str] = (), instructions: Mapping[str, Any] | None = None,
                 progress: Callable[[int, int], None] | None = None) -> dict[str, str]:
    """:func:`write_outputs` into the staging folder ``stage`` of ``out_dir`` (a caller that
    stages more files itself, the episode log, publishes them together)."""
    out = Path(out_dir)
    names = list(FILES) + list(extra or {})
    if result.inventory.inventory is not None:
        names.append("shortfall.xml")
    if instructions is not None:
        names += ["instructions.html", "instructions.ldr", "steps.csv", "steps/"]
    paths = {n: str(out / n) for n in [*names, *listed]}
    final = result.final
    opts = dict(instructions or {})
    instr = instructions_of(result, opts.get("bricks_per_step"))
    (stage / "completed.ldr").write_text(
        ldraw.dumps(final, filename="completed.ldr", first_step=max(1, result.bricks_kept), colours=result.colours),
        encoding="utf-8")
    (stage / "completed.json").write_text(native.dumps(final), encoding="utf-8")
    if instructions is not None:  # the pictures first: the longest part, and the one that may fail
        write_instructions(instr, stage, renderer=str(opts.get("renderer") or "auto"), progress=progress)
    rows = instr.rows()
    (stage / "parts.csv").write_text(_parts_csv(rows), encoding="utf-8")
    (stage / "wanted.xml").write_text(_wanted_xml(rows), encoding="utf-8")
    if result.inventory.inventory is not None:
        (stage / "shortfall.xml").write_text(_wanted_xml(shortfall_rows(result.inventory.short)), encoding="utf-8")
    (stage / "metrics.json").write_text(json_text(metrics_document(result, paths)), encoding="utf-8")
    draw_before_after(result, stage / "before_after.png")
    for name, writer in (extra or {}).items():
        writer(stage / name)
    return paths
