"""``assemblycomplete convert IN OUT [--format native|ldraw|stablelego|brickgpt] [--json]``.

The input format comes from the extension and the content, the output format from the
extension unless ``--format`` names it (an extension of another format is refused). OUT is
checked before IN is read and written atomically: on any error (bad input, a model the
output format cannot hold, an unwritable path) no file is left at OUT.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from assemblycomplete.geometry import formats

from .common import CliError, check_output, print_json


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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    src, dst = Path(args.input), Path(args.output)
    fmt = formats.format_for_path(dst, args.format)
    target = check_output(dst)
    if src.exists() and src.resolve() == target.resolve():
        raise CliError(f"{dst}: the output would overwrite the input")
    assembly = formats.load(src)  # refuses voxel files: a shape, not bricks
    formats.save(assembly, dst, format=fmt)
    if args.json:
        print_json({"input": str(src), "output": str(dst), "format": fmt, "bricks": len(assembly)})
    else:
        print(f"{src} -> {dst} ({fmt}, {len(assembly)} bricks)")
    return 0
