"""Repairing an input that does not stand: take bricks off, complete, put them back.

``complete.repair`` (default true; ``complete --no-repair``: false, the paper's behaviour). An
input the one-shot stability analysis finds standing is never edited: the run is exactly the
run without repair. For an input that does not stand, the edits are chosen by one rule
(docs/completion.md, "Inputs that do not stand"):

1. **Additions alone**: the ordinary completion, which may add supports under collapsing bricks
   where the target allows (the environment's rule for such an input: no brick collapses that
   did not collapse before). If its result stands, nothing is taken off. With a time limit this
   attempt stops at the limit less ``complete.repair_share`` of it (at most :data:`RESERVE_MAX`),
   the time the repair keeps for itself.
2. Else **columns under the collapse**, nothing taken off: short columns of 1x2 or 1x1 bricks
   from the collapsing bricks (and those hanging on them, then the bricks touching them) down to
   the ground or to a held brick,
   wherever there is room, inside the target or not
   (:func:`assemblycomplete.geometry.stability.supports.prop_up`: the lowest brick first, a
   column kept only if fewer bricks collapse with it; at most as many columns as bricks collapse
   in the input). If they make step 1's result stand, they are added to it (after the
   completion's bricks): the fewest bricks taken off, none, at the cost of cells the original
   may not have.
3. Else **a small set of bricks taken off** the input so that the rest stands, **never more
   than collapse or hang on the collapsing ones** (the region of the collapse;
   :func:`assemblycomplete.geometry.stability.removal.fewest_removals`: only sets a builder can
   lift off, which leave no brick floating: peeling the region from the top first, then smaller
   sets; never a fixed part, a brick a fixed part rests on, or a load block). The completion
   then runs from what is left (a standing structure, so every placement must keep it
   standing), and
4. **the removed bricks are put back** where they were, lowest first, each once its cells are
   free and the structure stands with it (passes until none more goes back). Those that cannot
   go back are reported (``not_put_back``): their cells were built over, or nothing holds them.

Steps 2 and 3 share one bound of time and analyses: ``complete.repair_checks`` analyses each, and
no analysis starts once they have used ``complete.repair_share`` of the seconds the run had
taken until then (match, fit, the first attempt; at least :data:`SEARCH_MIN_S`). If neither
finds its edits (the reason says why, for both), or the completion after taking the set off
does not stand either, the result of step 1 is kept, nothing is taken off, and the repair says
why (``reason``; ``repaired: false``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from assemblycomplete.evaluation.log_records import brick_record
from assemblycomplete.geometry import Assembly, Brick

from .budget import analysed
from .complete_config import CompletionError

__all__ = ["CHECKS", "SHARE", "Repair", "complete_with_repair", "put_back", "repair_enabled", "repair_limits", "repair_line"]


@dataclass
class Repair:
    """What the repair of an input that does not stand did (``metrics.json``: ``repair``)."""

    collapsing_input: int
    """Bricks of the input that collapse (the one-shot analysis)."""
    removed: list[Brick] = field(default_factory=list)
    """The input's bricks taken off before the completion, in build order."""
    put_back: list[Brick] = field(default_factory=list)
    """Of those, the ones put back after it, in the order they went back."""
    supports: list[Brick] = field(default_factory=list)
    """The bricks of the columns added under the collapse (step 2), column by column, bottom first."""
    method: str = "additions"
    """``additions`` (the completion's own bricks made it stand, or nothing could), ``supports``
    (columns added under the collapse), ``removal``."""
    minimal: bool = True
    """Whether the removal set is the smallest (the exhaustive search found it)."""
    repaired: bool = False
    """Whether the result stands (as the final analysis of the run says)."""
    checks: int = 0
    bound: int = 0
    """The most bricks the search would take off: those that collapse or hang on them (0: no search ran)."""
    seconds: float = 0.0
    reason: str = ""
    """Why nothing was taken off although step 1's result does not stand ('' otherwise)."""

    @property
    def not_put_back(self) -> list[Brick]:
        back = set(b.pose() for b in self.put_back)
        return [b for b in self.removed if b.pose() not in back]

    def summary(self) -> dict[str, Any]:
        return {
            "collapsing_input": self.collapsing_input, "method": self.method, "repaired": self.repaired,
            "removed": [brick_record(b) for b in self.removed], "put_back": [brick_record(b) for b in self.put_back],
            "not_put_back": [brick_record(b) for b in self.not_put_back], "minimal": self.minimal,
            "supports": [brick_record(b) for b in self.supports],
            "reason": self.reason, "checks": self.checks, "bound": self.bound, "seconds": self.seconds,
        }


