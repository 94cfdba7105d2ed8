"""Incremental stability for the action mask: one brick more (or less), "still stable?".

:class:`IncrementalStability` keeps one HiGHS model of the whole structure (the StableLego
LP of :mod:`.stablelego`, or the lower-bound LP of :mod:`.lower_bound` with
``rule="lower_bound"``). ``push(brick)`` appends the brick's rows and columns (its balance
rows, the forces of the connections and side faces it creates, and for StableLego its
residual and largest-pull columns and max-pull rows) and, when no shortcut answers, re-solves
from the previous basis; ``pop()`` deletes exactly those rows and columns again (they are the
last ones) and restores the basis and the answers saved before the push. The LP after any
sequence of pushes and pops is the LP of the current bricks (up to the order of rows and
columns), and every answer is a property of that LP, not of the vertex a solver returns
(:mod:`.stablelego`), so the verdict and the collapse flags are those of a fresh one-shot
:func:`.solve.analyze`. ``extend(bricks)`` (and the constructor) add bricks without solving
anything; the verdict is solved for when asked, from scratch (presolve, dual simplex) when
the model is mostly new.

Shortcuts, each of which skips a solve whose answer is already known:

* **Floating bricks.** A brick with no path of vertical connections to the ground
  collapses by definition; if any brick floats the structure is unstable and no LP is
  solved (the rows and columns are still added, so a later solve sees the complete model).
* **Isolated bricks.** A brick on the ground with no brick on it, under it or beside it is an
  independent block of the LP whose optimum is zero (its supports carry its weight, no pull,
  no residual); the answers for the rest are unchanged.
* **Compression certificate** (:mod:`.certificate`). If a pull-free, residual-free force
  distribution is found, the structure is stable under both rules (for StableLego the
  optimum is 0 and every optimal solution is pull-free), all scores 0, no LP.
* **Pop.** After ``pop`` the model is the one before the matching ``push``: its saved
  answers and basis are restored without solving.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from ..assembly import DEFAULT_GRID, Assembly, Brick
from ..bricks import BY_NAME
from .certificate import compression_certificate
from .highs import RESIDUAL_TOL
from .lpmodel import Growing
from .model import (
    T_LIMIT,
    BrickArrays,
    G,
    Geometry,
    PointLoad,
    contact_points,
    geometry_of_new,
    grounded_bricks,
)
from .solve import StabilityResult, checked_load, make_result
from .verdicts import Optimum, VerdictRule, verdict_rule


@dataclass
class _Answers:
    """What is known about the current structure (restored by ``pop``)."""

    stable: bool | None = None
    values: tuple | None = None
    """``(largest pull, residual)`` per brick of a solution that holds every brick that does
    not collapse; None until known."""
    collapses: np.ndarray | None = None
    """Canonical collapse flags; None until asked for."""
    z: float | None = None
    """StableLego optimum of the current LP (None until solved, 0 when certified)."""
    ground: np.ndarray | None = field(default=None, repr=False)


def _grow(arr: np.ndarray | None, value) -> np.ndarray | None:
    return None if arr is None else np.append(arr, value)


@dataclass
class _Frame:
    mark: tuple
    basis: object
    answers: _Answers
    n_conn: int
    screen: tuple | None = None
    """``(mark, basis)`` of the necessary test's LP before the push (None without one)."""


