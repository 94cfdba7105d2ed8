"""User-given paths and names are never OmegaConf interpolations: a file or folder named with
``${...}``, a backslash, a quote, spaces, ``=`` or a comma is read and written under exactly
that name (the CLI turns its flags into Hydra overrides; ``pipeline.hydra_config.quote``)."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import pytest
from assemblycomplete.geometry import formats
from assemblycomplete.geometry.assembly import Assembly, Brick
from hypothesis import example, given
from hypothesis import strategies as st

from assemblycomplete.cli.complete import overrides_of
from assemblycomplete.cli.main import main
from assemblycomplete.pipeline.hydra_config import compose, quote

NAMES = [
    "x${foo}.json",
    "x${oc.env:HOME}.json",
    "back\\slash.json",
    "it's.json",
    "two words.json",
    "a=b,c.json",
    "trail\\",
    "\\${esc}",
    "\\\\${two}'\\'",
    "${a:${b}}",
    "???",
]


def _tower(n: int) -> Assembly:
    asm = Assembly(name="tower")
    for z in range(n):
        asm.add(Brick("2x4", 10, 10 + 2 * (z % 2), z, 0))
    return asm


def _args(**kw) -> argparse.Namespace:
    base = dict(file="in.json", target=None, reference=None, truth=None, agent=None, stability=None, out=None,
                ldraw_library=None, instructions=False, renderer=None, bricks_per_step=None, no_log=False,
                no_progress=False, jobs=None, overrides=[], no_repair=False, inventory=None, target_source=None)
    return argparse.Namespace(**{**base, **kw})


@pytest.mark.parametrize("name", NAMES)
def test_every_path_flag_reaches_the_config_literally(name):
    cfg = compose(overrides_of(_args(file=name, target=name, truth=name, out=name, ldraw_library=name)))
    cc = cfg.complete
    expect = "./???" if name == "???" else name  # the same path; OmegaConf's missing marker is not a value
    assert [cc.input, cc.target, cc.truth, cc.out, cc.ldraw_library] == [expect] * 5
    assert compose(overrides_of(_args(reference=name))).complete.reference == expect


def test_train_out_and_user_overrides_keep_working():
    weird = "o${foo}\\ut 'q' a=b,c"
    assert compose(["experiment=train_ppo", f"train.out={quote(weird)}"]).train.out == weird
    # the user's own overrides after -- are Hydra's grammar, interpolations included
    cfg = compose(overrides_of(_args(overrides=["complete.input=plain.json", "complete.out=${complete.input}_o"])))
    assert (cfg.complete.input, cfg.complete.out) == ("plain.json", "plain.json_o")


def test_complete_reads_and_writes_under_exactly_the_given_names(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    given, target = _tower(2), _tower(5)
    # a file of the name an interpolation would resolve to must not be read instead
    (tmp_path / "x").mkdir()
    formats.save(_tower(1), tmp_path / "x" / f"{Path.home().name}.json")
    src = tmp_path / "x${oc.env:HOME}.json"
    formats.save(given, src)
    tgt = tmp_path / "t\\arget ${foo} 'q'.json"
    formats.save(target, tgt)
    out = tmp_path / "o${foo}\\ut a=b,c"
    rc = main(["complete", src.name, "--target", tgt.name, "--out", out.name, "--no-log", "--no-progress", "--json"])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    summary = json.loads(captured.out)
    assert summary["bricks_given"] == 2 and summary["bricks_added"] == 3
    assert out.is_dir() and sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["x", src.name, tgt.name, out.name])
    assert len(formats.load(out / "completed.json")) == 5
    runs = Path(os.environ["ASSEMBLYCOMPLETE_RUNS"])  # the run record holds the names as given
    records = [json.loads(r.read_text()) for r in runs.glob("*/run.json")]
    mine = [r["config"]["complete"] for r in records if r["cwd"] == str(tmp_path)]
    assert [(c["input"], c["target"], c["out"]) for c in mine] == [(src.name, tgt.name, out.name)]


SPECIAL = st.sampled_from(["$", "{", "}", "${", "\\", "'", '"', " ", "=", ",", ":", "oc.env:HOME", "a", ".", "/", "\n"])


@given(st.lists(SPECIAL, min_size=1, max_size=12).map("".join))
@example("\\\n")  # a backslash before a final newline (a regex "$" matches before that newline)
def test_any_name_round_trips_through_hydra_and_omegaconf(name):
    """What ``compose`` does with an override's value: Hydra's override grammar, then OmegaConf
    (without composing the whole config, so many names are tried in little time)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    (override,) = OverridesParser.create().parse_overrides([f"complete.input={quote(name)}"])
    value = OmegaConf.create({"v": override.value()}).v
    assert value == ("./???" if name == "???" else name)