def repair_enabled(cfg) -> bool:
    """``complete.repair`` (a boolean; anything else is a :class:`CompletionError`), with the
    search's limits checked (:func:`repair_limits`)."""
    value = cfg.complete.get("repair", True)
    if not isinstance(value, bool):
        raise CompletionError(f"complete.repair must be true or false, got {value!r}")
    repair_limits(cfg)
    return value


def repair_limits(cfg) -> tuple[int, float, bool]:
    """``(complete.repair_checks, complete.repair_share, complete.repair_supports)``: the most
    analyses each search of the repair runs (an integer >= 1; default :data:`CHECKS`), the share
    of the run's seconds until then after which they start none (a number > 0; default
    :data:`SHARE`), and whether step 2 may add columns (a boolean; default true)."""
    checks = cfg.complete.get("repair_checks", CHECKS)
    share = cfg.complete.get("repair_share", SHARE)
    supports = cfg.complete.get("repair_supports", True)
    if isinstance(checks, bool) or not isinstance(checks, int) or checks < 1:
        raise CompletionError(f"complete.repair_checks must be an integer of at least 1, got {checks!r}")
    if isinstance(share, bool) or not isinstance(share, (int, float)) or not 0 < share < float("inf"):
        raise CompletionError(f"complete.repair_share must be a number above 0, got {share!r}")
    if not isinstance(supports, bool):
        raise CompletionError(f"complete.repair_supports must be true or false, got {supports!r}")
    return checks, float(share), supports


CHECKS = 32
"""Default ``complete.repair_checks``."""
SHARE = 0.2
"""Default ``complete.repair_share``: the search may add a fifth to the run's seconds."""
RESERVE_MAX = 0.5
"""With a time limit, the first attempt at an input that does not stand stops at the limit less
``complete.repair_share`` of it (at most this share), so that the repair has time left."""
SEARCH_MIN_S = 1.0
"""The search's time is never cut below this (a run of a fraction of a second, e.g. with
``--target``, still gets its few analyses)."""


class _Buffered:
    """The run's hooks held back while an attempt may still be discarded (the episode log of
    a run shows only the completion it keeps)."""

    def __init__(self, hooks) -> None:
        self.hooks = hooks
        self.calls: list[tuple[int, tuple]] = []

    def wrapped(self):
        on_start, on_step, progress = self.hooks
        return (None if on_start is None else (lambda *a: self.calls.append((0, a))),
                None if on_step is None else (lambda env, rec: self.calls.append((1, (_AtStep(env), rec)))), progress)

    def replay(self) -> None:
        for which, args in self.calls:
            self.hooks[which](*args)


class _AtStep:
    """The environment as a held-back step hook must see it: its inventory as it was after the
    step (the episode log's ``inventory_left``), the rest read from the environment."""

    def __init__(self, env) -> None:
        self._env = env
        self.inventory = env.inventory.copy()

    def __getattr__(self, name: str):
        return getattr(self._env, name)


def put_back(final: Assembly, removed: list[Brick], rule: str) -> list[Brick]:
    """Add the ``removed`` bricks back onto ``final`` (in place), lowest first, each where its
    cells are free and the structure stands with it; passes until none more goes back. The
    bricks put back, in the order they went."""
    from assemblycomplete.geometry.stability import analyze

    waiting = sorted(removed, key=lambda b: (b.z, b.pose()))
    back: list[Brick] = []
    moved = True
    while moved and waiting:
        moved = False
        for b in list(waiting):
            if not final.can_add(b):
                continue
            final.add(b)
            if analyze(final, rule=rule).stable:
                back.append(b)
                waiting.remove(b)
                moved = True
            else:
                final.pop()
    return back


