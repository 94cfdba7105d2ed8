"""Training a few hundred steps on a 12^3 grid; checkpoints; resume; the ppo agent."""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd
import pytest
from assemblycomplete.agents import run_episode
from assemblycomplete.agents.configs import PPOConfig
from assemblycomplete.agents.ppo import CheckpointError, PPOAgent
from assemblycomplete.agents.training import latest_checkpoint, train
from assemblycomplete.env import AssemblyCompleteEnv
from stable_baselines3.common.callbacks import BaseCallback

SMALL = dict(n_envs=2, vec_env="dummy", n_steps=64, batch_size=32, n_epochs=2, checkpoint_every=128, device="cpu")


class _ValidActionsOnly(BaseCallback):
    """Checks every action the policy takes is in the mask it was given."""

    def __init__(self) -> None:
        super().__init__()
        self.checked = 0

    def _on_step(self) -> bool:
        masks, actions = self.locals["action_masks"], self.locals["actions"]
        for m, a in zip(masks, np.asarray(actions).reshape(-1)):
            assert m[int(a)], "the policy took a masked action"
            self.checked += 1
        return True


def test_a_few_hundred_steps_train_without_invalid_actions_and_resume(tmp_path):
    fn = functools.partial(AssemblyCompleteEnv, grid_size=(12, 12, 12))
    check = _ValidActionsOnly()
    model = train(fn, PPOConfig(total_timesteps=384, **SMALL), tmp_path, callbacks=[check], progress=False)
    assert model.num_timesteps == 384 and check.checked == 384
    log = pd.read_csv(tmp_path / "progress.csv")
    losses = log["train/loss"].dropna()
    assert len(losses) >= 2 and losses.nunique() > 1, "the loss does not move"
    ck = latest_checkpoint(tmp_path / "checkpoints")
    assert ck is not None and ck.name == "ppo_384_steps.zip"
    # an interruption after 256 steps: resume continues the step count to the total
    early = tmp_path / "checkpoints" / "ppo_256_steps.zip"
    assert early.is_file()
    resumed = train(fn, PPOConfig(total_timesteps=512, **SMALL), tmp_path / "resumed", resume=early, progress=False)
    assert resumed.num_timesteps == 512
    # the trained checkpoint as the ppo agent: argmax and sampling both pick valid actions
    for deterministic in (True, False):
        env = fn()
        res = run_episode(env, PPOAgent(ck, deterministic=deterministic))
        assert res.terminated or res.truncated
        assert len(res.steps) >= 1


def test_missing_or_incompatible_checkpoints_are_clear_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        PPOAgent(tmp_path / "none.zip")
    bad = tmp_path / "bad.zip"
    bad.write_text("not a zip")
    with pytest.raises(CheckpointError, match="not a checkpoint"):
        PPOAgent(bad)
    import zipfile

    other = tmp_path / "other.zip"
    with zipfile.ZipFile(other, "w") as z:
        z.writestr("data", "{}")
    with pytest.raises(CheckpointError, match="cannot be loaded"):
        PPOAgent(other)


def test_ppo_config_validation():
    with pytest.raises(ValueError, match="unknown PPO option"):
        PPOConfig.from_any({"learning_rat": 1})
    with pytest.raises(ValueError, match="vec_env"):
        PPOConfig.from_any({"vec_env": "threads"})
