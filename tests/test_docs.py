"""``docs/`` stands on its own: no references outside the repository, and the code it names exists."""

from __future__ import annotations

import importlib
import importlib.util
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = sorted((REPO / "docs").glob("*.md"))
README = REPO / "docs" / "README.md"

# the specification and the issue tracker are not part of the repository; the pages are reference
OUTSIDE = re.compile(r"\bSPEC\b|§|\bissues? #?\d+|\.\./shared|\bthe lead\b|\bthis session\b")


# every page a reader of the repository meets: docs/, the READMEs (root and packages)
PAGES = DOCS + [REPO / "README.md"] + sorted((REPO / "packages").glob("*/README.md"))


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_pages_do_not_point_outside_the_repository(page):
    hits = [f"{page.name}:{n}: {line.strip()}" for n, line in enumerate(page.read_text().splitlines(), 1)
            if OUTSIDE.search(line) or "milestone" in line.lower()]
    assert hits == []


@pytest.mark.parametrize("page", DOCS, ids=lambda p: p.name)
def test_links_between_pages_resolve(page):
    for target in re.findall(r"\]\(([^)#:]+\.md)(?:#[^)]*)?\)", page.read_text()):
        assert (page.parent / target).is_file(), f"{page.name} links to a missing {target}"
    for target in re.findall(r"`docs/([A-Za-z0-9_]+\.md)`", page.read_text()):
        assert (REPO / "docs" / target).is_file(), f"{page.name} names a missing docs/{target}"


def _names() -> list[str]:
    table = README.read_text().split("## From the paper to the code", 1)[1]
    return sorted(set(re.findall(r"`(assemblycomplete(?:\.[A-Za-z_][A-Za-z0-9_]*)+)`", table)))


def _resolve(name: str):
    """Import the longest module prefix of ``name``, then get the rest as attributes."""
    parts = name.split(".")
    for i in range(len(parts), 1, -1):
        modname = ".".join(parts[:i])
        try:
            obj = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name and modname.startswith(exc.name):
                continue  # not a module: the rest are attributes
            raise  # the module exists but one of its imports is missing
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise AssertionError(f"nothing importable in {name}")


def test_the_paper_table_names_at_least_every_part():
    names = _names()
    for needed in ("similarity.s_com", "scaling.pca_scale_factor", "registration.ransac.ransac_pose", "registration.icp.icp",
                   "registration.ransac.fpfh_features", "stability.model.build_lp", "masks.hooking_mask", "reward.Reward"):
        assert any(n.endswith(needed) for n in names), needed


@pytest.mark.parametrize("name", _names())
def test_every_function_the_paper_table_names_exists(name):
    package = ".".join(name.split(".")[:2])
    if importlib.util.find_spec(package) is None:
        pytest.skip(f"{package} is not installed")
    module = name.split(".")[:3]
    if importlib.util.find_spec(".".join(module)) is None and not hasattr(importlib.import_module(package), module[2]):
        pytest.skip(f"{'.'.join(module)} is not in this checkout yet")
    assert _resolve(name) is not None, name
