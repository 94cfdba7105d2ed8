"""Straightforward per-action implementations of the mask rules, for tests and benchmarks.

One Python loop over every action ``(brick, ori, x, y, z)`` of the space, each rule checked
on the action's own footprint as the paper's code does, and the similarity rule by
recomputing ``S_com`` from scratch for every candidate. Slow by design: they are what the
vectorized rules of :mod:`.masks` are checked against.
"""

from __future__ import annotations

import numpy as np
from assemblycomplete.geometry.similarity import s_com

from .actions import CHANNEL_FOOTPRINTS, DUPLICATE_CHANNELS, N_CHANNELS, N_ORI

GEOMETRIC_RULES = ("in_grid", "boundary", "collision", "inventory", "hooking")


def oracle_rule_masks(occupancy: np.ndarray, allowed: np.ndarray, inventory) -> dict[str, np.ndarray]:
    """Each of rules 1-5 as its own ``(16, X, Y, Z)`` mask, action by action."""
    occ = np.asarray(occupancy, dtype=bool)
    allowed = np.asarray(allowed, dtype=bool)
    X, Y, Z = occ.shape
    inv = list(inventory)
    out = {r: np.zeros((N_CHANNELS, X, Y, Z), dtype=bool) for r in GEOMETRIC_RULES}
    for c in range(N_CHANNELS):
        fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[c])
        for x in range(X):
            for y in range(Y):
                for z in range(Z):
                    inside = not DUPLICATE_CHANNELS[c] and x + fx <= X and y + fy <= Y
                    out["in_grid"][c, x, y, z] = inside
                    out["inventory"][c, x, y, z] = inside and inv[c // N_ORI] > 0
                    if not inside:
                        continue
                    foot = (slice(x, x + fx), slice(y, y + fy))
                    out["boundary"][c, x, y, z] = bool(allowed[foot[0], foot[1], z].all())
                    out["collision"][c, x, y, z] = not occ[foot[0], foot[1], z].any()
                    below = z > 0 and bool(occ[foot[0], foot[1], z - 1].any())
                    above = z + 1 < Z and bool(occ[foot[0], foot[1], z + 1].any())
                    out["hooking"][c, x, y, z] = z == 0 or below or above
    return out


def oracle_geometric_mask(occupancy: np.ndarray, allowed: np.ndarray, inventory) -> np.ndarray:
    """Rules 1-5 composed, action by action."""
    rules = oracle_rule_masks(occupancy, allowed, inventory)
    m = np.ones_like(rules["in_grid"])
    for r in GEOMETRIC_RULES:
        m &= rules[r]
    return m


def oracle_s_com_after(occupancy: np.ndarray, target: np.ndarray, actions, shape_mask,
                          alpha: float = 0.5, beta: float = 0.5) -> np.ndarray:
    """``S_com(V ∪ brick, target)`` recomputed from scratch for each flat action index."""
    occ = np.asarray(occupancy, dtype=bool)
    out = np.empty(len(actions))
    for i, a in enumerate(actions):
        c, x, y, z = np.unravel_index(int(a), shape_mask)
        fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[c])
        v = occ.copy()
        v[x : x + fx, y : y + fy, z] = True
        out[i] = s_com(v, target, alpha, beta)
    return out


def oracle_greedy_episode(task, config, *, max_steps: int | None = None) -> list[int]:
    """The greedy agent's actions on ``task`` with every rule evaluated the plain way: the
    per-action loop for rules 1-5, ``S_com`` recomputed from scratch for every candidate, the
    reward from those values, the largest reward taken (lowest index on ties); stability off.
    What :class:`~.environment.AssemblyCompleteEnv` with the greedy agent must reproduce."""
    from .actions import ActionSpace
    from .config import inventory_counts
    from .masks import allowed_region
    from .reward import Reward

    if config.stability != "off":
        raise ValueError("the oracle episode has no stability mode (use stability='off')")
    occ = task.initial.occupancy.copy()
    target = task.target
    t_count = int(target.sum())
    allowed = allowed_region(target, config.tol)
    inv = inventory_counts(config.inventory)
    space = ActionSpace(occ.shape)
    reward = Reward(config.reward, config.c, config.d)
    limit = config.max_steps if max_steps is None else max_steps
    actions: list[int] = []
    while len(actions) < limit:
        geo = oracle_geometric_mask(occ, allowed, inv)
        cand = np.flatnonzero(geo.ravel())
        if len(cand) == 0:
            break
        s_now = s_com(occ, target, config.alpha, config.beta) if occ.any() else 0.0
        s_new = oracle_s_com_after(occ, target, cand, space.mask_shape, config.alpha, config.beta)
        inter_new = np.empty(len(cand))
        for i, a in enumerate(cand):
            c, x, y, z = np.unravel_index(int(a), space.mask_shape)
            fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[c])
            v = occ.copy()
            v[x : x + fx, y : y + fy, z] = True
            inter_new[i] = np.count_nonzero(v & target)
        keep = s_new > s_now + config.epsilon if config.similarity_mask else np.ones(len(cand), bool)
        if not keep.any():
            break
        cand, s_new, inter_new = cand[keep], s_new[keep], inter_new[keep]
        r = reward.batch(s_now, int(np.count_nonzero(occ & target)), s_new, inter_new, t_count)
        a = int(cand[np.flatnonzero(r == r.max()).min()])
        c, x, y, z = np.unravel_index(a, space.mask_shape)
        fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[c])
        occ[x : x + fx, y : y + fy, z] = True
        inv[c // N_ORI] -= 1
        actions.append(a)
        if config.stop_when_covered and np.count_nonzero(occ & target) == t_count:
            break
    return actions
