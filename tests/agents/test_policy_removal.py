"""The voxel policy with removal actions (``env.removal``): a 17-channel actor head taken from the
action space, a crop box that holds every removable brick's anchor, channel 16 read like the
others, a tiny training whose checkpoint reloads with its head; without removals, 16 channels."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import torch as th
from assemblycomplete.agents import run_episode
from assemblycomplete.agents.configs import PPOConfig
from assemblycomplete.agents.network import VoxelPolicyNet
from assemblycomplete.agents.policy import VoxelMaskablePolicy, allowed_boxes
from assemblycomplete.agents.ppo import CheckpointError, PPOAgent, checkpoint_channels
from assemblycomplete.agents.training import latest_checkpoint, train
from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask
from assemblycomplete.env.removal import REMOVAL_CHANNEL, removal_action
from assemblycomplete.env.task import default_task
from assemblycomplete.geometry import Brick
from sb3_contrib.common.maskable.distributions import MaskableCategorical

from tests.agents.test_training import SMALL, _ValidActionsOnly

GRID = (12, 12, 12)
STRAY = Brick("1x1", 0, 0, 0)
"""A loose brick in a corner, outside the allowed region: its removal is valid."""


def _policy(env, **kw):
    return VoxelMaskablePolicy(env.observation_space, env.action_space, lambda _: 3e-4, **kw)


def _obs(o):
    return {k: th.as_tensor(v[None]) for k, v in o.items()}


def _stray_env(**kw) -> AssemblyCompleteEnv:
    """The default table with :data:`STRAY` added, removal actions on."""
    task = default_task(GRID)
    asm = task.initial.copy()
    asm.add(STRAY)
    env = AssemblyCompleteEnv(CompletionTask(asm, task.target, name="table_and_stray"), grid_size=GRID,
                              removal=True, **kw)
    env.reset(seed=0)
    return env


def _dense_check(policy, env) -> MaskableCategorical:
    """The policy's distribution against MaskableCategorical on the logits laid out in the full
    ``(17, X, Y, Z)`` action map: same mode, entropy and log-prob of every valid action."""
    obs, mask = _obs(env.observation()), env.action_masks()[None]
    with th.no_grad():
        logits, _, lo, hi = policy.run_network(obs)
        assert logits.shape[1] == REMOVAL_CHANNEL + 1
        ours = policy.distribution(logits, lo, hi, mask, GRID)
        full = th.full((1, REMOVAL_CHANNEL + 1, *GRID), 7.0)
        full[:, :, lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = logits
        ref = MaskableCategorical(logits=full.reshape(1, -1))
        ref.apply_masking(th.as_tensor(mask))
        assert int(ours.mode()[0]) == int(ref.mode[0])
        assert th.allclose(ours.entropy(), ref.entropy(), atol=1e-6)
        for a in np.flatnonzero(mask[0]):
            lp = ours.log_prob(th.tensor([a]))
            assert th.isfinite(lp).all() and th.allclose(lp, ref.log_prob(th.tensor([a])), atol=1e-6)
    return ours


def test_the_head_follows_the_action_space():
    on, off = _stray_env(), AssemblyCompleteEnv(grid_size=GRID)
    assert _policy(on).n_channels == 17 and _policy(off).n_channels == 16
    assert _policy(on).net_kwargs["channels"] == 17
    with pytest.raises(ValueError, match="16 channels.*Discrete"):
        _policy(on, net_kwargs={"channels": 16})
    with pytest.raises(ValueError, match="not 18"):
        VoxelPolicyNet(channels=18)


def test_removal_actions_have_finite_log_probs_and_the_box_holds_their_anchors():
    env = _stray_env()
    mask = env.action_masks()
    stray = removal_action(env, STRAY)
    assert mask[stray] and mask[: env.layout.n].any()
    lo, hi = allowed_boxes(th.as_tensor(env.observation()["grid"][None, 2]))
    assert (np.array([0, 0, 0]) < lo[0]).any(), "the test needs the stray brick outside the allowed region's box"
    policy = _policy(env)
    _dense_check(policy, env)
    with th.no_grad():  # a head of 16 channels cannot read the removal: a clear error
        logits16, _, lo16, hi16 = _policy(AssemblyCompleteEnv(grid_size=GRID)).run_network(_obs(env.observation()))
        small = _policy(AssemblyCompleteEnv(grid_size=GRID))
        with pytest.raises(ValueError, match="beyond the policy's 16 channels"):
            small.distribution(logits16, lo16, hi16, mask[None], GRID)


def test_where_only_removals_are_valid_the_policy_takes_one_off():
    env = _stray_env(inventory=0)  # nothing to place: every valid action is a removal
    mask = env.action_masks()
    assert not mask[: env.layout.n].any() and mask[env.layout.n:].sum() >= 2
    policy = _policy(env)
    _dense_check(policy, env)
    for deterministic in (True, False):
        a = int(PPOAgent.from_policy(policy, deterministic=deterministic).act(env.observation(), mask, env))
        assert mask[a] and a >= env.layout.n
    obs, reward, terminated, truncated, info = env.step(a)
    assert info["removed"] is not None and info["removals"] == 1


@pytest.mark.slow
def test_a_tiny_training_with_removals_reloads_with_its_17_channels(tmp_path):
    fn = functools.partial(_stray_env)
    check = _ValidActionsOnly()
    model = train(fn, PPOConfig(total_timesteps=256, **SMALL), tmp_path, callbacks=[check], progress=False)
    assert model.num_timesteps == 256 and check.checked == 256 and model.policy.n_channels == 17
    ck = latest_checkpoint(tmp_path / "checkpoints")
    assert ck is not None and checkpoint_channels(ck) == 17
    agent = PPOAgent(ck)
    assert agent.policy.n_channels == 17 and agent.model.policy_kwargs["net_kwargs"]["channels"] == 17
    res = run_episode(_stray_env(), agent)
    assert res.terminated or res.truncated
    # resuming on an environment without removals is refused (its action space is another)
    with pytest.raises(CheckpointError, match="cannot be loaded"):
        train(functools.partial(AssemblyCompleteEnv, grid_size=GRID), PPOConfig(total_timesteps=384, **SMALL),
              tmp_path / "resumed", resume=ck, progress=False)
