"""The valid-only categorical equals sb3-contrib's MaskableCategorical on the full mask."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from assemblycomplete.agents.distribution import ValidActionCategorical, ValidSets
from sb3_contrib.common.maskable.distributions import MaskableCategorical


def _case(seed: int, n: int = 16 * 12**3, b: int = 5):
    g = np.random.default_rng(seed)
    logits = th.as_tensor(g.normal(0, 3, size=(b, n)), dtype=th.float32)
    masks = g.random((b, n)) < g.uniform(0.001, 0.05, size=(b, 1))
    masks[np.arange(b), g.integers(0, n, size=b)] = True  # at least one valid action each
    return logits, masks


@pytest.mark.parametrize("dtype", [th.float32, th.float64])
@pytest.mark.parametrize("seed", range(6))
def test_log_prob_entropy_mode_equal_the_dense_masked_categorical(seed, dtype):
    """float32: to 1e-6 (absolute + relative: float32 itself rounds -13.5 to ~1e-6); float64: to 1e-12."""
    logits, masks = _case(seed)
    logits = logits.to(dtype)
    tol = 1e-6 if dtype == th.float32 else 1e-12
    sets = ValidSets.from_masks(masks)
    ours = ValidActionCategorical(logits[th.as_tensor(sets.segment_ids()), th.as_tensor(sets.indices)], sets)
    ref = MaskableCategorical(logits=logits)
    ref.apply_masking(th.as_tensor(masks))
    assert th.equal(ours.mode(), ref.mode)
    assert th.allclose(ours.entropy(), ref.entropy(), atol=tol, rtol=tol)
    g = np.random.default_rng(seed)
    for _ in range(20):
        acts = th.as_tensor([int(g.choice(np.flatnonzero(m))) for m in masks])
        assert th.allclose(ours.log_prob(acts), ref.log_prob(acts), atol=tol, rtol=tol)
    # and their gradients agree
    lg = logits.clone().requires_grad_(True)
    ours = ValidActionCategorical(lg[th.as_tensor(sets.segment_ids()), th.as_tensor(sets.indices)], sets)
    (ours.log_prob(acts).sum() + ours.entropy().sum()).backward()
    lg2 = logits.clone().requires_grad_(True)
    ref = MaskableCategorical(logits=lg2)
    ref.apply_masking(th.as_tensor(masks))
    (ref.log_prob(acts).sum() + ref.entropy().sum()).backward()
    assert th.allclose(lg.grad, lg2.grad, atol=tol, rtol=tol)


def test_sampling_follows_the_probabilities():
    logits = th.tensor([[0.0, 1.0, 2.0, 3.0, -1.0]])
    masks = np.array([[True, False, True, True, False]])
    sets = ValidSets.from_masks(masks)
    d = ValidActionCategorical(logits[0, th.as_tensor(sets.indices)], sets)
    gen = th.Generator().manual_seed(0)
    draws = np.array([int(d.sample(generator=gen)[0]) for _ in range(4000)])
    assert set(np.unique(draws)) <= {0, 2, 3}
    p = np.exp([0.0, 2.0, 3.0]) / np.exp([0.0, 2.0, 3.0]).sum()
    freq = np.array([(draws == a).mean() for a in (0, 2, 3)])
    assert np.abs(freq - p).max() < 0.03
    acts, probs = d.probabilities()
    assert list(acts) == [0, 2, 3] and np.allclose(probs, p, atol=1e-6)


def test_an_empty_valid_set_is_an_error():
    sets = ValidSets.from_lists([[1, 2], []])
    with pytest.raises(ValueError, match="no valid action"):
        ValidActionCategorical(th.zeros(2), sets)


def test_valid_sets_round_trip_and_select():
    masks = np.zeros((3, 10), bool)
    masks[0, [1, 4]] = masks[1, [0]] = masks[2, [3, 5, 9]] = True
    s = ValidSets.from_masks(masks)
    assert list(s.counts) == [2, 1, 3] and s.batch == 3
    t = s.select(np.array([2, 0]))
    assert list(t.indices) == [3, 5, 9, 1, 4]


def test_an_invalid_action_gets_the_masked_categoricals_log_prob():
    """An action outside a state's valid set: about -1e8 below the valid ones, as sb3-contrib's
    masked categorical gives it (its logit is -1e8), never an index error or a valid value."""
    logits, masks = _case(3)
    logits = logits.to(th.float64)
    sets = ValidSets.from_masks(masks)
    ours = ValidActionCategorical(logits[th.as_tensor(sets.segment_ids()), th.as_tensor(sets.indices)], sets)
    ref = MaskableCategorical(logits=logits)
    ref.apply_masking(th.as_tensor(masks))
    acts = th.as_tensor([int(np.flatnonzero(~m)[0]) for m in masks])  # one invalid action per state
    got, want = ours.log_prob(acts), ref.log_prob(acts)
    assert (got < -1e7).all() and th.isfinite(got).all()
    assert th.allclose(got, want, rtol=1e-6, atol=0.0)
    # a batch that mixes valid and invalid actions keeps the valid ones' exact values
    mixed = acts.clone()
    mixed[0] = int(np.flatnonzero(masks[0])[0])
    assert th.allclose(ours.log_prob(mixed)[0], ref.log_prob(mixed)[0], atol=1e-12, rtol=1e-12)
