"""The layout rules of docs/architecture.md that no linter checks: small files, short
functions, no import circles between modules, no private name imported across modules."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MAX_FILE_LINES = 450
MAX_FUNCTION_LINES = 80
GENERATORS = "packages/library/src/assemblycomplete/library/generators/"
"""The object library's generators: long lists of parts, exempt from the file-size rule only."""


def _python_files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "*.py"], cwd=REPO, capture_output=True, text=True, check=True).stdout
    return [f for f in out.split() if (REPO / f).is_file()]


def _trees():
    for f in _python_files():
        text = (REPO / f).read_text(encoding="utf-8")
        yield f, text, ast.parse(text, filename=f)


def test_no_file_is_over_450_lines():
    long = [f"{f}: {text.count(chr(10))} lines" for f, text, _ in _trees()
            if text.count("\n") > MAX_FILE_LINES and not f.startswith(GENERATORS)]
    assert long == [], f"files over {MAX_FILE_LINES} lines"


def test_no_function_is_over_80_lines():
    long = [f"{f}:{node.lineno} {node.name}: {node.end_lineno - node.lineno + 1} lines"
            for f, _, tree in _trees() for node in ast.walk(tree)
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
            and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES]
    assert long == [], f"functions over {MAX_FUNCTION_LINES} lines"


def test_no_private_name_is_imported_from_another_module():
    """``from x import _name`` reaches into another module's private parts: a helper two modules
    share is public in its (sub)package. Tests may (they check the parts)."""
    found = []
    for f, _, tree in _trees():
        if f.startswith("tests/"):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                found += [f"{f}:{node.lineno} {node.module or '.'}.{a.name}" for a in node.names
                          if a.name.startswith("_") and not a.name.startswith("__")]
    assert found == [], "private names imported across modules"


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (iterative Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(edges.get(w, ())))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        found.append(sorted(comp))
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circles_between_modules():
    grimp = pytest.importorskip("grimp")  # import-linter's graph builder
    graph = grimp.build_graph("assemblycomplete")
    edges = {m: set(graph.find_modules_directly_imported_by(m)) for m in graph.modules}
    assert _cycles(edges) == [], "modules that import each other (directly or in a ring)"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
