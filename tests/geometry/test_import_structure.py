"""The geometry package's import structure: no circle between its modules, no private name
imported from another module (its subpackages share public helpers instead)."""

from __future__ import annotations

import ast
from pathlib import Path

import assemblycomplete.geometry as geometry
import grimp

ROOT = Path(geometry.__file__).parent


def test_no_import_circle_inside_geometry():
    graph = grimp.build_graph("assemblycomplete")
    mods = {m for m in graph.modules if m.startswith("assemblycomplete.geometry.")}
    circles = []
    for a in sorted(mods):
        for b in graph.find_modules_directly_imported_by(a):
            if b in mods and b != a and graph.find_shortest_chain(importer=b, imported=a):
                circles.append((a, b))
    assert circles == []


def test_no_private_name_imported_across_geometry_modules():
    crossing = []
    for path in ROOT.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module != "__future__":
                parts = (node.module or "").split(".")
                names = [a.name for a in node.names]
                if any(p.startswith("_") for p in parts) or any(n.startswith("_") and not n.startswith("__") for n in names):
                    crossing.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert crossing == []
