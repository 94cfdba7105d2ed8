"""How the foreign test models were written: brick by brick, as a builder places them.

Run ``.venv/bin/python tests/data/foreign/author.py`` to rewrite the ``.ldr`` files and
``manifest.json`` of this folder from ``set_one.py`` and ``set_two.py`` (in that order). Nothing
there uses the object library's generators or its legolization: every brick is placed
explicitly (a few helpers stack a column of one brick or lay a row in running bond, the way
one builds in an LDraw editor). The files are plain LDraw (a header, one type-1 line per brick
or part, a ``0 STEP`` after each layer), no project meta lines, and carry their own colours.

A few models also use LDraw parts beyond the eight catalogue bricks (plates, tiles, slopes:
``builder_kit.OTHER``). They are read as the loader reads any foreign part, through an LDraw
parts library: the subset in ``ldraw/`` (the parts used and their sub-files, copied unchanged,
CC BY 2.0, ``ldraw/ATTRIBUTION.md``), which the manifest names (``"parts_library"``) and the
matching benchmark's ``foreign_models`` passes to the loader. ``--parts-from DIR`` copies that
subset afresh from the LDraw parts library at ``DIR`` (e.g. Debian's ``/usr/share/ldraw``).

Every model is checked before anything is written: it loads (with the subset) into as many
bricks and other parts as it was built of, fits the 48^3 workspace when centred, every brick
has a stud path to the baseplate, and the one-shot stability analysis says it stands. A model
that fails is named and nothing is written (exit status 1).
"""

from __future__ import annotations

import argparse
import importlib
import json
import shutil
import sys
import tempfile
from pathlib import Path

from builder_kit import HERE, MODELS, OTHER, Model

SETS = ("set_one", "set_two", "set_three")
"""The modules whose ``@model`` functions place the models, in the order the manifest lists them."""
for _set in SETS:
    importlib.import_module(_set)  # each registers its models in MODELS, in order
PARTS_DIR = "ldraw"
"""The parts library subset beside the models (the manifest's ``"parts_library"``)."""


def file_name(mdl: Model) -> str:
    return mdl.title.lower().replace(" ", "_") + ".ldr"


def check(mdl: Model, path: Path, library: Path) -> str | None:
    """Why the model written at ``path`` is not fit for the set (None when it is)."""
    from assemblycomplete.geometry import formats
    from assemblycomplete.geometry.stability import analyze
    from assemblycomplete.library.legolize import grounded

    from assemblycomplete.protocols.cuts import centred

    try:
        asm = centred(formats.load(path, ldraw_library=library))
    except Exception as exc:  # a model that does not load or fit: its reason, for the report
        return f"does not load or fit the 48^3 workspace: {exc}"
    if (len(asm), len(asm.fixed)) != (len(mdl.bricks), len(mdl.others)):
        return (f"loads as {len(asm)} bricks and {len(asm.fixed)} other parts, built of {len(mdl.bricks)} and "
                f"{len(mdl.others)}")
    if not grounded(asm).all():
        return "a brick has no stud path to the baseplate"
    res = analyze(asm)
    if not res.stable:
        return f"does not stand (bricks {[int(i) for i in res.collapsing]} collapse)"
    return None


def part_closure(source: Path, names: list[str]) -> list[Path]:
    """The files of parts ``names`` and of every sub-file they use (the stud primitives left out,
    as the loader leaves them out) in the LDraw library at ``source``."""
    from assemblycomplete.geometry.parts.library import library_at
    from assemblycomplete.geometry.parts.mesh import SKIPPED

    lib, todo, seen = library_at(source), list(names), {}
    while todo:
        name = todo.pop()
        if SKIPPED.match(name.lower().replace("\\", "/")):
            continue
        found = lib.find(name)
        if found is None:
            raise SystemExit(f"error: {source}: no part {name!r} in this LDraw library")
        if found in seen.values():
            continue
        seen[name] = found
        for line in found.read_text(encoding="utf-8", errors="replace").splitlines():
            tok = line.split()
            if len(tok) >= 15 and tok[0] == "1":
                todo.append(" ".join(tok[14:]))
    return sorted(seen.values())


