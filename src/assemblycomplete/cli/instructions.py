"""``assemblycomplete instructions MODEL --out DIR [--given N] [--bricks-per-step N] [--renderer auto|leocad|builtin] [--size PX] [--json] [--no-progress]``.

Building instructions for MODEL (LDraw, native JSON, StableLego JSON or BrickGPT text): one
picture per step (earlier steps faded, the step's new bricks highlighted; LeoCAD when it is
installed, the built-in matplotlib renderer otherwise, or as ``--renderer`` says), the parts of
each step, ``instructions.html`` showing the steps in order with the total parts list, the model
with one LDraw step per instruction step (``instructions.ldr``), ``parts.csv`` and a BrickLink
wanted list (``wanted.xml``: the parts to add).

The given structure -- the first bricks of MODEL -- is the starting picture and the steps add
the rest. How many bricks are given: ``--given N``, else what MODEL records (a completed model
that ``assemblycomplete complete`` wrote records its input's brick count), else none (the whole
model is built from the baseplate up). Steps group the added bricks a layer at a time, or
``--bricks-per-step N`` in build order. Everything is written into a staging folder and moved
into DIR only when complete.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import CliError, add_ldraw_library, integer, print_json, staged_folder


def register(subparsers) -> None:
    from assemblycomplete.evaluation.instructions import RENDERERS

    p = subparsers.add_parser(
        "instructions",
        help="building instructions: a picture per step, an HTML page, parts.csv and a BrickLink wanted list",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("model", metavar="MODEL", help="the model (.ldr/.mpd, native .json, StableLego .json, BrickGPT .txt)")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (created if missing)")
    p.add_argument("--given", type=integer(0), default=None, metavar="N",
                   help="the first N bricks are the given structure (default: what MODEL records, else 0)")
    p.add_argument("--bricks-per-step", type=integer(1), default=None, metavar="N",
                   help="N added bricks per step, in build order (default: a layer at a time)")
    p.add_argument("--renderer", choices=RENDERERS, default="auto",
                   help="step pictures: leocad, builtin (matplotlib) or auto (LeoCAD where installed; default)")
    p.add_argument("--size", type=integer(64, 4096), default=400, metavar="PX", help="picture width and height (400)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_ldraw_library(p)
    p.set_defaults(func=run)


def progress_bar(enabled: bool):
    """A ``progress(done, total)`` callback drawing a tqdm bar on stderr (None when disabled),
    and a function that closes it."""
    if not enabled:
        return None, lambda: None
    from tqdm import tqdm

    from assemblycomplete.pipeline.run import bar_progress

    bar = tqdm(desc="drawing steps", unit="picture", leave=False, dynamic_ncols=True)
    return bar_progress(bar), bar.close


def warn_colours(rows, where: str) -> None:
    from assemblycomplete.evaluation.instructions import unknown_colours

    codes = unknown_colours(rows)
    if codes:
        print(f"warning: {where}: LDraw colour(s) {', '.join(map(str, codes))} have no known BrickLink colour; "
              "wanted.xml asks for those parts in any colour", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    from assemblycomplete.evaluation.instructions import (
        Instructions,
        load_model,
        resolve_renderer,
        write_instructions,
    )

    src, out = Path(args.model), Path(args.out)
    if not src.exists():
        raise FileNotFoundError(2, "no such file", str(src))
    if src.is_dir():
        raise CliError(f"{src}: is a directory, not a model file")
    if out.exists() and not out.is_dir():
        raise CliError(f"{out}: exists and is not a folder")
    renderer = resolve_renderer(args.renderer)  # before any work: --renderer leocad without LeoCAD fails here
    assembly, colours, given = load_model(src, given=args.given, ldraw_library=args.ldraw_library)
    instr = Instructions.plan(assembly, colours, given, bricks_per_step=args.bricks_per_step,
                              title=assembly.name or src.stem)
    update, close = progress_bar(not args.no_progress and sys.stderr.isatty())
    try:
        with staged_folder(out, replace=["steps"]) as stage:  # the old steps/ replaced whole
            info = write_instructions(instr, stage, renderer=renderer, size=(args.size, args.size), progress=update)
    finally:
        close()
    rows = instr.rows()
    warn_colours(rows, str(src))
    summary = {
        "model": str(src),
        "out": str(out),
        "renderer": info["renderer"],
        "bricks_given": instr.n_given,
        "bricks_added": len(instr.model) - instr.n_given,
        "steps": info["steps"],
        "bricks_per_step": list(instr.steps),
        "files": [str(out / f) for f in info["files"]],
    }
    if args.json:
        print_json(summary)
        return 0
    print(f"{src}: {summary['steps']} steps adding {summary['bricks_added']} bricks"
          + (f" to {instr.n_given} given" if instr.n_given else "") + f" ({info['renderer']} pictures)")
    print(f"instructions in {out}/: instructions.html, {len(info['files']) - 5} pictures in steps/, "
          "instructions.ldr, steps.csv, parts.csv, wanted.xml")
    return 0