def complete_with_repair(query: Assembly, run: Callable[..., tuple], hooks, rule: str, clock,
                         enabled: bool, limits: tuple[int, float, bool] = (CHECKS, SHARE, True)) -> tuple[tuple, Any, Repair | None]:
    """``run(start, hooks, removed)`` (the staged completion from ``start``, the input less the
    bricks ``removed``) with the repair of the
    module docstring: ``(the run's result, the input's stability analysis (None: not analysed
    here), the Repair or None for an input that stands or with repair off)``. ``limits``:
    :func:`repair_limits`."""
    if not enabled:
        return run(query, hooks, ()), None, None
    input_res = analysed(query, rule, clock.remaining, clock.limit)
    if input_res.stable is not False:  # stands (or not analysed): never edited
        return run(query, hooks, ()), input_res, None
    t0 = time.perf_counter()
    buffered = _Buffered(hooks)
    limit = clock.limit
    if limit is not None:  # (the first attempt leaves the repair its share of the time limit)
        clock.limit = limit * (1.0 - min(limits[1], RESERVE_MAX))
    try:
        first = run(query, buffered.wrapped(), ())
    finally:
        clock.limit = limit
    repair = Repair(collapsing_input=len(input_res.collapsing))
    outcome = _remove_and_complete(query, run, hooks, (rule, limits), clock, first, input_res, repair)
    if outcome is None or outcome[0] is first[0]:  # (step 1's episode kept, perhaps with columns added)
        buffered.replay()
        outcome = first if outcome is None else outcome
    # the repair's own seconds: all but the set-ups and the episodes of the completion it keeps
    repair.seconds = time.perf_counter() - t0 - outcome[3] - outcome[4]
    return outcome, input_res, repair


def _deadline(clock, share: float) -> float:
    """When the search starts no more analyses: ``share`` of the run's seconds so far (at least
    :data:`SEARCH_MIN_S`) from now, and never past the time limit."""
    now = time.perf_counter()
    left = clock.left()
    return now + min(max(share * clock.total(), SEARCH_MIN_S), float("inf") if left is None else left)


def _remove_and_complete(query: Assembly, run, hooks, settings, clock, first: tuple, input_res, repair: Repair):
    """Steps 2 and 3 of the module docstring; None when step 1's result is kept."""
    from assemblycomplete.geometry.stability.removal import fewest_removals, without
    from assemblycomplete.geometry.stability.supports import prop_up

    rule, (max_checks, share, supports) = settings
    episode, final = first[0], first[1]
    if episode.timed_out and not clock.left():
        repair.reason = "the time limit passed"
        return None
    res = analysed(final, rule, clock.remaining, clock.limit)
    if res.stable is not False:  # additions alone made it stand (or the time is up)
        repair.reason = "" if res.stable else "the time limit passed"
        return None
    deadline = _deadline(clock, share)
    props = prop_up(final, rule, collapsing=list(res.collapsing), max_checks=max_checks, deadline=deadline,
                    max_columns=repair.collapsing_input if supports else 0)
    repair.checks = props.checks
    if props.found:  # step 2: columns under the collapse, nothing taken off
        propped = final.copy()
        for b in props.bricks:
            propped.add(b)
        repair.method, repair.supports = "supports", props.bricks
        return (first[0], propped, *first[2:])
    removal = fewest_removals(query, rule, collapsing=list(input_res.collapsing), max_checks=max_checks,
                              deadline=deadline)
    repair.checks, repair.bound = repair.checks + removal.checks, removal.bound
    if not removal.found or not removal.removed:
        repair.reason = f"{props.why()}; {removal.why()}" if supports else removal.why()
        return None
    repair.method, repair.minimal = "removal", removal.minimal
    repair.removed = [query[i] for i in removal.removed]
    base = without(query, removal.removed)
    base.name = query.name
    second = _Buffered(hooks)  # (held back too: kept only if it stands)
    outcome = run(base, second.wrapped(), tuple(repair.removed))
    if not outcome[0].timed_out:
        repair.put_back = put_back(outcome[1], repair.removed, rule)
        if analysed(outcome[1], rule, clock.remaining, clock.limit).stable is False:
            n = len(repair.removed)
            repair.method, repair.minimal, repair.removed, repair.put_back = "additions", True, [], []
            repair.reason = f"taking {n} brick{'s' if n != 1 else ''} off did not make the result stand either"
            return None
    second.replay()
    return outcome


def repair_line(repair: Repair) -> str:
    """The summary's line about the repair."""
    n = repair.collapsing_input
    head = f"repair: {n} brick{'s' if n != 1 else ''} of the input collapsed; "
    if repair.method == "additions":
        return head + ("supports alone made it stand" if repair.repaired
                       else f"nothing taken off: {repair.reason or 'no brick could be taken off to make it stand'}")
    if repair.method == "supports":
        return head + (f"added {len(repair.supports)} brick{'s' if len(repair.supports) != 1 else ''} under it "
                       "(columns the target does not hold), nothing taken off"
                       + ("; the result stands" if repair.repaired else "; the result still does not stand"))
    missing = len(repair.not_put_back)
    return (head + f"took {len(repair.removed)} off{'' if repair.minimal else ' (not proven fewest)'}, "
            f"put {len(repair.put_back)} back" + (f", {missing} could not go back" if missing else "")
            + ("; the result stands" if repair.repaired else "; the result still does not stand"))
