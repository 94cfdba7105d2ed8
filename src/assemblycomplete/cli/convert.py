"""``assemblycomplete convert IN OUT [--format native|ldraw|stablelego|brickgpt] [--json] [--drop-fixed] [--ldraw-library DIR]``.

The input format comes from the extension and the content, the output format from the
extension unless ``--format`` names it (an extension of another format is refused). OUT is
checked before IN is read and written atomically: on any error (bad input, a model the
output format cannot hold, an unwritable path) no file is left at OUT.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from assemblycomplete.geometry import formats
from assemblycomplete.geometry.formats.common import NO_FIXED

from .common import CliError, add_ldraw_library, check_output, print_json


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "convert",
        help="convert a model between native JSON, LDraw, StableLego JSON and BrickGPT text",
        description=(
            "Read IN (native .json, StableLego .json, LDraw .ldr/.mpd, BrickGPT .txt) and write OUT. "
            "The output format comes from OUT's extension (.json native, .ldr/.mpd LDraw, .txt BrickGPT) "
            "unless --format is given."
        ),
    )
    p.add_argument("input", metavar="IN", help="model to read")
    p.add_argument("output", metavar="OUT", help="file to write")
    p.add_argument("--format", choices=formats.FORMATS, default=None, help="output format (default: from OUT)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.add_argument("--drop-fixed", action="store_true",
                   help="leave out the fixed parts (LDraw parts beyond the catalogue) when the output format has no "
                        "place for them (StableLego, BrickGPT), with a warning; without it that is an error")
    add_ldraw_library(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    src, dst = Path(args.input), Path(args.output)
    fmt = formats.format_for_path(dst, args.format)
    target = check_output(dst)
    if src.exists() and src.resolve() == target.resolve():
        raise CliError(f"{dst}: the output would overwrite the input")
    assembly = formats.load(src, ldraw_library=args.ldraw_library)  # refuses voxel files: a shape, not bricks
    fixed = len(assembly.fixed)
    if fixed and args.drop_fixed and fmt in NO_FIXED:
        print(f"warning: {src}: {fixed} fixed part(s) left out: {fmt} has no place for them", file=sys.stderr)
        assembly = assembly.without_fixed()
        assembly.require_nonempty(file=str(src))
        fixed = 0
    formats.save(assembly, dst, format=fmt)
    if args.json:
        summary = {"input": str(src), "output": str(dst), "format": fmt, "bricks": len(assembly)}
        if fixed:
            summary["fixed_parts"] = fixed
        print_json(summary)
    else:
        extra = f", {fixed} fixed parts" if fixed else ""
        print(f"{src} -> {dst} ({fmt}, {len(assembly)} bricks{extra})")
    return 0
