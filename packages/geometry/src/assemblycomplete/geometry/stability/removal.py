"""Taking bricks off a structure: which may go, and the fewest that make the rest stand.

Two questions on the one-shot analysis (:func:`.solve.analyze`, one verdict rule):

* :func:`removable`: per brick, whether taking it off leaves the rest standing. A brick that a
  fixed part rests on (its weight goes on the brick's cells, :mod:`..fixed`) and a load block
  (``load2x2``, not a brick anyone places) never go: they are *kept* (:func:`kept_bricks`).
  This is the environment's removal mask and its plain reference.
* :func:`fewest_removals`: for a structure that does not stand, a small set of bricks whose
  removal leaves the rest standing. The candidates are the *region* of the collapse: the
  collapsing bricks and the bricks that hang on them (:func:`hanging_on`: every brick that has
  no path of vertical contacts to the ground once the collapsing ones are gone; a cantilever's
  collapse is at its root, its cure at its tip), never a kept brick. Only *closed* sets are
  analysed: sets whose removal leaves no brick without a path to the ground (taking off a brick
  that others hang on leaves them floating, and a floating brick never stands), so a set is
  the bricks a builder can lift off as they are. **The bound** (``max_removed``, by default the
  size of the region, i.e. as many bricks as collapse or hang on them): no answer takes off
  more. The search, in this order, each step within the limits below:

  1. *peeling*: the region's bricks in the order a builder lifts them off (each time the one
     that nothing hangs on once those before are off, highest first, then built last: a graph
     walk, no analysis), and the shortest start of that order whose removal leaves the rest
     standing, found by doubling the length and then halving the gap (about 2 log2 of the
     region's size analyses: a structure stands more easily with less on it);
  2. every single brick of the region that nothing hangs on (one analysis each);
  3. *shrinking*: each brick of step 1's set, the last taken off first, goes back on where the
     rest still stands with it;
  4. the closed sets of 2, 3, ... candidates smaller than that answer (the highest and the ones
     built last first), the first that stands replacing it.

  Step 1 gives an answer in few analyses; the others spend what is left of the limits making it
  smaller. The answer is marked ``minimal`` when no smaller closed set of the region stands
  (steps 2 and 4 tried them all). At most ``max_checks`` analyses are spent, none once
  ``deadline`` has passed, and step 4 looks at no more than ``max_candidates`` candidates (the
  highest, then built last) and :data:`MAX_SETS` sets. When no set is found the answer says why
  (:attr:`Removal.reason`) and removes nothing.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..assembly import Assembly
from .solve import analyze
from .verdicts import VerdictRule

__all__ = ["MAX_SETS", "REASONS", "Removal", "contacts", "fewest_removals", "hanging_on", "kept_bricks", "removable", "without"]


REASONS = {
    "bound": "no set of at most {bound} bricks (as many as collapse or hang on them) makes the rest stand",
    "checks": "no set of at most {bound} bricks found in {checks} analyses (the search's limit)",
    "time": "no set of at most {bound} bricks found before the search's time ran out",
    "kept": "a brick that must stay collapses (a fixed part rests on it, or a load block)",
    "stuck": "no brick of the collapse can come off without leaving a brick that must stay (a fixed part rests on "
             "it, or a load block) floating",
}
"""Why :func:`fewest_removals` found no set (:attr:`Removal.reason`), as the summary says it."""
MAX_SETS = 2000
"""The most sets step 4 of :func:`fewest_removals` looks at (whether closed or not)."""


@dataclass(frozen=True)
class Removal:
    """The answer of :func:`fewest_removals`."""

    removed: tuple[int, ...]
    """Build-order indices of the bricks to take off, ascending (() when none was found)."""
    minimal: bool
    """True when no smaller closed set of candidates makes the rest stand (the search tried them all)."""
    checks: int
    """Stability analyses the search ran."""
    reason: str = ""
    """'' when taking ``removed`` off leaves the rest standing; else why no set was found (a key
    of :data:`REASONS`)."""
    bound: int = 0
    """The most bricks the search would take off (``max_removed``)."""
    region: int = 0
    """Bricks that collapse or hang on them (the candidates, kept bricks included)."""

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


def contacts(assembly: Assembly) -> list[set[int]]:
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


def _hanging(assembly: Assembly, near: list[set[int]], gone: set[int]) -> list[int]:
    held = [i for i, b in enumerate(assembly) if b.z == 0 and i not in gone]
    seen = set(held)
    while held:
        i = held.pop()
        for j in near[i]:
            if j not in seen and j not in gone:
                seen.add(j)
                held.append(j)
    return [i for i in range(len(assembly)) if i not in seen and i not in gone]


def hanging_on(assembly: Assembly, gone: Iterable[int]) -> list[int]:
    """The bricks (ascending) that keep no path of vertical contacts to the ground once bricks
    ``gone`` are taken off (``gone`` itself not listed)."""
    return _hanging(assembly, contacts(assembly), set(int(i) for i in gone))


class _Search:
    """The analyses of one :func:`fewest_removals` call, within its limits."""

    def __init__(self, assembly: Assembly, rule, max_checks: int, deadline: float | None, checks: int) -> None:
        self.assembly, self.rule, self.max_checks, self.deadline = assembly, rule, max_checks, deadline
        self.near = contacts(assembly)
        self.keep = kept_bricks(assembly)
        self.checks = checks
        self.stopped = ""  # '' | 'checks' | 'time': the limit that ended a step
        self.known: dict[frozenset[int], bool] = {}  # (the sets analysed: whether the rest stands)

    def closed(self, gone: Iterable[int]) -> bool:
        """Whether taking ``gone`` off leaves every other brick a path to the ground."""
        return not _hanging(self.assembly, self.near, set(gone))

    def spent(self) -> bool:
        if self.checks >= self.max_checks:
            self.stopped = "checks"
        elif self.deadline is not None and time.perf_counter() > self.deadline:
            self.stopped = "time"
        return bool(self.stopped)

    def stands(self, gone: Iterable[int]) -> bool | None:
        """Whether the rest stands without ``gone`` (None once a limit is reached; each set analysed once)."""
        key = frozenset(int(i) for i in gone)
        if key not in self.known:
            if self.spent():
                return None
            self.checks += 1
            self.known[key] = bool(analyze(without(self.assembly, key), rule=self.rule).stable)
        return self.known[key]

    def order(self, bricks: Iterable[int]) -> list[int]:
        """Highest first, then the ones built last."""
        return sorted(bricks, key=lambda i: (self.assembly[i].z, i), reverse=True)

    def leaves(self, bricks: Iterable[int], gone: set[int]) -> list[int]:
        """Of ``bricks``, those that may go and that nothing hangs on once ``gone`` are off (ordered):
        with every other brick held (``gone`` closed), the bricks that are no cut vertex of the
        contact graph with the ground as one more node (:func:`_cut_vertices`)."""
        cuts = _cut_vertices(self.near, [b.z == 0 for b in self.assembly], gone)
        return self.order(i for i in bricks if i not in gone and not self.keep[i] and i not in cuts)


def _cut_vertices(near: list[set[int]], grounded: list[bool], gone: set[int]) -> set[int]:
    """The bricks whose removal cuts another brick off the ground: the articulation points of the
    graph of the bricks not ``gone`` (vertical contacts) plus a ground node joined to every brick
    on layer 0, searched from the ground (an iterative depth-first search, Hopcroft and Tarjan)."""
    n = len(near)
    ground = n
    adj = lambda v: ([i for i in range(n) if grounded[i] and i not in gone] if v == ground  # noqa: E731
                     else [j for j in near[v] if j not in gone] + ([ground] if grounded[v] else []))
    disc, low, cuts = {ground: 0}, {ground: 0}, set()
    stack = [(ground, -1, iter(adj(ground)))]
    while stack:
        v, parent, it = stack[-1]
        for w in it:
            if w == parent:
                continue
            if w in disc:
                low[v] = min(low[v], disc[w])
                continue
            disc[w] = low[w] = len(disc)
            stack.append((w, v, iter(adj(w))))
            break
        else:
            stack.pop()
            if parent >= 0:
                low[parent] = min(low[parent], low[v])
                if parent != ground and low[v] >= disc[parent]:
                    cuts.add(parent)
    return cuts


def _peel_order(search: _Search, region: Iterable[int]) -> list[int]:
    """The region's bricks in the order peeling takes them off: each time the candidate that
    nothing hangs on once the ones before are off, highest first, then built last (a graph walk,
    no analysis; a kept brick, and what it hangs on, never comes)."""
    left, gone = set(region), []
    while True:
        leaves = search.leaves(left, set(gone))
        if not leaves:
            return gone
        gone.append(leaves[0])
        left.discard(leaves[0])


def _peel(search: _Search, order: list[int], bound: int, region: int) -> tuple[list[int] | None, str]:
    """Step 1 of the module docstring: the shortest start of ``order`` (at most ``bound`` bricks)
    whose removal leaves the rest standing, found by doubling its length and then halving the gap
    (a structure stands more easily with less on it); or None and why."""
    n = min(len(order), bound)
    lo, hi, k = 0, None, 1  # (lo: a length known not to stand; the input itself does not)
    while hi is None and lo < n:
        k = min(k, n)
        stands = search.stands(order[:k])
        if stands is None:
            return None, search.stopped
        if stands:
            hi = k
        else:
            lo, k = k, 2 * k
    if hi is None:  # (the order stops short of the region where the rest holds a kept brick)
        return None, "stuck" if n == len(order) < region else "bound"
    while hi - lo > 1:
        mid = (lo + hi) // 2
        stands = search.stands(order[:mid])
        if stands is None:
            break  # (the longer start stands: the answer, not the shortest)
        lo, hi = (lo, mid) if stands else (mid, hi)
    return list(order[:hi]), ""


def _shrink(search: _Search, gone: list[int]) -> list[int]:
    """Each brick of ``gone``, the last taken off first, back on where the rest still stands."""
    out = list(gone)
    for i in reversed(gone):
        trial = [j for j in out if j != i]
        if not search.closed(trial):
            continue
        stands = search.stands(trial)
        if stands is None:
            break
        if stands:
            out = trial
    return out


def _smaller(search: _Search, pool: list[int], best: int) -> tuple[tuple[int, ...] | None, bool]:
    """Step 4: the first standing closed set of 2 .. ``best - 1`` bricks of ``pool``, and whether
    every such set was tried."""
    seen = 0
    for k in range(2, best):
        for subset in combinations(pool, k):
            seen += 1
            if seen > MAX_SETS or (seen % 64 == 0 and search.spent()):
                return None, False
            if not search.closed(subset):
                continue
            stands = search.stands(subset)
            if stands is None:
                return None, False
            if stands:
                return subset, True
    return None, True


def fewest_removals(assembly: Assembly, rule: str | VerdictRule = "stablelego", *,
                    collapsing: Sequence[int] | None = None, max_removed: int | None = None,
                    max_candidates: int = 16, max_checks: int = 200, deadline: float | None = None) -> Removal:
    """A small set of bricks to take off ``assembly`` so that the rest stands (see the module
    docstring); ``Removal(())`` when it stands already. ``collapsing``: the bricks the analysis
    of ``assembly`` gives as collapsing, when known (else analysed here). ``max_removed``: the
    most bricks taken off (None: as many as collapse or hang on them). ``deadline``: a
    ``time.perf_counter()`` value after which no analysis starts."""
    checks = 0
    if collapsing is None:
        res = analyze(assembly, rule=rule)
        checks += 1
        if res.stable:
            return Removal((), True, checks)
        collapsing = list(res.collapsing)
    collapsing = sorted(set(int(i) for i in collapsing))
    if not collapsing:
        return Removal((), True, checks)
    search = _Search(assembly, rule, max_checks, deadline, checks)
    region = sorted(set(collapsing) | set(_hanging(assembly, search.near, set(collapsing))))
    bound = len(region) if max_removed is None else int(max_removed)

    def answer(removed, minimal: bool, reason: str = "") -> Removal:
        return Removal(tuple(sorted(removed)), minimal, search.checks, reason, bound, len(region))

    order = _peel_order(search, region)
    if not order:  # (every brick of the region is kept, or holds a kept one)
        return answer((), False, "kept" if all(search.keep[i] for i in region) else "stuck")
    peeled, reason = _peel(search, order, bound, len(region))
    if peeled is None:
        return answer((), False, reason)
    if len(peeled) == 1:
        return answer(peeled, True)
    for i in search.leaves(region, set()):  # step 2, now that an answer is known: one brick
        stands = search.stands([i])
        if stands is None:
            return answer(peeled, False)
        if stands:
            return answer((i,), True)
    peeled = _shrink(search, peeled)
    if len(peeled) <= 2:  # (every single brick that nothing hangs on was tried: no closed set of one)
        return answer(peeled, True)
    candidates = search.order(i for i in region if not search.keep[i])
    smaller, complete = (None, False) if search.stopped else _smaller(search, candidates[:max_candidates], len(peeled))
    every = complete and len(candidates) <= max_candidates
    return answer(peeled if smaller is None else smaller, every)
