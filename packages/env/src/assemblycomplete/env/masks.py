"""The action masks, each a named *mask rule*, vectorized over the whole action space.

Every mask rule returns a boolean array ``(16, X, Y, Z)`` over the channels ``2 * brick + ori``
and the minimum corners ``(x, y, z)`` (C-order flattening = the action index, see
:mod:`.actions`). True means "allowed by this rule". The rules, composed in this order:

1. :func:`in_grid_mask` — the footprint lies inside the grid (and the action is not the
   ``ori = 1`` copy of a square brick);
2. :func:`boundary_mask` — every footprint cell lies in the *allowed region*, the target
   dilated by ``tol`` cells (:func:`allowed_region`);
3. :func:`collision_mask` — no footprint cell is filled;
4. :func:`inventory_mask` — at least one brick of the type is left;
5. :func:`hooking_mask` — ``z = 0``, or some footprint cell has a filled cell directly
   below or directly above it;
6. :func:`similarity_mask` — ``S_com(V ∪ brick, target) > S_com(V, target) + epsilon``,
   exact for every candidate that survives 1-5 (:class:`~assemblycomplete.geometry.similarity.IncrementalSimilarity`);
7. stability (optional, :mod:`.stability_protocol`; the *stability mode* says when it is
   asked) — the structure after the placement stands under the *verdict rule*
   (:mod:`assemblycomplete.geometry.stability.verdicts`).

Rules 1-5 are box sums over the occupancy: a summed-area table per layer gives, for every
corner at once, how many filled (or disallowed) cells a footprint covers; no loop runs over
actions. :class:`GeometricMasks` keeps rules 1-5 up to date after each placement by
rewriting only the corners whose footprint can touch the new brick (the brick's layer and
the layers above and below it), and names the first of them a placement breaks
(:meth:`GeometricMasks.broken`).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .actions import CHANNEL_FOOTPRINTS, DUPLICATE_CHANNELS, N_CHANNELS, N_ORI

MASK_RULES: tuple[str, ...] = ("in_grid", "boundary", "collision", "inventory", "hooking", "similarity", "stability")
"""The mask rules in the order they are composed (and reported when a masked action is taken)."""


# ------------------------------------------------------------------------------ helpers
def box_sums(a: np.ndarray, fx: int, fy: int) -> np.ndarray:
    """``out[x, y, z] = a[x:x+fx, y:y+fy, z].sum()`` for every corner whose footprint
    ``fx x fy`` lies inside the grid; 0 where it does not (use :func:`in_grid_mask` for those)."""
    X, Y, Z = a.shape
    out = np.zeros((X, Y, Z), dtype=np.int32)
    nx, ny = X - fx + 1, Y - fy + 1
    if nx <= 0 or ny <= 0:
        return out
    s = np.zeros((X + 1, Y + 1, Z), dtype=np.int32)
    np.cumsum(a, axis=0, dtype=np.int32, out=s[1:, 1:])
    np.cumsum(s[1:, 1:], axis=1, out=s[1:, 1:])
    out[:nx, :ny] = s[fx : fx + nx, fy : fy + ny] - s[:nx, fy : fy + ny] - s[fx : fx + nx, :ny] + s[:nx, :ny]
    return out


def allowed_region(target: np.ndarray, tol: int) -> np.ndarray:
    """The target dilated by ``tol`` cells in every direction (a ``(2 tol + 1)^3`` cube:
    Chebyshev distance ``<= tol``), clipped to the grid."""
    target = np.asarray(target, dtype=bool)
    tol = int(tol)
    if tol < 0:
        raise ValueError(f"the boundary tolerance must be >= 0, got {tol}")
    if tol == 0 or not target.any():
        return target.copy()
    return ndimage.binary_dilation(target, structure=np.ones((3, 3, 3), bool), iterations=tol)


def _per_channel(shape, fn) -> np.ndarray:
    out = np.zeros((N_CHANNELS, *shape), dtype=bool)
    cache: dict[tuple[int, int], np.ndarray] = {}
    for c in range(N_CHANNELS):
        if DUPLICATE_CHANNELS[c]:
            continue
        fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[c])
        if (fx, fy) not in cache:
            cache[(fx, fy)] = fn(fx, fy)
        out[c] = cache[(fx, fy)]
    return out


# ------------------------------------------------------------------------------ the rules
def in_grid_mask(shape) -> np.ndarray:
    """Rule 1: the footprint lies inside the ``shape`` grid; False for duplicate channels."""
    X, Y, Z = (int(s) for s in shape)

    def fn(fx: int, fy: int) -> np.ndarray:
        m = np.zeros((X, Y, Z), dtype=bool)
        m[: max(0, X - fx + 1), : max(0, Y - fy + 1), :] = True
        return m

    return _per_channel((X, Y, Z), fn)


def boundary_mask(allowed: np.ndarray) -> np.ndarray:
    """Rule 2: every footprint cell lies in ``allowed`` (the target dilated by ``tol``)."""
    allowed = np.asarray(allowed, dtype=bool)
    outside = ~allowed
    grid = in_grid_mask(allowed.shape)
    return grid & _per_channel(allowed.shape, lambda fx, fy: box_sums(outside, fx, fy) == 0)


def collision_mask(occupancy: np.ndarray) -> np.ndarray:
    """Rule 3: no footprint cell is filled."""
    occ = np.asarray(occupancy, dtype=bool)
    return in_grid_mask(occ.shape) & _per_channel(occ.shape, lambda fx, fy: box_sums(occ, fx, fy) == 0)


def inventory_mask(inventory, shape) -> np.ndarray:
    """Rule 4: at least one brick of the channel's type is left (``inventory``: 8 counts)."""
    inv = np.asarray(inventory)
    if inv.shape != (N_CHANNELS // N_ORI,):
        raise ValueError(f"inventory must hold {N_CHANNELS // N_ORI} counts, got shape {inv.shape}")
    per_channel = np.repeat(inv > 0, N_ORI)
    return np.broadcast_to(per_channel[:, None, None, None], (N_CHANNELS, *shape)).copy()


def _hooked_layers(covered: np.ndarray) -> np.ndarray:
    """From ``covered[x, y, z]`` (filled cells under a footprint at layer z): True where the
    layer below or above has any, or z = 0."""
    hook = np.zeros(covered.shape, dtype=bool)
    hook[:, :, 0] = True
    hook[:, :, 1:] |= covered[:, :, :-1] > 0
    hook[:, :, :-1] |= covered[:, :, 1:] > 0
    return hook


def hooking_mask(occupancy: np.ndarray) -> np.ndarray:
    """Rule 5: ``z = 0``, or a footprint cell has a filled cell directly below or above."""
    occ = np.asarray(occupancy, dtype=bool)
    return in_grid_mask(occ.shape) & _per_channel(occ.shape, lambda fx, fy: _hooked_layers(box_sums(occ, fx, fy)))


def geometric_mask(occupancy: np.ndarray, allowed: np.ndarray, inventory) -> np.ndarray:
    """Rules 1-5 composed, from scratch."""
    occ = np.asarray(occupancy, dtype=bool)
    return boundary_mask(allowed) & collision_mask(occ) & inventory_mask(inventory, occ.shape) & hooking_mask(occ)


def similarity_mask(new_s_com: np.ndarray, current_s_com: float, epsilon: float = 0.0) -> np.ndarray:
    """Rule 6 for a batch of candidates: ``S_com(V ∪ brick) > S_com(V) + epsilon``."""
    return np.asarray(new_s_com, dtype=np.float64) > float(current_s_com) + float(epsilon)


# ------------------------------------------------------------------------------ incremental rules 1-5
class GeometricMasks:
    """Rules 1-5 kept up to date while bricks are placed.

    ``valid`` is the composed mask ``(16, X, Y, Z)``; :meth:`place` updates it after one
    placement by rewriting only the corners whose footprint overlaps the new brick, in the
    brick's layer (now colliding) and the layers right above and below (now hooked), and
    clears a brick type's channels when its inventory runs out.
    """

    def __init__(self, occupancy: np.ndarray, allowed: np.ndarray, inventory) -> None:
        occ = np.asarray(occupancy, dtype=bool)
        self.shape = occ.shape
        self.static = boundary_mask(allowed)
        """Rules 1 and 2, which placements never change."""
        self.free = collision_mask(occ)
        """Rule 3."""
        self.inventory = np.asarray(inventory, dtype=np.int64).copy()
        self.valid = self.static & self.free & inventory_mask(self.inventory, self.shape) & hooking_mask(occ)
        self._in_grid: np.ndarray | None = None
        """Rule 1, made when :meth:`broken` first needs it."""

    def broken(self, channel: int, x: int, y: int, z: int) -> str | None:
        """The first of rules 1-5 that the placement ``(channel, x, y, z)`` breaks in the current
        state, by name (:data:`MASK_RULES`), or None if it passes them; read from the masks kept
        (``valid`` is rules 1-5 composed, so a placement that passes 1-4 but is not valid is
        not hooked)."""
        at = (channel, x, y, z)
        if self._in_grid is None:
            self._in_grid = in_grid_mask(self.shape)
        if not self._in_grid[at]:
            return "in_grid"
        if not self.static[at]:
            return "boundary"
        if not self.free[at]:
            return "collision"
        if self.inventory[channel // N_ORI] <= 0:
            return "inventory"
        if not self.valid[at]:
            return "hooking"
        return None

    def place(self, channel: int, x: int, y: int, z: int, inventory_left: int) -> None:
        """Account for a brick of ``channel`` placed at ``(x, y, z)`` (its type now has
        ``inventory_left`` bricks left)."""
        X, Y, Z = self.shape
        sx, sy = (int(v) for v in CHANNEL_FOOTPRINTS[channel])
        brick = channel // N_ORI
        self.inventory[brick] = inventory_left
        for c in range(N_CHANNELS):
            if DUPLICATE_CHANNELS[c]:
                continue
            fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[c])
            wx = slice(max(0, x - fx + 1), min(X, x + sx))
            wy = slice(max(0, y - fy + 1), min(Y, y + sy))
            # every corner in the window overlaps the new brick in its layer: collides
            self.free[c, wx, wy, z] = False
            self.valid[c, wx, wy, z] = False
            if self.inventory[c // N_ORI] <= 0:
                continue
            # one layer below and above: now hooked, still subject to rules 1-3
            for zz in (z - 1, z + 1):
                if 0 <= zz < Z:
                    self.valid[c, wx, wy, zz] = self.static[c, wx, wy, zz] & self.free[c, wx, wy, zz]
        if inventory_left <= 0:
            self.valid[N_ORI * brick : N_ORI * brick + N_ORI] = False


def candidate_cells(c: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> list[np.ndarray]:
    """The cells of candidate placements ``(channel, x, y, z)`` sorted by channel (as
    ``np.nonzero`` of the ``(16, X, Y, Z)`` mask gives them), one array per channel present
    (:func:`~assemblycomplete.geometry.similarity.brick_cells` of that channel's footprint):
    the groups :meth:`IncrementalSimilarity.score_candidates` scores."""
    from assemblycomplete.geometry.similarity import brick_cells

    c = np.asarray(c)
    starts = np.flatnonzero(np.diff(np.concatenate([[-1], c])))
    bounds = list(starts) + [len(c)]
    groups = []
    for s, e in zip(bounds[:-1], bounds[1:]):
        fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[c[s]])
        groups.append(brick_cells((fx, fy), np.stack([x[s:e], y[s:e], z[s:e]], axis=1)))
    return groups
