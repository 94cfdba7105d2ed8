"""Property-based fuzzing of the command line: any arguments give a result or a clear error.

The argument lists are built from the parser itself (every subcommand, every option and its
choices, found by introspection, so a new command is fuzzed as soon as it is registered),
filled with hostile values (numbers out of range, other scripts' digits, NaN, empty
strings, paths that are missing, folders, unwritable, of the wrong format) and junk tokens.
Each list is run through :func:`assemblycomplete.cli.main.main`, which must return 0, 1 or
2 -- never raise -- with an ``error:`` or argparse ``usage`` message for 2, no traceback,
and no temporary file left behind.

Commands whose real work takes seconds run on small inputs: ``match`` against a two-object
library with one job, ``library`` on a two-object copy, ``bench`` with its benchmark replaced
by a stub that returns figures (the command's own argument and output handling is what is
fuzzed), ``demo`` only with example folders that lack the examples, ``runs`` on a small store
of its own (``runs export --mlflow`` only with ``--csv`` too, a usage error). Commands this file does
not know yet are fuzzed at the parsing level only.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick
from hypothesis import given
from hypothesis import strategies as st

from assemblycomplete.cli.main import build_parser, main

RUN = {"convert", "similarity", "stability", "library", "match", "bench", "demo", "runs"}
"""Subcommands run for real (with the guards below); any other is only parsed."""

VALUES = ["--", "-", "x", "a b", "nope", "partial", "icp", "native", "voxels", "\x00", "..", "/"]


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("cli-fuzz")
    asm = Assembly(name="tower", category="block")
    for z in range(4):
        for x in range(3):
            asm.add(Brick("2x4", 2 * x, 0 if z % 2 == 0 else 2, z, 0))
    good = root / "good.json"
    formats.save(asm, good)
    formats.save(asm, root / "good.ldr")
    formats.save(Assembly(bricks=[Brick("2x2", 0, 0, 0)]), root / "tiny.txt")
    (root / "bad.ldr").write_text("1 4 1e400 0 0 1 0 0 0 1 0 0 0 1 3001.dat\n")
    (root / "blank").write_text("\n")
    grid = np.zeros((6, 6, 6), bool)
    grid[1:4, 1:3, 0:2] = True
    np.save(root / "shape.npy", grid)
    np.save(root / "empty.npy", np.zeros((3, 3, 3), bool))
    lib = root / "lib"
    lib.mkdir()
    for i, name in enumerate(("block_a", "block_b")):
        a = Assembly(name=name, category="block")
        for z in range(3):
            for x in range(2 + i):
                a.add(Brick("2x4", 2 * x, 0 if z % 2 == 0 else 2, z, 0))
        formats.save(a, lib / f"{name}.json")
    from assemblycomplete.library import DATA_DIR

    index = json.loads((DATA_DIR / "index.json").read_text())
    index["objects"] = [r for r in index["objects"] if r["name"] in ("chair_tiny", "table")]
    small = root / "small_lib"
    small.mkdir()
    for row in index["objects"]:
        shutil.copy(DATA_DIR / row["file"], small / row["file"])
    (small / "index.json").write_text(json.dumps(index))
    (root / "afile").write_text("x")
    (root / "folder").mkdir()
    out = root / "out"
    out.mkdir()
    from assemblycomplete.evaluation.runs import Run, RunStore

    store = RunStore(root / "store")  # a small run store for `runs`: one finished, one failed run
    Run(store, kind="align", experiment="smoke", config={"seed": 0}, overrides=["seed=0"]).start().finish({"x": 1})
    Run(store, kind="align", experiment="smoke", config={"seed": 1}, overrides=["seed=1"]).start().fail(ValueError("v"))
    return {"root": root, "good": good, "lib": lib, "small": small, "out": out, "store": store.root}


def _paths(w: dict[str, Path]) -> dict[str, list[str]]:
    r, o = w["root"], w["out"]
    good = [str(w["good"]), str(r / "good.ldr")] * 3  # weighted: most runs should get past the input
    inputs = [*good, str(r / "tiny.txt"), str(r / "bad.ldr"), str(r / "blank"),
              str(r / "shape.npy"), str(r / "empty.npy"), str(r / "missing.json"), str(r / "folder"), "/dev/null"]
    outputs = [str(o / "o.json"), str(o / "o.ldr"), str(o / "o.mpd"), str(o / "o.txt"), str(o / "o.png"),
               str(o / "o.svg"), str(o / "o.xyz"), str(o / "o"), str(o / "sub" / "o.json"), str(r / "afile" / "o.json"),
               str(o) + "/", str(o / ("n" * 250 + ".json")), str(o / ("n" * 300 + ".png"))]
    folders = [str(w["lib"]), str(w["small"]), str(r / "folder"), str(r / "afile"), str(r / "missing")]
    return {"inputs": inputs, "outputs": outputs, "folders": folders, "all": inputs + outputs + folders}


POOLS = {"input": "inputs", "file": "inputs", "a": "inputs", "b": "inputs", "output": "outputs", "png": "outputs",
         "out": "outputs", "sheet": "outputs", "dir": "folders", "library": "folders", "examples": "folders"}


def _commands(parser: argparse.ArgumentParser, prefix=()) -> dict[tuple[str, ...], argparse.ArgumentParser]:
    """Every leaf (sub)command: ``("library", "show") -> its parser``."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        return {prefix: parser}
    out = {}
    for name, p in subs[0].choices.items():
        out.update(_commands(p, (*prefix, name)))
    return out


