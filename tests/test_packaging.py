"""Each package declares exactly the third-party dependencies it imports."""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ["core", "geometry", "inference", "library", "env", "agents", "evaluation"]
ROOT_MODULES = {"cli", "pipeline", "protocols", "benchmarks"}
"""Modules of the root distribution itself (src/assemblycomplete/)."""
# import name -> distribution name, where they differ
DIST_OF = {"hydra": "hydra-core", "mpl_toolkits": "matplotlib", "yaml": "pyyaml", "sklearn": "scikit-learn", "PIL": "pillow", "rerun": "rerun-sdk", "sb3_contrib": "sb3-contrib", "stable_baselines3": "stable-baselines3"}


def _imports(src_dir: Path) -> set[str]:
    found: set[str] = set()
    for py in src_dir.rglob("*.py"):
        tree = ast.parse(py.read_text(encoding="utf-8"), filename=str(py))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    found.add(alias.name)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module == "assemblycomplete":
                found.update(f"assemblycomplete.{alias.name}" for alias in node.names)  # from assemblycomplete import library
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module)
    return found


def _distributions(imports: set[str]) -> set[str]:
    dists = set()
    for name in imports:
        top = name.split(".")[0]
        if top in sys.stdlib_module_names or top == "__future__":
            continue
        if top == "assemblycomplete":
            part = name.split(".")[1]
            if part not in ROOT_MODULES:
                dists.add("assemblycomplete-" + part)
            continue
        dists.add(DIST_OF.get(top, top).lower())
    return dists


def _declared(pkg: str | None) -> set[str]:
    pyproject = REPO / "pyproject.toml" if pkg is None else REPO / "packages" / pkg / "pyproject.toml"
    meta = tomllib.loads(pyproject.read_text())
    return {re.split(r"[<>=!~\[ ;]", d, maxsplit=1)[0].lower() for d in meta["project"]["dependencies"]}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_declares_what_it_imports(pkg):
    src = REPO / "packages" / pkg / "src"  # the package and its Hydra plugin module, if any
    used = _distributions(_imports(src)) - {f"assemblycomplete-{pkg}"}
    declared = _declared(pkg)
    assert used - declared == set(), f"{pkg} imports undeclared distributions"
    assert declared - used == set(), f"{pkg} declares distributions it never imports"


# Hydra launcher plugins are found by Hydra at run time, never imported by our code (nor is
# tensorboard, which SB3's logger writes to when training); the
# root distribution ties all five packages together, whether or not the CLI uses each yet.
PLUGINS = {"hydra-joblib-launcher", "hydra-submitit-launcher", "tensorboard"} | {f"assemblycomplete-{p}" for p in PACKAGES}


def test_root_declares_what_cli_and_experiments_import():
    siblings = {p.stem for p in (REPO / "experiments").glob("*.py")}  # the entry points import their neighbours
    used = _distributions(_imports(REPO / "src") | (_imports(REPO / "experiments") - siblings))
    used = {"hydra-core" if d == "hydra" else d for d in used}
    declared = _declared(None)
    assert used - declared == set(), "the CLI or experiments import undeclared distributions"
    assert declared - used - PLUGINS == set(), "the root declares distributions nothing imports"
