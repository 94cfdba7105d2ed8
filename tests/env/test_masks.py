"""Each mask rule against a straightforward per-action reference, on 500 random small states;
the incremental rules 1-5 against a recomputation; the similarity rule against brute-force S_com."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.env.actions import CHANNEL_FOOTPRINTS, DUPLICATE_CHANNELS, N_CHANNELS, ActionSpace
from assemblycomplete.env.masks import (
    GeometricMasks,
    allowed_region,
    boundary_mask,
    box_sums,
    collision_mask,
    geometric_mask,
    hooking_mask,
    in_grid_mask,
    inventory_mask,
    similarity_mask,
)
from assemblycomplete.env.oracle import GEOMETRIC_RULES, oracle_rule_masks, oracle_s_com_after
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.bricks import CATALOGUE
from assemblycomplete.geometry.similarity import IncrementalSimilarity, brick_cells, s_com

N_STATES = 500
CHUNKS = 10


def random_state(seed: int):
    """A random small state: grid 4-8 per axis, random bricks (floating allowed: the rules
    only read the occupancy), a target made of random boxes, tol 0-2, an inventory with zeros."""
    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(4, 9, size=3))
    asm = Assembly(shape)
    for _ in range(int(rng.integers(0, 3 * max(shape)))):
        bt = CATALOGUE[int(rng.integers(len(CATALOGUE)))]
        ori = int(rng.integers(2))
        fx, fy = bt.footprint(ori)
        if fx > shape[0] or fy > shape[1]:
            continue
        b = Brick(bt.name, int(rng.integers(0, shape[0] - fx + 1)), int(rng.integers(0, shape[1] - fy + 1)),
                  int(rng.integers(0, shape[2])), ori)
        if asm.can_add(b):
            asm.add(b)
    target = np.zeros(shape, dtype=bool)
    for _ in range(int(rng.integers(1, 4))):
        lo = [int(rng.integers(0, s)) for s in shape]
        hi = [int(rng.integers(a + 1, s + 1)) for a, s in zip(lo, shape)]
        target[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = True
    tol = int(rng.integers(0, 3))
    inventory = [int(v) for v in rng.integers(0, 3, size=8)]
    return asm, target, tol, inventory


@pytest.mark.parametrize("chunk", range(CHUNKS))
def test_every_rule_equals_the_per_action_reference(chunk):
    per = N_STATES // CHUNKS
    for seed in range(chunk * per, (chunk + 1) * per):
        asm, target, tol, inventory = random_state(seed)
        occ = asm.occupancy
        allowed = allowed_region(target, tol)
        ref = oracle_rule_masks(occ, allowed, inventory)
        shape = occ.shape
        got = {
            "in_grid": in_grid_mask(shape),
            "boundary": boundary_mask(allowed),
            "collision": collision_mask(occ),
            "inventory": inventory_mask(inventory, shape) & in_grid_mask(shape),
            "hooking": hooking_mask(occ),
        }
        # the vectorized boundary, collision and hooking rules include rule 1 (in grid)
        for rule in ("boundary", "collision", "hooking"):
            ref[rule] = ref[rule] & ref["in_grid"]
        for rule, mask in got.items():
            assert np.array_equal(mask, ref[rule]), f"state {seed}: rule {rule} differs"
        composed = ref["in_grid"] & ref["boundary"] & ref["collision"] & ref["inventory"] & ref["hooking"]
        assert np.array_equal(geometric_mask(occ, allowed, inventory), composed), f"state {seed}"


@pytest.mark.parametrize("chunk", range(CHUNKS))
def test_similarity_rule_equals_brute_force_s_com(chunk):
    """For every candidate passing rules 1-5: the exact incremental S_com equals recomputation,
    and so does the similarity verdict (candidates within 1e-9 of the threshold are ties)."""
    per = N_STATES // CHUNKS
    checked = 0
    for seed in range(chunk * per, (chunk + 1) * per):
        asm, target, tol, inventory = random_state(seed)
        occ = asm.occupancy
        geo = geometric_mask(occ, allowed_region(target, tol), inventory)
        c, x, y, z = np.nonzero(geo)
        if len(c) == 0:
            continue
        space = ActionSpace(occ.shape)
        actions = np.ravel_multi_index((c, x, y, z), space.mask_shape)
        sim = IncrementalSimilarity(target, current=occ)
        groups = []
        for ch in np.unique(c):
            sel = c == ch
            fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[ch])
            groups.append(brick_cells((fx, fy), np.stack([x[sel], y[sel], z[sel]], axis=1)))
        fast = sim.score_candidates(groups)
        brute = oracle_s_com_after(occ, target, actions, space.mask_shape)
        np.testing.assert_allclose(fast, brute, rtol=0, atol=1e-9, err_msg=f"state {seed}")
        current = s_com(occ, target) if occ.any() else 0.0
        assert abs(sim.s_com() - current) < 1e-12
        for eps in (0.0, 0.01):
            clear = np.abs(brute - (current + eps)) > 1e-9
            assert np.array_equal(similarity_mask(fast, sim.s_com(), eps)[clear], (brute > current + eps)[clear])
        checked += len(actions)
    assert checked > 0


def _placements(asm, geo: GeometricMasks, inv: np.ndarray, rng, steps: int):
    """Place up to ``steps`` random valid bricks, keeping ``asm``, ``inv`` and the masks in step;
    yields after each placement."""
    for _ in range(steps):
        valid = np.argwhere(geo.valid)
        if len(valid) == 0:
            return
        ch, x, y, z = (int(v) for v in valid[rng.integers(len(valid))])
        asm.add(Brick(CATALOGUE[ch // 2].name, x, y, z, ch % 2))
        inv[ch // 2] -= 1
        geo.place(ch, x, y, z, int(inv[ch // 2]))
        yield


@pytest.mark.parametrize("seed", range(40))
def test_incremental_rules_match_a_recomputation_after_every_placement(seed):
    asm, target, tol, inventory = random_state(1000 + seed)
    allowed = allowed_region(target, tol)
    inv = np.array(inventory)
    geo = GeometricMasks(asm.occupancy, allowed, inv)
    for _ in _placements(asm, geo, inv, np.random.default_rng(seed), 12):
        assert np.array_equal(geo.valid, geometric_mask(asm.occupancy, allowed, inv)), f"seed {seed}"



@pytest.mark.parametrize("seed", range(4))
def test_the_broken_mask_rule_is_the_first_the_per_action_oracle_finds(seed):
    """``GeometricMasks.broken`` (what ``env.broken_rule`` reports for rules 1-5), read from the
    kept masks after some placements, names the first rule the per-action oracle rules out."""
    asm, target, tol, inventory = random_state(2000 + seed)
    allowed = allowed_region(target, tol)
    inv = np.array(inventory)
    geo = GeometricMasks(asm.occupancy, allowed, inv)
    for _ in _placements(asm, geo, inv, np.random.default_rng(seed), 3):
        pass
    ref = oracle_rule_masks(asm.occupancy, allowed, inv)
    for at in np.ndindex(geo.valid.shape):
        first = next((r for r in GEOMETRIC_RULES if not ref[r][at]), None)
        assert geo.broken(*at) == first, f"state {seed}, placement {at}"


def test_box_sums_and_out_of_grid_corners():
    a = np.zeros((5, 4, 2), dtype=bool)
    a[1, 1, 0] = a[4, 3, 1] = True
    s = box_sums(a, 2, 2)
    assert s[0, 0, 0] == 1 and s[1, 1, 0] == 1 and s[2, 2, 0] == 0 and s[3, 2, 1] == 1
    assert (s[4:, :, :] == 0).all() and (s[:, 3:, :] == 0).all()  # footprint leaves the grid
    assert not in_grid_mask((5, 4, 2))[2 * 7, 0, 0, 0]  # a 2x6 does not fit a 5x4 grid
    # the ori = 1 copy of a square brick is never valid
    for c in np.flatnonzero(DUPLICATE_CHANNELS):
        assert not in_grid_mask((8, 8, 8))[c].any()
    assert N_CHANNELS == 16


def test_allowed_region_is_a_chebyshev_dilation():
    t = np.zeros((7, 7, 7), dtype=bool)
    t[3, 3, 3] = True
    assert allowed_region(t, 0).sum() == 1
    assert allowed_region(t, 1).sum() == 27
    assert allowed_region(t, 2).sum() == 125
    with pytest.raises(ValueError, match="tolerance"):
        allowed_region(t, -1)
