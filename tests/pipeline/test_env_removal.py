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


def test_the_committed_checkpoint_with_removal_actions_is_one_error(tmp_path, capsys):
    """The committed policy's actor head has the 16 placement channels; the action space of
    env.removal=true has 17: refused before any work, naming the checkpoint and both counts."""
    src = _write(cantilever(5, grid=GRID, x0=10, y0=10), tmp_path / "in.ldr")
    code = main(["complete", str(src), "--target", str(src), "--agent", "ppo", "--out", str(tmp_path / "o"),
                 "--no-progress", "--", "env.removal=true"])
    err = capsys.readouterr().err
    assert code == 2 and not (tmp_path / "o").exists(), err
    assert "model.zip" in err and "16 channels" in err and "env.removal=true has 17" in err


def test_the_head_must_match_the_action_space_and_training_with_removals_is_allowed():
    import pytest

    from assemblycomplete.pipeline.complete_config import CompletionError
    from assemblycomplete.pipeline.config_checks import check_config
    from assemblycomplete.pipeline.hydra_config import compose

    check_config(compose(["env.removal=true"]), "train")  # (a new policy's head follows the env)
    check_config(compose(["env.removal=true", "agent=greedy"]), "complete")
    check_config(compose(["agent=ppo"]), "complete")  # the committed checkpoint without removals
    with pytest.raises(CompletionError, match="16 channels, the action space of env.removal=true has 17"):
        check_config(compose(["agent=ppo", "env.removal=true"]), "complete")


def test_a_checkpoint_with_removals_needs_them(tmp_path):
    """An (untrained) policy saved from an env with removals: accepted with env.removal=true,
    refused without (its head has 17 channels)."""
    import pytest
    from assemblycomplete.agents.configs import PPOConfig
    from assemblycomplete.agents.training import build_model
    from assemblycomplete.env import AssemblyCompleteEnv
    from stable_baselines3.common.vec_env import DummyVecEnv

    from assemblycomplete.pipeline.complete_config import CompletionError
    from assemblycomplete.pipeline.config_checks import check_config
    from assemblycomplete.pipeline.hydra_config import compose

    vec = DummyVecEnv([lambda: AssemblyCompleteEnv(grid_size=(12, 12, 12), removal=True)])
    build_model(vec, PPOConfig(n_steps=8, batch_size=8, device="cpu")).save(tmp_path / "r.zip")
    ck = f"agent.checkpoint={tmp_path / 'r.zip'}"
    check_config(compose(["agent=ppo", ck, "env.removal=true"]), "complete")
    with pytest.raises(CompletionError, match="r.zip: .*17 channels, the action space of env.removal=false has 16"):
        check_config(compose(["agent=ppo", ck]), "complete")
