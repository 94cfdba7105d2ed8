"""The environment's removal actions: take a brick of the input off (``EnvConfig.removal``).

Off by default, so the action space stays the paper's ``Discrete(16 * X * Y * Z)`` (the
committed PPO checkpoint and every table keep it). With ``removal: true`` the space grows by
one channel, ``Discrete(17 * X * Y * Z)``: action ``16 * X * Y * Z + ravel(x, y, z)`` (channel
:data:`REMOVAL_CHANNEL` of a ``(17, X, Y, Z)`` map) takes off the brick whose minimum corner is
``(x, y, z)``.

**The removal mask** (:func:`removal_mask`): a removal is valid when the brick is one of the
input's (bricks placed in the episode are never taken off, so an episode cannot loop), is not
*kept* (a brick a fixed foreign part rests on, or a load block:
:func:`assemblycomplete.geometry.stability.removal.kept_bricks`; a fixed part itself is not a
brick and has no removal action), and taking it off leaves the rest standing under the verdict
rule (one one-shot analysis per input brick:
:func:`assemblycomplete.geometry.stability.removal.removable`, whatever the stability mode;
cached until the structure changes). It equals that per-brick reference check exactly.

**The transition** (:func:`take_off`): the brick leaves the structure and goes back to the
inventory (it may be placed again, e.g. where it was once something holds it); the masks, the
similarity and the stability model are rebuilt from the new structure; the reward is the
env's reward of the change (potential: ``Phi(after) - Phi(before)``, usually negative; the
paper's: of the state after), and ``S_com`` is that of the structure without the brick. Removals
do not keep an episode going: it ends when no brick can be placed (or the target is covered),
as without them, and ``max_steps`` counts placements only. ``info["removed"]`` is the brick
taken off (None for a placement); ``info["removals"]`` the removals so far.
"""

from __future__ import annotations

import time

import numpy as np
from assemblycomplete.geometry import Brick
from assemblycomplete.geometry.bricks import CATALOGUE
from assemblycomplete.geometry.stability.removal import kept_bricks, removable

from .actions import N_CHANNELS
from .masks import GeometricMasks

__all__ = ["REMOVAL_CHANNEL", "removal_action", "removal_actions", "removal_mask", "removal_rewards", "take_off",
           "why_not_removable"]

REMOVAL_CHANNEL = N_CHANNELS
"""The removal actions' channel in a ``(17, X, Y, Z)`` map of the action space."""


def removal_action(env, brick: Brick) -> int:
    """The action that takes ``brick`` off (its minimum corner's cell in channel 16)."""
    return env.layout.n + int(np.ravel_multi_index((brick.x, brick.y, brick.z), env.config.grid_size))


def removal_actions(env) -> np.ndarray:
    """The removal action of every input brick still in the structure (build order)."""
    return np.array([removal_action(env, env.assembly[i]) for i in range(env.n_given)], dtype=np.int64)


def removal_mask(env) -> np.ndarray:
    """Bool per input brick (the first ``env.n_given`` of the structure): its removal is valid
    (the module docstring). Cached until the structure changes."""
    if env._removable is None:
        ok = removable(env.assembly, env.config.stability_rule, only=range(env.n_given))
        env._removable = ok[: env.n_given]
    return env._removable


def removal_rewards(env, bricks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(S_com after, overlap after)`` of taking off each input brick ``bricks`` (indices)."""
    s, inter = np.zeros(len(bricks)), np.zeros(len(bricks), dtype=np.int64)
    for k, i in enumerate(bricks):
        sim = env._sim.copy()
        sim.remove(env.assembly[int(i)].cells())
        s[k], inter[k] = sim.s_com(), sim.intersection
    return s, inter


def _brick_of(env, action: int) -> int | None:
    """The input brick ``action`` (a removal action) takes off, or None."""
    cell = np.unravel_index(action - env.layout.n, env.config.grid_size)
    i = int(env.assembly.index[cell])
    if i < 0 or i >= env.n_given:
        return None
    b = env.assembly[i]
    return i if (b.x, b.y, b.z) == tuple(int(v) for v in cell) else None


def why_not_removable(env, action: int) -> str | None:
    """Why removal ``action`` is masked (None: it is valid)."""
    x, y, z = (int(v) for v in np.unravel_index(action - env.layout.n, env.config.grid_size))
    i = _brick_of(env, action)
    if i is None:
        return f"no brick of the input has its corner at ({x}, {y}, {z})"
    if kept_bricks(env.assembly)[i]:
        return f"brick {i} ({env.assembly[i].type} at ({x}, {y}, {z})) must stay (a fixed part rests on it, or a load block)"
    if not removal_mask(env)[i]:
        return f"without brick {i} ({env.assembly[i].type} at ({x}, {y}, {z})) the rest would not stand"
    return None


def take_off(env, action: int) -> tuple[float, dict[str, float], Brick]:
    """Carry out the valid removal ``action``: ``(reward, seconds per stage, the brick)``."""
    t0 = time.perf_counter()
    i = _brick_of(env, action)
    brick = env.assembly[i]
    s_before, inter_before = env._s_com, env._inter
    env.assembly.remove(i)
    env.n_given -= 1
    env.removed.append(brick)
    env.inventory[CATALOGUE.index(brick.brick_type)] += 1  # (never a load block: it is kept)
    occ = env.assembly.occupancy
    env._geo = GeometricMasks(occ, env.allowed, env.inventory)
    t1 = time.perf_counter()
    env._sim.remove(brick.cells())
    env._s_com, env._inter = env._sim.s_com(), int(env._sim.intersection)
    t2 = time.perf_counter()
    env.stability_protocol.restart_from(env.assembly)
    env._removable = None
    env._cand = None
    env._mask = None
    reward = env.reward_fn(s_before, inter_before, env._s_com, env._inter, env.target_count)
    seconds = {"masks": t1 - t0, "similarity": t2 - t1, "stability": time.perf_counter() - t2}
    return float(reward), seconds, brick

