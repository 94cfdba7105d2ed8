"""``assemblycomplete library``: build, list, show and draw the object library."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from assemblycomplete.core.errors import AssemblyError, FileAccessError

from .common import CliError, check_figure, print_json, staged_folder

DEFAULT_SHEET = Path("results/figures/library.png")


def register(subparsers) -> None:
    p = subparsers.add_parser("library", help="the object library: build, list, show, sheet")
    sub = p.add_subparsers(dest="library_command", metavar="ACTION")
    sub.required = True

    b = sub.add_parser("build", help="regenerate the library files (seeded, byte for byte)")
    b.add_argument("--out", type=Path, default=None, help="folder to write (default: the package data folder)")
    b.add_argument("--only", nargs="+", metavar="NAME", help="build only these objects (no index is written)")
    b.add_argument("--sheet", type=Path, default=None, help="also draw the contact sheet to this PNG")
    b.add_argument("--json", action="store_true", help="print the index rows as JSON")
    b.set_defaults(func=_build)

    ls = sub.add_parser("list", help="list the library objects")
    ls.add_argument("--json", action="store_true", help="print a JSON list")
    ls.add_argument("--incomplete", action="store_true", help="include the incomplete variants")
    ls.add_argument("--dir", type=Path, default=None, help="library folder (default: the package data)")
    ls.set_defaults(func=_list)

    sh = sub.add_parser("show", help="describe one object, optionally render it")
    sh.add_argument("name")
    sh.add_argument("--png", type=Path, default=None, help="render to this PNG")
    sh.add_argument("--truth", action="store_true", help="render the ground truth of an incomplete variant")
    sh.add_argument("--colors", choices=("part", "type"), default="part", help="colour bricks by part or by type")
    sh.add_argument("--json", action="store_true", help="print the description as JSON")
    sh.add_argument("--dir", type=Path, default=None, help="library folder (default: the package data)")
    sh.set_defaults(func=_show)

    st = sub.add_parser("sheet", help="draw a contact sheet of every object")
    st.add_argument("--out", type=Path, default=DEFAULT_SHEET, help=f"PNG to write (default {DEFAULT_SHEET})")
    st.add_argument("--complete-only", action="store_true", help="leave out the incomplete variants")
    st.add_argument("--dir", type=Path, default=None, help="library folder (default: the package data)")
    st.add_argument("--json", action="store_true", help="print what was drawn as JSON")
    st.set_defaults(func=_sheet)


def _lib():
    from assemblycomplete import library

    return library


def _build(args: argparse.Namespace) -> int:
    lib = _lib()
    out = args.out if args.out is not None else lib.DATA_DIR
    t0 = time.perf_counter()

    def progress(name: str) -> None:
        if not args.json:
            print(f"[{time.perf_counter() - t0:6.1f} s] {name}", file=sys.stderr, flush=True)

    if args.sheet is not None and args.only:  # before building anything
        raise CliError("--sheet needs the whole library (leave out --only)")
    if args.sheet is not None:
        check_figure(args.sheet)
    _check_folder(Path(out))
    try:
        with staged_folder(out) as tmp:  # files land in OUT only when the whole build succeeded
            rows = lib.build_library(tmp, names=args.only, progress=progress)
    except AssemblyError:
        raise
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.sheet is not None:
        _draw_sheet(lib.load_library(include_incomplete=True, directory=out), args.sheet)
    if args.json:
        print_json(rows)
    else:
        print(f"wrote {len(rows)} objects to {out} in {time.perf_counter() - t0:.1f} s")
    return 0


def _check_folder(out: Path) -> None:
    """The folder ``library build`` writes: an existing writable folder, or one that can be
    created; checked before the minute of building."""
    from assemblycomplete.core.atomic import check_output as check

    if out.exists() and not out.is_dir():
        raise FileAccessError("exists and is not a folder", file=str(out))
    check(out / "index.json", create_parents=True)


def _objects(args, include_incomplete: bool):
    return _lib().load_library(include_incomplete=include_incomplete, directory=args.dir)


def _list(args: argparse.Namespace) -> int:
    objs = _objects(args, args.incomplete)
    if args.json:
        rows = []
        for o in objs:
            d = o.as_dict()
            if not args.incomplete:
                d = {k: d[k] for k in ("name", "category", "size", "bricks", "stable", "parts", "path")}
            rows.append(d)
        print_json(rows)
        return 0
    print(f"{'name':28s} {'category':10s} {'size':>10s} {'bricks':>6s} {'stable':>6s}  parts")
    for o in objs:
        size = "x".join(str(v) for v in o.size)
        flag = "yes" if o.stable else "NO"
        kind = "" if o.kind == "complete" else f"  [incomplete of {o.original}: -{', -'.join(o.removed)}]"
        print(f"{o.name:28s} {o.category:10s} {size:>10s} {o.bricks:6d} {flag:>6s}  {', '.join(o.parts)}{kind}")
    cats = sorted({o.category for o in objs})
    print(f"{len(objs)} objects, {len(cats)} categories")
    return 0


def _show(args: argparse.Namespace) -> int:
    try:
        obj = _lib().find(args.name, directory=args.dir)
    except KeyError as exc:
        raise CliError(exc.args[0]) from None
    if args.png is not None:
        check_figure(args.png)
    asm = obj.truth if args.truth else obj.assembly
    desc = obj.as_dict()
    desc["counts"] = dict(sorted(asm.counts().items()))
    desc["legolize"] = asm.metadata.get("legolize", {})
    desc["stability"] = asm.metadata.get("stability", {})
    desc["features"] = sorted(asm.metadata.get("features", {}))
    if args.png is not None:
        from assemblycomplete.geometry.render import render_assembly

        title = f"{asm.name} ({len(asm)} bricks)"
        render_assembly(asm, args.png, colors=args.colors, title=title)
        desc["png"] = str(args.png)
    if args.json:
        print_json(desc)
    else:
        for k, v in desc.items():
            print(f"{k}: {v}")
    return 0


def _draw_sheet(objs, out: Path) -> None:
    from assemblycomplete.geometry.render import render_sheet

    asms, titles = [], []
    for o in objs:
        asms.append(o.assembly)
        mark = "" if o.stable else " (unstable)"
        titles.append(f"{o.name}\n{o.bricks} bricks{mark}")
    render_sheet(asms, out, titles=titles, ncols=12, dpi=72, suptitle="AssemblyComplete object library (colour = part)")


def _sheet(args: argparse.Namespace) -> int:
    check_figure(args.out)
    objs = _objects(args, not args.complete_only)
    if not objs:
        raise CliError("the library is empty")
    _draw_sheet(objs, args.out)
    if args.json:
        print_json({"png": str(args.out), "objects": [o.name for o in objs]})
    else:
        print(f"wrote {args.out} ({len(objs)} objects)")
    return 0