class IncrementalStability:
    """Stability of a structure built brick by brick, exact at every step.

    ``rule`` is ``"stablelego"`` (default) or ``"lower_bound"`` (:mod:`.lower_bound`), by name
    or as a :class:`.verdicts.VerdictRule`; ``self.rule`` is the rule object.
    ``loads``: point loads (:class:`.model.PointLoad`), each applied to the brick that fills
    the cell under it when that brick is pushed (``fixed_loads(assembly)`` gives those of an
    assembly's fixed parts, as :func:`.solve.analyze` applies them). ``screen``: keep the
    rule's necessary test (:meth:`.verdicts.VerdictRule.necessary_lp`) beside the model and
    ask it before the rule's LP whenever :attr:`screening` is on (the same verdicts)."""

    def __init__(
        self,
        grid_size: Iterable[int] = DEFAULT_GRID,
        bricks: Iterable[Brick] = (),
        *,
        tol: float = RESIDUAL_TOL,
        rule: str | VerdictRule = "stablelego",
        loads: Iterable[PointLoad] = (),
        screen: bool = False,
    ) -> None:
        self.rule = verdict_rule(rule)
        self.tol = tol
        self._asm = Assembly(grid_size)
        self._pending: dict[tuple[int, int, int], float] = {}
        """Point loads by the cell of the brick they press on: weight in N (applied when a
        brick filling that cell is pushed, e.g. the weight of fixed parts on the input)."""
        for i, load in enumerate(loads):
            x, y, z, mass = checked_load(i, load, self._asm.grid_size)
            self._pending[(x, y, z - 1)] = self._pending.get((x, y, z - 1), 0.0) + mass * G
        self._loads: list[tuple[int, float, float, float]] = []
        """``(brick, weight, x, y)`` of the loads on the bricks pushed so far."""
        self._load_counts: list[int] = []
        self._lp = self.rule.new_lp()
        self._screen = self.rule.necessary_lp(tol) if screen else None
        self.screening = self._screen is not None
        """Whether a verdict asks the rule's necessary test (:meth:`.VerdictRule.necessary_lp`)
        before the rule's own LP: kept beside the model with ``screen=True`` where the rule has
        one; may be switched off and on at any time (the verdicts are the same either way)."""
        self.screened = 0
        """How many verdicts (collapses) the necessary test gave without the rule's LP."""
        self._fields = {f: Growing(np.int64) for f in ("x", "y", "z", "sx", "sy")}
        self._mass = Growing(np.float64)
        self._conn = {f: Growing(np.int64) for f in ("u", "l", "x", "y")}
        self._frames: list[_Frame] = []
        self._answers = _Answers(stable=True, values=(np.zeros(0), np.zeros(0)), collapses=np.zeros(0, bool), z=0.0)
        self.certificates = 0
        """How many verdicts the compression certificate proved without a solve."""
        self.shortcuts = 0
        """How many verdicts a shortcut (isolated or floating brick) gave without a solve."""
        self.extend(bricks)

    # --- public API ---------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._asm)

    @property
    def bricks(self) -> tuple[Brick, ...]:
        return self._asm.bricks

    @property
    def assembly(self) -> Assembly:
        """A copy of the current structure."""
        return self._asm.copy()

    @property
    def solves(self) -> int:
        """How many LP solves were run (capped re-solves included)."""
        return self._lp.solves

    @property
    def solve_seconds(self) -> float:
        return self._lp.solve_seconds

    @property
    def stable(self) -> bool:
        """True if no brick collapses."""
        a = self._answers
        if a.stable is None:
            self._decide()
        return bool(a.stable)

    def push(self, brick: Brick) -> bool:
        """Add ``brick`` (AssemblyError if it does not fit) and return whether the structure
        is still stable."""
        self._add(brick)
        return self.stable

    def extend(self, bricks: Iterable[Brick]) -> None:
        """Add several bricks (AssemblyError naming the first that does not fit; the ones
        before it stay). Nothing is solved and no shortcut is tried until an answer is asked
        for: loading a structure costs one grounding check, one certificate attempt and (if
        they do not answer) one LP solve, not one per brick. ``pop`` still takes the bricks
        back one at a time."""
        for b in bricks:
            self._add(b)

    def pop(self) -> Brick:
        """Take the last brick back; the model and answers are those before its push."""
        if not self._frames:
            raise IndexError("pop from an empty structure")
        fr = self._frames.pop()
        self._lp.truncate(fr.mark)
        if fr.basis.valid:
            self._lp.h.setBasis(fr.basis)
        if fr.screen is not None:
            self._screen.truncate(fr.screen[0])
            if fr.screen[1].valid:
                self._screen.h.setBasis(fr.screen[1])
        self._answers = fr.answers
        for g in (*self._fields.values(), self._mass):
            g.truncate(g.n - 1)
        for g in self._conn.values():
            g.truncate(fr.n_conn)
        del self._loads[len(self._loads) - self._load_counts.pop():]
        return self._asm.pop()

    def would_be_stable(self, brick: Brick) -> bool:
        """Whether the structure would be stable with ``brick`` added; changes nothing.
        False (not an error) for a brick that does not fit."""
        if not self._asm.can_add(brick):
            return False
        self._add(brick)
        try:
            return self.stable
        finally:
            self.pop()

    def collapsing(self) -> np.ndarray:
        """Per-brick collapse flags of the current structure (bool array in build order),
        the same as one-shot :func:`.solve.analyze`'s ``BrickStability.collapses``.

        All False when the structure is stable. Otherwise the canonical set: floating bricks,
        and, in build order, every brick that cannot be held together with the bricks before
        it that are held (:func:`.lpmodel.greedy_collapse`); the bricks not flagged are held
        by one solution together. Costs one LP solve per flagged brick, and is remembered
        until the structure changes (and restored by ``pop``)."""
        a = self._answers
        if a.collapses is None:
            if self.stable:
                a.collapses = np.zeros(len(self), dtype=bool)
            else:
                self._collapse()
        return a.collapses.copy()

    def would_collapse_outside(self, brick: Brick, allowed) -> bool:
        """Whether adding ``brick`` would make some brick collapse that is not in
        ``allowed``; changes nothing.

        ``allowed``: indices (build order) of bricks that may collapse, or a boolean mask over
        the current bricks. The new brick (index ``len(self)``) must be held unless its
        index is listed. True (not an error) for a brick that does not fit. The answer is
        exact under the rule: False iff some solution of the LP (for StableLego: some
        optimal solution) holds every brick outside ``allowed`` together. With ``allowed =
        self.collapsing()`` this is "no brick collapses that did not collapse before"."""
        if not self._asm.can_add(brick):
            return True
        mask = self._allowed_mask(allowed, len(self) + 1)
        self._add(brick)
        try:
            a = self._answers
            quick = a.stable if a.stable is not None else self._shortcut()
            if quick:
                return False
            ground = self._ground()
            opt = self._optimum()
            return not self.rule.holds_outside(self._lp, opt, ground, self.tol, mask)
        finally:
            self.pop()

    def result(self, *, canonical: bool | None = None) -> StabilityResult:
        """Per-brick results of the current structure. The verdict and the collapse flags
        are those of :func:`.solve.analyze`; the per-brick pulls are those of one solution
        (an optimal one for StableLego), which need not be unique. ``canonical`` as in
        :func:`.solve.analyze` (default: False for StableLego, True for the lower bound)."""
        t0 = time.perf_counter()
        if canonical is None:
            canonical = self.rule.canonical_default
        collapses = self.collapsing()
        a = self._answers
        ground = self._ground()
        if a.values is None:  # the answers came from a shortcut or a verdict that kept no forces
            if not a.stable:
                self._collapse()
            else:
                opt = self._optimum()
                a.values = self.rule.settle(self._lp, opt, ground, self.tol, read=True)[1]
        best = None
        if canonical and a.stable and a.z != 0.0:
            opt = self._optimum()
            t, a.values = self.rule.canonical_max(self._lp, opt, ground, a.values)
            best = t / T_LIMIT
        pull, resid = a.values
        return make_result(
            self._asm.bricks,
            pull,
            resid,
            ground,
            collapses,
            self._lp.n_cols,
            self._lp.n_rows,
            0.0,
            t0,
            0.0 if a.z is None else a.z,
            best_score=best,
        )

    # --- internals ------------------------------------------------------------------
    @staticmethod
    def _allowed_mask(allowed, n: int) -> np.ndarray:
        arr = np.asarray(list(allowed) if not isinstance(allowed, np.ndarray) else allowed)
        mask = np.zeros(n, dtype=bool)
        if arr.dtype == bool:
            if len(arr) > n:
                raise ValueError(f"allowed mask has {len(arr)} entries for {n} bricks")
            mask[: len(arr)] = arr
        elif len(arr):
            idx = arr.astype(np.int64)
            if (idx < 0).any() or (idx >= n).any():
                raise ValueError(f"allowed brick index out of range 0..{n - 1}: {idx.tolist()}")
            mask[idx] = True
        return mask

    def _arrays(self) -> BrickArrays:
        f = self._fields
        sx, sy = f["sx"].view, f["sy"].view
        return BrickArrays(
            f["x"].view, f["y"].view, f["z"].view, sx, sy, self._mass.view, np.minimum(sx, sy) < 2
        )

    def _ground(self) -> np.ndarray:
        a = self._answers
        if a.ground is None or len(a.ground) != len(self):
            a.ground = grounded_bricks(len(self._asm), self._conn["u"].view, self._conn["l"].view)
        return a.ground

    def _ground_after_push(self, prev: _Answers, geo: Geometry) -> np.ndarray | None:
        """Grounding after a push without a graph search when it follows from the one
        before: if every brick was grounded and the new brick has a vertical connection,
        every brick still is (its neighbours are grounded, or it stands on the ground)."""
        g = prev.ground
        if g is not None and len(g) == len(self) - 1 and g.all() and geo.n_conn:
            return np.ones(len(self), dtype=bool)
        return None

    def _add(self, brick: Brick) -> None:
        lp, scr = self._lp, self._screen
        saved = None if scr is None else (scr.mark(), scr.h.getBasis())
        frame = _Frame(lp.mark(), lp.h.getBasis(), self._answers, self._conn["u"].n, saved)
        b = self._asm.add(brick)  # validates; raises AssemblyError naming the brick
        self._frames.append(frame)
        placed = self._asm[b]
        bt = BY_NAME[placed.type]
        sx, sy = bt.footprint(placed.ori)
        for name, v in (("x", placed.x), ("y", placed.y), ("z", placed.z), ("sx", sx), ("sy", sy)):
            self._fields[name].extend([v])
        self._mass.extend([bt.mass])
        ba = self._arrays()
        geo = geometry_of_new(ba, self._asm.index, b)
        for name, arr in (("u", geo.conn_u), ("l", geo.conn_l), ("x", geo.conn_x), ("y", geo.conn_y)):
            self._conn[name].extend(arr)
        mine = []
        if self._pending:
            for x in range(placed.x, placed.x + sx):
                for y in range(placed.y, placed.y + sy):
                    w = self._pending.get((x, y, placed.z))
                    if w is not None:
                        mine.append((b, w, float(x), float(y)))
        self._loads.extend(mine)
        self._load_counts.append(len(mine))
        own = [(0, w, x, y) for _, w, x, y in mine]
        lp.add_brick(ba, b, geo, own)
        if scr is not None:
            scr.add_brick(ba, b, geo, own)

        prev = frame.answers
        isolated = (
            placed.z == 0
            and geo.n_side == 0
            and geo.n_conn == sx * sy
            and not (geo.conn_l >= 0).any()
            and not (geo.conn_u != b).any()
        )
        if isolated and prev.stable is not None:
            # an independent block with optimum zero: every answer for the rest is unchanged
            values = None if prev.values is None else (_grow(prev.values[0], 0.0), _grow(prev.values[1], 0.0))
            self._answers = replace(
                prev, values=values, collapses=_grow(prev.collapses, False), ground=_grow(prev.ground, True)
            )
            self.shortcuts += 1
            return
        self._answers = _Answers(ground=self._ground_after_push(prev, geo))

    def _shortcut(self) -> bool | None:
        """The verdict if a floating brick or the certificate settles it, else None."""
        a = self._answers
        ground = self._ground()
        n = len(self)
        if not ground.all():
            a.stable = False  # a floating brick collapses, whatever the LP says
            self.shortcuts += 1
            return False
        ba = self._arrays()
        cu = self._conn["u"].view
        pt_conn, dx, dy = contact_points(ba, cu)
        empty = np.zeros(0, np.int64)
        full = Geometry(cu, self._conn["l"].view, self._conn["x"].view, self._conn["y"].view, pt_conn, dx, dy,
                        empty, empty, empty)
        if compression_certificate(ba, full, self._loads):
            # optimum 0: every optimal solution is pull- and residual-free (certificate.py)
            zero = np.zeros(n)
            a.stable, a.values, a.collapses, a.z = True, (zero, zero), np.zeros(n, bool), 0.0
            self.certificates += 1
            return True
        self._lp.cold_ipm = self.rule.cold_ipm  # a clutch LP (see GrowingLP.cold_ipm)
        return None

    def _optimum(self) -> Optimum | None:
        """The optimum of the current model where the rule needs one (StableLego's; warm: a
        re-solve from an optimal basis costs no iterations), remembered in the answers."""
        opt = self.rule.optimum(self._lp)
        if opt is not None:
            self._answers.z = opt.z
        return opt

    def _decide(self) -> None:
        a = self._answers
        if self._shortcut() is not None:
            return
        if self.screening and self._screen is not None and self._screen.refutes():
            # every brick is grounded here; no solution the rule counts as holding exists
            a.stable = False
            self.screened += 1
            return
        ground = self._ground()
        opt = self._optimum()
        a.stable, a.values = self.rule.settle(self._lp, opt, ground, self.tol, read=False)
        if a.stable:
            a.collapses = np.zeros(len(self), dtype=bool)

    def _collapse(self) -> None:
        a = self._answers
        ground = self._ground()
        opt = self._optimum()
        a.collapses, a.values = self.rule.collapse(self._lp, opt, ground, self.tol)
