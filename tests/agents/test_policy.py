"""The voxel policy: action-index order, crop, any grid size, compact buffer."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from assemblycomplete.agents.buffer import CompactMaskableDictRolloutBuffer
from assemblycomplete.agents.distribution import ValidSets
from assemblycomplete.agents.policy import VoxelMaskablePolicy, allowed_box
from assemblycomplete.env import AssemblyCompleteEnv
from sb3_contrib.common.maskable.distributions import MaskableCategorical


def _policy(env, **kw):
    return VoxelMaskablePolicy(env.observation_space, env.action_space, lambda _: 3e-4, **kw)


def _obs(o):
    return {k: th.as_tensor(v[None]) for k, v in o.items()}


@pytest.mark.parametrize("grid", [(12, 12, 12), (16, 14, 12)])
def test_logits_are_in_action_index_order_and_match_the_dense_path(grid):
    env = AssemblyCompleteEnv(grid_size=grid)
    obs, _ = env.reset()
    policy = _policy(env)
    ob = _obs(obs)
    mask = env.action_masks()[None]
    with th.no_grad():
        logits, values, lo, hi = policy.run_network(ob)
        assert logits.shape[:2] == (1, 16) and tuple(logits.shape[2:]) == tuple(hi - lo)
        ours = policy.distribution(logits, lo, hi, mask, grid)
        # the same logits placed in the full (16, X, Y, Z) layout: action a is logits[channel, x, y, z]
        full = th.full((1, 16, *grid), 7.0)  # masked out anyway
        full[:, :, lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = logits
        ref = MaskableCategorical(logits=full.reshape(1, -1))
        ref.apply_masking(th.as_tensor(mask))
        assert int(ours.mode()[0]) == int(ref.mode[0])
        assert th.allclose(ours.entropy(), ref.entropy(), atol=1e-6)
        for a in np.flatnonzero(mask[0]):
            assert th.allclose(ours.log_prob(th.tensor([a])), ref.log_prob(th.tensor([a])), atol=1e-6)
    # every valid corner lies in the allowed region's box (the crop)
    c, x, y, z = np.unravel_index(np.flatnonzero(mask[0]), (16, *grid))
    assert (x >= lo[0]).all() and (x < hi[0]).all() and (z >= lo[2]).all() and (z < hi[2]).all()
    assert values.shape == (1,)


def test_the_same_weights_run_on_any_grid():
    small = AssemblyCompleteEnv(grid_size=(12, 12, 12))
    big = AssemblyCompleteEnv(grid_size=(20, 18, 16))
    policy = _policy(small)
    obs, _ = big.reset()
    with th.no_grad():
        acts, values, logp = policy(_obs(obs), action_masks=big.action_masks()[None])
    assert big.action_masks()[int(acts[0])]


def test_policy_refuses_to_choose_without_a_mask_but_values_need_none():
    env = AssemblyCompleteEnv(grid_size=(12, 12, 12))
    obs, _ = env.reset()
    policy = _policy(env)
    with pytest.raises(ValueError, match="action_masks"):
        policy(_obs(obs))
    assert policy.predict_values(_obs(obs)).shape == (1, 1)


def test_allowed_box_is_the_union_over_the_batch():
    a = th.zeros(2, 8, 8, 8)
    a[0, 1, 2, 3] = 1
    a[1, 5, 6, 7] = 1
    lo, hi = allowed_box(a)
    assert list(lo) == [1, 2, 3] and list(hi) == [6, 7, 8]


def test_compact_buffer_stores_index_lists_and_serves_them():
    env = AssemblyCompleteEnv(grid_size=(12, 12, 12))
    obs, _ = env.reset()
    buf = CompactMaskableDictRolloutBuffer(4, env.observation_space, env.action_space, device="cpu", n_envs=2)
    masks = []
    for _ in range(4):
        m = np.stack([env.action_masks(), env.action_masks()])
        masks.append(m)
        o = {k: np.stack([v, v]) for k, v in obs.items()}
        buf.add(o, np.array([[0], [1]]), np.zeros(2), np.zeros(2), th.zeros(2), th.zeros(2), action_masks=m)
    assert buf.observations["grid"].dtype == np.uint8
    assert buf.nbytes_masks() < 2 * 4 * env.action_masks().sum() * 4 + 1
    buf.compute_returns_and_advantage(th.zeros(2), np.zeros(2))
    samples = list(buf.get(3))
    assert sum(s.action_masks.batch for s in samples) == 8
    s = samples[0]
    assert isinstance(s.action_masks, ValidSets)
    assert np.array_equal(s.action_masks.indices[: s.action_masks.counts[0]], np.flatnonzero(env.action_masks()))


def test_the_crop_gives_the_whole_grid_networks_logits_and_values_independent_of_the_batch():
    """With ``pad`` at the receptive radius and an even crop start, the logits in the allowed
    region's box are exactly those of the network run on the whole workspace; a state's value does
    not depend on the other states of its batch."""
    from assemblycomplete.agents.network import RECEPTIVE_RADIUS

    env = AssemblyCompleteEnv(grid_size=(24, 22, 20))
    obs, _ = env.reset(seed=0)
    policy = _policy(env, pad=RECEPTIVE_RADIUS)
    ob = _obs(obs)
    with th.no_grad():
        logits, value, lo, hi = policy.run_network(ob)
        assert (hi - lo < np.array([24, 22, 20])).any(), "the test needs a crop smaller than the grid"
        feats = policy.extract_features(ob)
        full, _ = policy.net(feats["grid"], feats["inventory"])
        crop = full[:, :, lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        assert th.allclose(logits, crop, atol=1e-6)
        # the same state beside another one whose allowed region is elsewhere: same value and logits
        other = {k: v.clone() for k, v in ob.items()}
        other["grid"][:, 2] = 0
        other["grid"][:, 2, :3, :3, :3] = 1
        both = {k: th.cat([ob[k], other[k]]) for k in ob}
        logits2, values2, lo2, hi2 = policy.run_network(both)
        a, b = lo - lo2, hi - lo2
        assert th.allclose(values2[0], value[0], atol=1e-6)
        assert th.allclose(logits2[:1, :, a[0]:b[0], a[1]:b[1], a[2]:b[2]], logits, atol=1e-6)


def test_allowed_boxes_are_per_state_and_their_union_is_the_batch_box():
    from assemblycomplete.agents.policy import allowed_boxes

    rng = np.random.default_rng(0)
    a = th.as_tensor(rng.random((5, 9, 8, 7)) > 0.97)
    a[3] = False  # an empty state: the whole grid
    lo, hi = allowed_boxes(a)
    for i in range(5):
        ref_lo, ref_hi = allowed_box(a[i : i + 1])
        assert list(lo[i]) == list(ref_lo) and list(hi[i]) == list(ref_hi)
    ulo, uhi = allowed_box(a[[0, 1, 2, 4]])
    assert list(lo[[0, 1, 2, 4]].min(axis=0)) == list(ulo) and list(hi[[0, 1, 2, 4]].max(axis=0)) == list(uhi)


def test_compact_buffer_serves_each_sample_its_own_mask():
    """Distinct masks per (step, env): every sample of a shuffled minibatch comes with the mask
    that was stored beside its own action."""
    env = AssemblyCompleteEnv(grid_size=(12, 12, 12))
    obs, _ = env.reset()
    n_steps, n_envs = 5, 3
    buf = CompactMaskableDictRolloutBuffer(n_steps, env.observation_space, env.action_space, device="cpu",
                                           n_envs=n_envs)
    rng = np.random.default_rng(0)
    stored = {}
    for t in range(n_steps):
        m = rng.random((n_envs, env.action_space.n)) < 1e-3  # a different set per sample
        acts = np.array([[t * n_envs + e] for e in range(n_envs)])  # distinct: they name the sample
        m[np.arange(n_envs), acts[:, 0]] = True
        for e in range(n_envs):
            stored[int(acts[e, 0])] = np.flatnonzero(m[e])
        o = {k: np.stack([v] * n_envs) for k, v in obs.items()}
        buf.add(o, acts, np.zeros(n_envs), np.zeros(n_envs), th.zeros(n_envs), th.zeros(n_envs), action_masks=m)
    buf.compute_returns_and_advantage(th.zeros(n_envs), np.zeros(n_envs))
    seen = 0
    for s in buf.get(4):
        sets = s.action_masks
        offsets = np.concatenate([[0], np.cumsum(sets.counts)])
        for i, a in enumerate(s.actions.flatten().long().tolist()):
            assert np.array_equal(sets.indices[offsets[i]:offsets[i + 1]], stored[a])
            seen += 1
    assert seen == n_steps * n_envs
