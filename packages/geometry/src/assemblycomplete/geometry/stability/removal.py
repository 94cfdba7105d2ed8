"""Taking bricks off a structure: which may go, and the fewest that make the rest stand.

Two questions on the one-shot analysis (:func:`.solve.analyze`, one verdict rule):

* :func:`removable`: per brick, whether taking it off leaves the rest standing. A brick that a
  fixed part rests on (its weight goes on the brick's cells, :mod:`..fixed`) and a load block
  (``load2x2``, not a brick anyone places) never go: they are *kept* (:func:`kept_bricks`).
  This is the environment's removal mask and its plain reference.
* :func:`fewest_removals`: for a structure that does not stand, the smallest set of bricks
  whose removal leaves the rest standing, **never more bricks than collapse** (``max_removed``,
  by default the number of collapsing bricks: a repair that strips a model of what hangs on a
  few collapsing bricks is no repair). The sets searched are made of the collapsing bricks and
  the bricks that hang on them (every brick that has no path of vertical contacts to the ground
  once the collapsing ones are gone: a cantilever's collapse is at its root, its cure at its
  tip). Sizes 1, 2, ... up to the bound are tried in turn, and within a size the sets in the
  order of the bricks built last first (the bricks a builder would take off first); the first
  set whose removal leaves a standing structure is the answer. With more than
  ``max_candidates`` candidates only the first that many are searched (the collapsing bricks,
  then those hanging on them, built last first), and the answer is marked not minimal. At most
  ``max_checks`` analyses are spent on the sets (and none once ``deadline`` has passed); then
  the greedy answer -- take off the collapsing brick built last, analyse again, repeat, at most
  ``max_removed`` times -- also marked not minimal. When neither finds a set within the bound,
  the answer says why (:attr:`Removal.reason`) and removes nothing.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from itertools import combinations

import numpy as np

from ..assembly import Assembly
from .solve import analyze
from .verdicts import VerdictRule

__all__ = ["REASONS", "Removal", "fewest_removals", "hanging_on", "kept_bricks", "removable", "without"]


REASONS = {
    "bound": "no set of at most {bound} bricks (as many as collapse) makes the rest stand",
    "checks": "no set of at most {bound} bricks found in {checks} analyses (the search's limit)",
    "time": "no set of at most {bound} bricks found before the search's time ran out",
    "kept": "a brick that must stay collapses (a fixed part rests on it, or a load block)",
}
"""Why :func:`fewest_removals` found no set (:attr:`Removal.reason`), as the summary says it."""


@dataclass(frozen=True)
class Removal:
    """The answer of :func:`fewest_removals`."""

    removed: tuple[int, ...]
    """Build-order indices of the bricks to take off, ascending (() when none was found)."""
    minimal: bool
    """True when the exhaustive search found it (no smaller set of candidates does it)."""
    checks: int
    """Stability analyses the search ran."""
    reason: str = ""
    """'' when taking ``removed`` off leaves the rest standing; else why no set was found (a key
    of :data:`REASONS`)."""
    bound: int = 0
    """The most bricks the search would take off (``max_removed``)."""

    @property
    def found(self) -> bool:
        return not self.reason

    def why(self) -> str:
        """The reason in words ('' when found)."""
        return REASONS[self.reason].format(bound=self.bound, checks=self.checks) if self.reason else ""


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


def removable(assembly: Assembly, rule: str | VerdictRule = "stablelego", *,
              only: Iterable[int] | None = None) -> np.ndarray:
    """Bool per brick: taking it off leaves the rest standing under ``rule`` (never a kept brick,
    :func:`kept_bricks`). One analysis per brick that is not kept; with ``only``, of those
    bricks alone (the others False)."""
    keep = kept_bricks(assembly)
    out = np.zeros(len(assembly), dtype=bool)
    for i in (range(len(assembly)) if only is None else only):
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


def _greedy(assembly: Assembly, rule, keep: np.ndarray, checks: int, bound: int, deadline) -> Removal:
    """One at a time, the collapsing brick built last off, at most ``bound`` of them."""
    gone: set[int] = set()
    while True:
        if deadline is not None and time.perf_counter() > deadline:
            return Removal((), False, checks, "time", bound)
        left = [i for i in range(len(assembly)) if i not in gone]
        res = analyze(without(assembly, gone), rule=rule)
        checks += 1
        if res.stable:
            return Removal(tuple(sorted(gone)), False, checks, "", bound)
        collapsing = [left[c] for c in res.collapsing if not keep[left[c]]]
        if not collapsing:
            return Removal((), False, checks, "kept", bound)  # (only kept bricks collapse)
        if len(gone) >= bound:
            return Removal((), False, checks, "bound", bound)
        gone.add(max(collapsing))


def fewest_removals(assembly: Assembly, rule: str | VerdictRule = "stablelego", *,
                    collapsing: Sequence[int] | None = None, max_removed: int | None = None,
                    max_candidates: int = 16, max_checks: int = 200, deadline: float | None = None) -> Removal:
    """The fewest bricks to take off ``assembly`` so that the rest stands (see the module
    docstring); ``Removal(())`` when it stands already. ``collapsing``: the bricks the analysis
    of ``assembly`` gives as collapsing, when known (else analysed here). ``max_removed``: the
    most bricks taken off (None: as many as collapse). ``deadline``: a ``time.perf_counter()``
    value after which no analysis starts."""
    checks = 0
    if collapsing is None:
        res = analyze(assembly, rule=rule)
        checks += 1
        if res.stable:
            return Removal((), True, checks)
        collapsing = list(res.collapsing)
    if not collapsing:
        return Removal((), True, checks)
    bound = len(set(collapsing)) if max_removed is None else int(max_removed)
    keep = kept_bricks(assembly)
    first = sorted(set(int(i) for i in collapsing), reverse=True)  # (the bricks built last first)
    hanging = sorted(set(hanging_on(assembly, collapsing)) - set(first), reverse=True)
    pool = [i for i in first + hanging if not keep[i]]
    exhaustive = len(pool) <= max_candidates
    pool = pool[:max_candidates]  # (the collapsing bricks, then those hanging on them built last)
    for k in range(1, min(bound, len(pool)) + 1):
        for subset in combinations(pool, k):
            if checks >= max_checks or (deadline is not None and time.perf_counter() > deadline):
                return _given_up(_greedy(assembly, rule, keep, checks, bound, deadline))
            checks += 1
            if analyze(without(assembly, subset), rule=rule).stable:
                return Removal(tuple(sorted(subset)), exhaustive, checks, "", bound)
    return _greedy(assembly, rule, keep, checks, bound, deadline)  # (no set of the candidates within the bound)


def _given_up(greedy: Removal) -> Removal:
    """The greedy answer after the search of the sets stopped at its limit of analyses: when it
    finds nothing within the bound either, the reason is that limit (a longer search might)."""
    return replace(greedy, reason="checks") if greedy.reason == "bound" else greedy
