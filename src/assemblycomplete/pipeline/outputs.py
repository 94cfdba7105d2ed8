"""The files a completion writes, all or none.

Into ``DIR`` (default ``outputs/complete/<input name>/``):

- ``completed.ldr`` — LDraw, the input's bricks as the first building step, then one
  ``0 STEP`` per added brick (LDraw viewers show the completion as instructions);
- ``completed.json`` — the same model as native JSON;
- ``parts.csv`` — per part and colour: LDraw part number, description, colour (LDraw code and
  name, BrickLink id), how many were given, added, in total;
- ``wanted.xml`` — the added parts as a BrickLink wanted list (what to order to finish the input);
- ``metrics.json`` — every figure of the run (similarity to the reference and, where known, to
  the ground truth; stability; timings; the configuration);
- ``before_after.png`` — the input, the aligned reference and the result side by side;
- with ``instructions`` (``complete --instructions``): the building instructions of the result,
  the input as the starting picture (``instructions.html``, ``steps/``, ``instructions.ldr``,
  ``steps.csv``; see :mod:`assemblycomplete.evaluation.instructions`).

Everything is written into a staging folder inside ``DIR`` first; only when every file is
complete are they moved into place, all or none (:mod:`assemblycomplete.geometry.staging`: one
run at a time per folder, a failed move undone, what a killed run left cleaned by the next). An
error, Ctrl-C or SIGTERM before that leaves ``DIR`` as it was and removes the staging folder.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.evaluation.instructions import Instructions, write_instructions
from assemblycomplete.evaluation.instructions import parts_csv as _parts_csv
from assemblycomplete.evaluation.instructions import wanted_xml as _wanted_xml
from assemblycomplete.geometry import jsonio
from assemblycomplete.geometry.formats import ldraw, native

FILES = ("completed.ldr", "completed.json", "parts.csv", "wanted.xml", "metrics.json", "before_after.png")


def default_out_dir(input_file: str) -> Path:
    return Path("outputs") / "complete" / Path(input_file).stem


def json_text(obj: Any) -> str:
    """Strict JSON with a final newline (NaN and infinities as null)."""
    return jsonio.dumps(obj, indent=2) + "\n"


def instructions_of(result, bricks_per_step: int | None = None) -> Instructions:
    """The building instructions of the result: the input as the given structure, the added
    bricks in steps, each brick in the colour ``completed.ldr`` gives it."""
    final = result.final
    return Instructions.plan(final, ldraw.brick_colours(final), len(result.input), bricks_per_step=bricks_per_step,
                             title=final.name or Path(result.input_file).stem)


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
            "stable": None if result.stability.stable is None else bool(result.stability.stable),
            "max_score": float(result.stability.max_score),
            "scores": [float(v) for v in result.stability.scores],
            "collapsing": list(result.stability.collapsing),
        },
        config=result.config,
    )
    return doc


def draw_before_after(result, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from assemblycomplete.geometry.render import HEIGHT_RATIO, draw_assembly
    from assemblycomplete.geometry.render_cells import draw_cells

    final = result.final
    n_given = len(result.input)
    grey = (0.62, 0.62, 0.64)
    palette = plt.get_cmap("tab10")
    colours = [grey] * n_given + [palette(i % 10)[:3] for i in range(len(final) - n_given)]
    fig = plt.figure(figsize=(13.5, 4.8))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    draw_assembly(ax, result.input, colors=[grey] * n_given, box=final,
                  title=f"input: {Path(result.input_file).name} ({n_given} bricks)")
    ax = fig.add_subplot(1, 3, 2, projection="3d")
    t = result.target
    both = t | final.occupancy
    lo = np.argwhere(both).min(axis=0)
    hi = np.argwhere(both).max(axis=0) + 1
    sub = t[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
    # the target's outer surface within a face budget (ax.voxels took minutes on large targets)
    k = draw_cells(ax, np.where(sub, 0, -1), [(1.0, 0.55, 0.1)], alpha=0.35, edge=(0.7, 0.35, 0.0, 0.25))
    ext = (hi - lo).astype(float)
    ax.set_xlim(0, ext[0])
    ax.set_ylim(0, ext[1])
    ax.set_zlim(0, ext[2])
    ax.set_box_aspect((ext[0], ext[1], ext[2] * HEIGHT_RATIO))
    ax.view_init(elev=28, azim=-58)
    ax.set_axis_off()
    m = result.metrics
    note = f"\n(drawn simplified: blocks of {k}x{k}x{k} cells)" if k > 1 else ""
    ax.set_title(f"reference: {result.reference.name} ({result.reference.source}), aligned{note}", fontsize=8, pad=0)
    ax = fig.add_subplot(1, 3, 3, projection="3d")
    stable = {True: "stable", False: "NOT stable", None: "stability not analysed (time limit)"}[
        None if result.stability.stable is None else bool(result.stability.stable)]
    draw_assembly(ax, final, colors=colours, box=final,
                  title=f"result: +{len(final) - n_given} bricks, S_com {m['initial_s_com']:.3f} -> "
                        f"{m['final_s_com']:.3f}, {stable}")
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.93, wspace=0.02)
    try:
        fig.savefig(path, format="png", dpi=110)
    finally:
        plt.close(fig)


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
    from assemblycomplete.geometry.atomic import staged_folder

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
    if instructions is not None:
        names += ["instructions.html", "instructions.ldr", "steps.csv", "steps/"]
    paths = {n: str(out / n) for n in [*names, *listed]}
    final = result.final
    opts = dict(instructions or {})
    instr = instructions_of(result, opts.get("bricks_per_step"))
    (stage / "completed.ldr").write_text(
        ldraw.dumps(final, filename="completed.ldr", first_step=max(1, len(result.input))), encoding="utf-8"
    )
    (stage / "completed.json").write_text(native.dumps(final), encoding="utf-8")
    if instructions is not None:  # the pictures first: the longest part, and the one that may fail
        write_instructions(instr, stage, renderer=str(opts.get("renderer") or "auto"), progress=progress)
    rows = instr.rows()
    (stage / "parts.csv").write_text(_parts_csv(rows), encoding="utf-8")
    (stage / "wanted.xml").write_text(_wanted_xml(rows), encoding="utf-8")
    (stage / "metrics.json").write_text(json_text(metrics_document(result, paths)), encoding="utf-8")
    draw_before_after(result, stage / "before_after.png")
    for name, writer in (extra or {}).items():
        writer(stage / name)
    return paths
