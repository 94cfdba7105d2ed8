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

REFERENCE_RULES = ("in_grid", "boundary", "collision", "inventory", "hooking")


def reference_rule_masks(occupancy: np.ndarray, allowed: np.ndarray, inventory) -> dict[str, np.ndarray]:
    """Each of rules 1-5 as its own ``(16, X, Y, Z)`` mask, action by action."""
    occ = np.asarray(occupancy, dtype=bool)
    allowed = np.asarray(allowed, dtype=bool)
    X, Y, Z = occ.shape
    inv = list(inventory)
    out = {r: np.zeros((N_CHANNELS, X, Y, Z), dtype=bool) for r in REFERENCE_RULES}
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


def reference_geometric_mask(occupancy: np.ndarray, allowed: np.ndarray, inventory) -> np.ndarray:
    """Rules 1-5 composed, action by action."""
    rules = reference_rule_masks(occupancy, allowed, inventory)
    m = np.ones_like(rules["in_grid"])
    for r in REFERENCE_RULES:
        m &= rules[r]
    return m


def reference_s_com_after(occupancy: np.ndarray, target: np.ndarray, actions, shape_mask,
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
