"""The fit's search: coordinate descent over a category's draws, and the stability check.

From the matched object's own draw values, each sweep takes the draws in the order the draw
function asks for them (recomputed after every move, since a move can add or remove draws)
and tries the draw's whole domain at the current point, every other draw held; the best
candidate is taken only when it scores strictly more than the current one (so a draw the
input says nothing about keeps its value). Among equally good values the start's value wins,
then the one nearest the current value. Sweeps stop when one moves nothing. Each candidate is
scored at its best small shift (:class:`.fit_place.Objective`); candidates with the same
generator arguments are evaluated once.

:meth:`Search.ranked` orders the candidates for the stability check, and :func:`check_stands`
is the library build's check: no brick without a stud path to the baseplate and the
force-based analysis (:func:`assemblycomplete.geometry.stability.analyze`) stable.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field

import numpy as np

from .fit_place import Objective, Placer
from .fit_space import ParameterSpace, Site
from .generators import GENERATORS
from .legolize import legolize


@dataclass
class Candidate:
    """One evaluated point of the search."""

    order: int
    """Evaluation order (0: the matched object itself)."""
    values: dict
    """The draw values."""
    scale: float
    params: dict
    """The generator's keyword parameters."""
    score: float
    shift: tuple[int, int]
    counts: tuple[int, ...]
    """:meth:`.fit_place.Objective.best`'s counts at that shift."""
    flat: np.ndarray = field(repr=False)
    """The workspace cells before the shift (flat indices)."""
    clipped: int = 0


@dataclass
class SearchLog:
    """How the search went."""

    evaluations: int = 0
    sweeps: int = 0
    moves: int = 0
    stopped: str | None = None
    """``time_budget`` or ``max_evaluations`` when a limit ended the search early."""


class Search:
    """Coordinate descent over the draws of ``space`` (see the module docstring)."""

    def __init__(self, space: ParameterSpace, placer: Placer, objective: Objective, *, sweeps: int,
                 scale_factors: tuple[float, ...], max_evaluations: int, deadline: float) -> None:
        self.space, self.placer, self.objective = space, placer, objective
        self.sweeps, self.scale_factors = int(sweeps), tuple(scale_factors)
        self.max_evaluations, self.deadline = int(max_evaluations), float(deadline)
        self.memo: dict[tuple, Candidate | None] = {}
        self.log = SearchLog()

    def _limited(self) -> bool:
        if self.log.evaluations >= self.max_evaluations:
            self.log.stopped = "max_evaluations"
        elif time.perf_counter() > self.deadline:
            self.log.stopped = "time_budget"
        return self.log.stopped is not None

    def evaluate(self, values: dict) -> Candidate | None:
        """The candidate the draw values give (None: the generator refuses them, or the shape does
        not fit the reference's grid)."""
        rep = self.space.replay(values)
        key = (rep.scale, tuple(sorted(rep.params.items())))
        if key in self.memo:
            return self.memo[key]
        self.log.evaluations += 1
        cand = None
        try:
            shape = GENERATORS[self.space.category](rep.scale, **rep.params)
        except ValueError:
            shape = None
        placed = None if shape is None else self.placer.place(shape.occupancy)
        if placed is not None:
            flat, clipped = placed
            score, shift, counts = self.objective.best(flat, clipped)
            cand = Candidate(len(self.memo), {**values, **rep.values}, rep.scale, rep.params, score, shift, counts,
                             flat, clipped)
        self.memo[key] = cand
        return cand

    def domain(self, site: Site) -> tuple:
        if site.kind != "real":
            return site.domain
        lo, hi = site.domain
        start = float(self.space.start.get(site.name, lo))
        return tuple(sorted({v for v in (round(start * f, 3) for f in self.scale_factors) if lo <= v <= hi} | {start}))

    def _line(self, cur: Candidate, site: Site) -> Candidate:
        """The best candidate along ``site`` from ``cur`` (``cur`` itself unless one scores more)."""
        domain = self.domain(site)
        here = cur.values.get(site.name)
        found: list[tuple[int, Candidate]] = []
        for i, v in enumerate(domain):
            if self._limited():
                break
            cand = self.evaluate({**cur.values, site.name: v})
            if cand is not None:
                found.append((i, cand))
        better = [(i, c) for i, c in found if c.score > cur.score]
        if not better:
            return cur
        top = max(c.score for _, c in better)
        start = self.space.start.get(site.name)
        pos = next((i for i, v in enumerate(domain) if type(v) is type(here) and v == here), 0)

        def rank(item: tuple[int, Candidate]) -> tuple:
            i, c = item
            is_start = type(domain[i]) is type(start) and domain[i] == start
            return (not is_start, abs(i - pos), i)

        return min(((i, c) for i, c in better if c.score == top), key=rank)[1]

    def run(self) -> Candidate | None:
        """The final point of the descent (None when the start itself cannot be placed)."""
        cur = self.evaluate(dict(self.space.start))
        if cur is None:
            return None
        for _ in range(self.sweeps):
            moved, done = False, set()
            while not self._limited():
                site = next((s for s in self.space.variables(cur.values) if s.name not in done), None)
                if site is None:
                    break
                done.add(site.name)
                if len(self.domain(site)) < 2:
                    continue
                nxt = self._line(cur, site)
                if nxt is not cur:
                    cur, moved = nxt, True
                    self.log.moves += 1
            self.log.sweeps += 1
            if not moved or self.log.stopped:
                break
        return cur

    def ranked(self, final: Candidate) -> list[Candidate]:
        """The placed candidates, best first (ties: the descent's final point, then evaluation
        order), one per distinct target (arguments that give the same cells at the same shift,
        such as an arm height without armrests, are one candidate)."""
        rest = sorted((c for c in self.memo.values() if c is not None and c is not final),
                      key=lambda c: (-c.score, c.order))
        out, seen = [], set()
        for c in (final, *rest):
            key = (c.shift, c.clipped, hashlib.sha256(c.flat.tobytes()).digest())
            if key not in seen:
                seen.add(key)
                out.append(c)
        return out


def check_stands(category: str, scale: float, params: dict, *, seed: int, trials: int) -> tuple[bool, str, int]:
    """``(stands, why, bricks)`` of the object ``params`` make, legolized with ``seed`` and
    ``trials``: the library build's check (no floating brick; the stability analysis stable)."""
    from assemblycomplete.geometry.stability import analyze

    shape = GENERATORS[category](scale, **params)
    asm = legolize(shape, seed=seed, trials=trials, grid_size=shape.size, category=category)
    floating = int(asm.metadata["legolize"]["floating"])
    if floating:
        return False, f"{floating} brick(s) without a stud path to the baseplate", len(asm)
    res = analyze(asm)
    if not res.stable:
        return False, f"the stability analysis says {len(res.collapsing)} brick(s) collapse", len(asm)
    return True, "stands", len(asm)
