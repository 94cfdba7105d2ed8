"""The environment's removal actions in the main job (``env.removal=true``): a brick of the input
that the target does not hold is taken off by the greedy agent (the target is the file alone,
``complete.evidence=[]``: the evidence stage would build towards the input's own cells), and the
outputs say so: the metrics, the instructions (taken off first), the episode log's ``/step`` and
its Rerun recording."""

from __future__ import annotations

import csv
import json

from assemblycomplete.evaluation.episode_log import read_episode
from assemblycomplete.evaluation.rerun_recording import record_episode
from assemblycomplete.geometry import Brick, formats
from assemblycomplete.geometry.stability import analyze
from mcap.reader import make_reader

from assemblycomplete.cli.main import main
from tests.evaluation.test_recording import read_rrd
from tests.geometry.test_stability_removal import cantilever
from tests.pipeline.test_repair import GRID, _write

STRAY = Brick("2x2", 30, 30, 0)


def test_a_stray_brick_is_taken_off_and_every_output_says_so(tmp_path, capsys):
    asm = cantilever(5, grid=GRID, x0=10, y0=10)
    target = asm.copy()
    for z in range(3):  # a block to build beside the column
        for x, y in ((6, 10), (8, 10), (6, 12), (8, 12)):
            target.add(Brick("2x2", x, y, z))
    asm.add(STRAY)  # not in the target: taking it off raises S_com
    src, tgt = _write(asm, tmp_path / "in.ldr"), _write(target, tmp_path / "t.ldr")
    o = tmp_path / "o"
    code = main(["complete", str(src), "--target", str(tgt), "--json", "--out", str(o), "--no-progress", "--no-repair",
                 "--instructions", "--renderer", "builtin", "--", "env.tol=0", "env.removal=true", "complete.evidence=[]"])
    text, err = capsys.readouterr()
    assert code == 0, err
    res = json.loads(text)
    m = json.loads((o / "metrics.json").read_text())["metrics"]
    assert res["bricks_given"] == len(asm) and res["bricks_added"] > 0 and m["repair"] is None
    back = formats.load(o / "completed.ldr")
    assert STRAY.pose() not in {b.pose() for b in back} and analyze(back).stable
    assert back.metadata["bricks_taken_off"] == [{"type": "2x2", "x": 30, "y": 30, "z": 0, "ori": 0}]
    assert back.metadata["bricks_given"] == len(asm) - 1
    steps = list(csv.DictReader((o / "steps.csv").open()))
    assert steps[0]["action"] == "take_off" and [s["action"] for s in steps[1:]].count("take_off") == 0
    log = read_episode(o / "episode.mcap")
    kinds = [s.get("kind", "place") for s in log.steps]
    assert kinds.count("remove") == 1 and log.removed_bricks == [STRAY] and len(log.added_bricks) == res["bricks_added"]
    with (o / "episode.mcap").open("rb") as fh:  # the Foxglove scene: the input again, less the brick
        scenes = [json.loads(m.data) for _, c, m in make_reader(fh).iter_messages() if c.topic == "/scene/input"]
    assert [len(s["entities"][0]["cubes"]) for s in scenes] == [len(asm), len(asm) - 1]
    rec = record_episode(log, tmp_path / "e.rrd")
    data = read_rrd(rec.path)
    i = kinds.index("remove")
    (step, removed), = data["/world/removed"]
    assert step == i and len(removed["Boxes3D:centers"]) == 1
    inputs = data["/world/input"]
    assert [s for s, _ in inputs] == [0, i] and len(inputs[-1][1]["Boxes3D:centers"]) == len(asm) - 1
    assert len(data["/world/added"]) == res["bricks_added"]


def test_the_ppo_agent_with_removal_actions_is_one_error(tmp_path, capsys):
    """The voxel policy has logits for the 16 placement channels only: refused before any work."""
    src = _write(cantilever(5, grid=GRID, x0=10, y0=10), tmp_path / "in.ldr")
    code = main(["complete", str(src), "--target", str(src), "--agent", "ppo", "--out", str(tmp_path / "o"),
                 "--no-progress", "--", "env.removal=true"])
    err = capsys.readouterr().err
    assert code == 2 and "env.removal=true" in err and "PPO" in err and not (tmp_path / "o").exists()


def test_training_with_removal_actions_is_refused_and_the_greedy_agent_is_not():
    import pytest

    from assemblycomplete.pipeline.complete_config import CompletionError
    from assemblycomplete.pipeline.config_checks import check_config
    from assemblycomplete.pipeline.hydra_config import compose

    with pytest.raises(CompletionError, match="env.removal=true"):
        check_config(compose(["env.removal=true"]), "train")
    check_config(compose(["env.removal=true", "agent=greedy"]), "complete")  # (no error)