def copy_parts(source: Path, names: list[str], out: Path) -> None:
    """The subset of ``source`` the models need, with its attribution, into ``out``."""
    rows = []
    for f in part_closure(source, names):
        rel = f.relative_to(source)
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(f, out / rel)
        head = f.read_text(encoding="utf-8", errors="replace").splitlines()
        author = next((h[len("0 Author:"):].strip() for h in head if h.startswith("0 Author:")), "")
        rows.append(f"| `{rel.as_posix()}` | {head[0][2:].strip() if head else ''} | {author} |")
    readme = next(iter(source.glob("CAreadme.txt")), None)
    if readme is not None:
        shutil.copyfile(readme, out / "CAreadme.txt")
    (out / "ATTRIBUTION.md").write_text(
        "# LDraw part files of the foreign models\n\n"
        "The files here are copied unchanged from the LDraw parts library (`tests/data/foreign/author.py "
        "--parts-from DIR` copies them). They are licensed under the Creative Commons Attribution 2.0 licence "
        "(CC BY 2.0) by their authors, as each file's `0 !LICENSE` header line says; `CAreadme.txt` is the "
        "LDraw.org Parts Library Agreement those lines refer to. The stud primitives the parts reference are "
        "left out (the project's voxelization skips them); a full LDraw viewer needs the complete library.\n\n"
        "| file | title | author |\n|---|---|---|\n" + "\n".join(rows) + "\n", encoding="utf-8")


def build(stage: Path, parts_from: Path | None) -> list[str]:
    """Every file of the folder written into ``stage``; the reasons models failed (empty: all fit)."""
    library = stage / PARTS_DIR
    if parts_from is not None:
        copy_parts(parts_from, sorted({OTHER[o[0]][0] + ".dat" for m in MODELS for o in m.others}), library)
    elif (HERE / PARTS_DIR / "parts").is_dir():
        shutil.copytree(HERE / PARTS_DIR, library)
    else:
        raise SystemExit(f"error: {HERE / PARTS_DIR}: no parts subset here; give --parts-from DIR (an LDraw library)")
    rows, failed = [], []
    for mdl in MODELS:
        name = file_name(mdl)
        (stage / name).write_text(mdl.ldraw(), encoding="utf-8")
        why = check(mdl, stage / name, library)
        if why:
            failed.append(f"{name}: {why}")
        rows.append({"file": name, "category": mdl.category, "bricks": len(mdl.bricks),
                     "other_parts": len(mdl.others), "description": mdl.description})
    text = json.dumps({"version": 1, "parts_library": PARTS_DIR, "models": rows}, indent=2) + "\n"
    (stage / "manifest.json").write_text(text, encoding="utf-8")
    return failed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Rewrite the foreign test models, their manifest and parts subset.")
    ap.add_argument("--parts-from", type=Path, metavar="DIR",
                    help="copy the parts subset afresh from the LDraw parts library at DIR")
    args = ap.parse_args(argv)
    names = [file_name(m) for m in MODELS]
    if len(set(names)) != len(names):
        raise SystemExit("error: two models share a title")
    with tempfile.TemporaryDirectory(prefix=".author-", dir=HERE) as tmp:
        stage = Path(tmp)
        failed = build(stage, args.parts_from)
        if failed:
            print("error: not written, these models are not fit for the set:\n  " + "\n  ".join(failed),
                  file=sys.stderr)
            return 1
        stale = [p for p in HERE.glob("*.ldr") if p.name not in names]
        for p in stale:
            p.unlink()
        if args.parts_from is not None:
            shutil.rmtree(HERE / PARTS_DIR, ignore_errors=True)
            shutil.move(str(stage / PARTS_DIR), HERE / PARTS_DIR)
        for name in [*names, "manifest.json"]:
            (stage / name).replace(HERE / name)
    cats = {m.category for m in MODELS}
    print(f"wrote {len(names)} models in {len(cats)} categories to {HERE}"
          f" ({sum(bool(m.others) for m in MODELS)} with other parts)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