PARSER = build_parser()
COMMANDS = _commands(PARSER)


NUMBERS_OK = ["0", "1", "2", "3", "10", "0.5", "1.5"]
NUMBERS_BAD = ["-1", "1073741824", str(2**64), "1e400", "nan", "inf", "1e3", "1_000", "٣", "４", "", " ", "x"]
NAMES = ["chair_tiny", "table", "block_a", "nope", ""]


def _value(draw, action: argparse.Action, paths: dict[str, list[str]]) -> str:
    """A value for ``action``: mostly plausible (a choice, a small number, a path), often hostile."""
    hostile = draw(st.integers(0, 9)) < 3
    kind = getattr(action.type, "__name__", "")
    if action.choices and not hostile:
        return str(draw(st.sampled_from(list(action.choices))))
    if kind in ("integer", "number", "int", "float"):
        return draw(st.sampled_from(NUMBERS_BAD if hostile else NUMBERS_OK))
    if action.dest in ("name", "only", "exclude"):
        return draw(st.sampled_from(NAMES))
    if hostile:
        return draw(st.sampled_from(VALUES) | st.text(max_size=6) | st.sampled_from(paths["all"]))
    return draw(st.sampled_from(paths[POOLS.get(action.dest, "all")]))


@st.composite
def argv_for(draw, command: tuple[str, ...], paths: dict[str, list[str]]):
    parser = COMMANDS[command]
    argv = list(command)
    options = [a for a in parser._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]
    positionals = [a for a in parser._actions if not a.option_strings and not isinstance(a, argparse._SubParsersAction)]
    for a in positionals:
        if draw(st.integers(0, 19)) > 0:
            argv.append(_value(draw, a, paths))
    for _ in range(draw(st.integers(0, 4))):
        if not options:
            break
        a = draw(st.sampled_from(options))
        argv.append(draw(st.sampled_from(a.option_strings)))
        if a.nargs != 0:
            count = 1 if a.nargs in (None, "?") else draw(st.integers(0, 2))
            argv.extend(_value(draw, a, paths) for _ in range(count))
    if draw(st.integers(0, 19)) == 0:
        argv.insert(draw(st.integers(1, len(argv))), draw(st.sampled_from(["--bogus", "-x", "--json=1", "extra"])))
    return argv


def _guard(argv: list[str], w: dict[str, Path]) -> list[str]:
    """Keep the expensive commands cheap (appended options win over the fuzzed ones)."""
    cmd = argv[0]
    if cmd == "match":
        return [*argv, "--library", str(w["lib"]), "--jobs", "1"]
    if cmd == "library":
        if argv[1:2] == ["build"]:
            return [*argv, "--only", "no_such_object", "--out", str(w["out"] / "libbuild")]
        if argv[1:2] in (["sheet"], ["show"], ["list"]):
            return [*argv, "--dir", str(w["small"])]
    if cmd == "demo":
        return [*argv, "--examples", str(w["root"] / "folder")]
    if cmd == "runs" and argv[1:2] == ["export"] and "--mlflow" in argv:
        return [*argv, "--csv", str(w["out"] / "runs.csv")]  # (both: a usage error; MLflow is never started)
    if cmd == "runs" and len(argv) > 1:
        return [*argv, "--store", str(w["store"])]
    return argv


def _bench_stub(monkeypatch) -> None:
    import types

    from assemblycomplete.cli import bench

    def run(seed=0, repeats=3, **kwargs):
        return {"fast_seconds": 0.01, "reference_seconds": float("nan"), "ratio": float("inf"), "seed": seed,
                "repeats": repeats, "same_answer": True}

    class AnyBenchmark:  # every attribute is the stub, whatever the benchmark function is called
        def __getattr__(self, name):
            return run

    monkeypatch.setattr(bench, "importlib", types.SimpleNamespace(import_module=lambda name: AnyBenchmark()))


def _no_temporaries(root: Path) -> None:
    left = [str(p) for p in root.rglob(".*") if p.name not in (".", "..")]
    assert left == [], left


@pytest.mark.parametrize("command", sorted(COMMANDS), ids=" ".join)
def test_any_arguments_give_a_result_or_a_clear_error(command, world, monkeypatch, capsys):
    monkeypatch.chdir(world["out"])  # relative default outputs (library sheet, demo) land in the scratch folder
    _bench_stub(monkeypatch)
    paths = _paths(world)
    limit = 12 if command[0] == "match" else None

    @given(argv_for(command, paths))
    def check(argv):
        if command[0] not in RUN:
            try:
                PARSER.parse_args(argv)
            except SystemExit as exc:
                assert exc.code in (0, 2)
            capsys.readouterr()
            return
        rc = main(_guard(argv, world))
        out, err = capsys.readouterr()
        assert rc in (0, 1, 2), (argv, rc, err)
        assert "Traceback" not in err, (argv, err)
        if rc == 2:
            assert err.startswith(("error: ", "usage: ")) and ("error" in err), (argv, err)
        _no_temporaries(world["root"])

    if limit is not None:
        from hypothesis import settings

        check = settings(max_examples=limit)(check)
    check()


def test_every_subcommand_is_fuzzed():
    assert {c[0] for c in COMMANDS} >= RUN
    assert ("library", "build") in COMMANDS and ("bench", "similarity") in COMMANDS
    # the environment variables are part of the argument surface too
    assert os.environ.get("ASSEMBLYCOMPLETE_MAX_GRID") is None
