"""Taking bricks off a structure: which may go, and the fewest that make the rest stand.

Two questions on the one-shot analysis (:func:`.solve.analyze`, one verdict rule):

* :func:`removable`: per brick, whether taking it off leaves the rest standing. A brick that a
  fixed part rests on (its weight goes on the brick's cells, :mod:`..fixed`) and a load block
  (``load2x2``, not a brick anyone places) never go: they are *kept* (:func:`kept_bricks`).
  This is the environment's removal mask and its plain reference.
* :func:`fewest_removals`: for a structure that does not stand, the smallest set of bricks
  whose removal leaves the rest standing. The sets searched are made of the collapsing bricks
  and the bricks that hang on them (every brick that has no path of vertical contacts to the
  ground once the collapsing ones are gone: a cantilever's collapse is at its root, its cure
  at its tip). Sizes 1, 2, ... are tried in turn, and within a size the sets in the order of
  the bricks built last first (the bricks a builder would take off first); the first set whose
  removal leaves a standing structure is the answer. With more than ``max_candidates``
  candidates only the first that many are searched (the collapsing bricks, then those hanging
  on them, built last first), and the answer is marked not minimal. At most ``max_checks``
  analyses are spent on the search; beyond that the answer is the greedy one -- take off the
  collapsing brick built last, analyse again, repeat -- also marked not minimal. None when no set of removable bricks makes it stand (a fixed part rests on a
  collapsing brick).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..assembly import Assembly
from .solve import analyze
from .verdicts import VerdictRule

__all__ = ["Removal", "fewest_removals", "hanging_on", "kept_bricks", "removable", "without"]


@dataclass(frozen=True)
class Removal:
    """The answer of :func:`fewest_removals`."""

    removed: tuple[int, ...]
    """Build-order indices of the bricks to take off, ascending."""
    minimal: bool
    """True when the exhaustive search found it (no smaller set of candidates does it)."""
    checks: int
    """Stability analyses the search ran."""


def without(assembly: Assembly, indices: Iterable[int]) -> Assembly:
    """A copy of ``assembly`` with bricks ``indices`` taken off (the rest keep their order)."""
    out = assembly.copy()
    for i in sorted(set(int(i) for i in indices), reverse=True):
        out.remove(i)
    return out


def kept_bricks(assembly: Assembly) -> np.ndarray:
    """Bool per brick: never taken off (a fixed part rests on it, or it is a load block)."""
    keep = np.array([b.brick_type.is_load for b in assembly], dtype=bool)
    for part in assembly.fixed:
        for x, y, z in part.rests_on:
            if z >= 0 and assembly.index[x, y, z] >= 0:
                keep[assembly.index[x, y, z]] = True
    return keep


def removable(assembly: Assembly, rule: str | VerdictRule = "stablelego") -> np.ndarray:
    """Bool per brick: taking it off leaves the rest standing under ``rule`` (never a kept brick,
    :func:`kept_bricks`). One analysis per brick that is not kept."""
    keep = kept_bricks(assembly)
    out = np.zeros(len(assembly), dtype=bool)
    for i in range(len(assembly)):
        if not keep[i]:
            out[i] = bool(analyze(without(assembly, [i]), rule=rule).stable)
    return out


def _contacts(assembly: Assembly) -> list[set[int]]:
    """Per brick, the bricks directly below or above one of its cells."""
    idx = assembly.index
    near: list[set[int]] = [set() for _ in range(len(assembly))]
    for i, b in enumerate(assembly):
        xs, ys, z = b.slices
        for dz in (-1, 1):
            if 0 <= z + dz < idx.shape[2]:
                for j in np.unique(idx[xs, ys, z + dz]):
                    if j >= 0:
                        near[i].add(int(j))
    return near


def hanging_on(assembly: Assembly, gone: Iterable[int]) -> list[int]:
    """The bricks (ascending) that keep no path of vertical contacts to the ground once bricks
    ``gone`` are taken off (``gone`` itself not listed)."""
    gone = set(int(i) for i in gone)
    near = _contacts(assembly)
    held = [i for i, b in enumerate(assembly) if b.z == 0 and i not in gone]
    seen = set(held)
    while held:
        i = held.pop()
        for j in near[i]:
            if j not in seen and j not in gone:
                seen.add(j)
                held.append(j)
    return [i for i in range(len(assembly)) if i not in seen and i not in gone]


def _greedy(assembly: Assembly, rule, keep: np.ndarray, checks: int) -> Removal | None:
    gone: set[int] = set()
    while True:
        left = [i for i in range(len(assembly)) if i not in gone]
        res = analyze(without(assembly, gone), rule=rule)
        checks += 1
        if res.stable:
            return Removal(tuple(sorted(gone)), False, checks)
        collapsing = [left[c] for c in res.collapsing if not keep[left[c]]]
        if not collapsing:
            return None  # (only kept bricks collapse)
        gone.add(max(collapsing))  # one at a time, the one built last


def fewest_removals(assembly: Assembly, rule: str | VerdictRule = "stablelego", *,
                    collapsing: Sequence[int] | None = None, max_candidates: int = 16,
                    max_checks: int = 200) -> Removal | None:
    """The fewest bricks to take off ``assembly`` so that the rest stands (see the module
    docstring); ``Removal(())`` when it stands already. ``collapsing``: the bricks the analysis
    of ``assembly`` gives as collapsing, when known (else analysed here)."""
    checks = 0
    if collapsing is None:
        res = analyze(assembly, rule=rule)
        checks += 1
        if res.stable:
            return Removal((), True, checks)
        collapsing = list(res.collapsing)
    if not collapsing:
        return Removal((), True, checks)
    keep = kept_bricks(assembly)
    first = sorted(set(int(i) for i in collapsing), reverse=True)  # (the bricks built last first)
    hanging = sorted(set(hanging_on(assembly, collapsing)) - set(first), reverse=True)
    pool = [i for i in first + hanging if not keep[i]]
    exhaustive = len(pool) <= max_candidates
    pool = pool[:max_candidates]  # (the collapsing bricks, then those hanging on them built last)
    for k in range(1, len(pool) + 1):
        for subset in combinations(pool, k):
            if checks >= max_checks:
                return _greedy(assembly, rule, keep, checks)
            checks += 1
            if analyze(without(assembly, subset), rule=rule).stable:
                return Removal(tuple(sorted(subset)), exhaustive, checks)
    return _greedy(assembly, rule, keep, checks)  # (no set of the candidates does it: the greedy, or None)
