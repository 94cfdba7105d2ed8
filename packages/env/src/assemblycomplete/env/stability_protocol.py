"""The stability mask rule of the environment: when the verdict rule is asked, and what is remembered.

The *stability mode* (``EnvConfig.stability``, :data:`.config.STABILITY_MODES`) says when:

- ``off``: never;
- ``exact``: every candidate that passes the other mask rules is checked (one incremental LP
  check per candidate; :meth:`StabilityProtocol.filter`);
- ``lazy``: only the action taken (:meth:`StabilityProtocol.check` with ``keep``): if the
  structure would not stand, the step is refused and the action is masked until the
  structure changes (:meth:`StabilityProtocol.refuse`), so the agent picks again. When a
  placement is accepted the refusals are forgotten (:meth:`StabilityProtocol.placed`).

The *verdict rule* (``EnvConfig.stability_rule``; :mod:`assemblycomplete.geometry.stability.verdicts`)
says what "stands" means. Where the rule has a cheaper necessary test (StableLego's: the
lower-bound LP with the rule's tolerances, :class:`~assemblycomplete.geometry.stability.lower_bound.NecessaryLP`),
a candidate that fails it is refused without the rule's own LP; the test is asked while at
least :data:`SCREEN_SHARE` of this episode's verdicts were collapses (it only saves time on
candidates that collapse), so the verdicts are the same with it or without it. If the input itself does not stand, a placement is accepted when no
brick collapses that did not collapse before (so that supports can be added), and the set of
allowed collapses ratchets down after each placement.
"""

from __future__ import annotations

import numpy as np
from assemblycomplete.geometry import Assembly
from assemblycomplete.geometry.stability.verdicts import VerdictRule, verdict_rule

from .action_space import Candidates
from .actions import ActionSpace

SCREEN_SHARE = 0.25
"""The necessary test is asked while at least this share of the episode's verdicts so far
were collapses (and for the first verdicts). Measured on the big chair's candidates: the test
costs about a sixth of a StableLego check and saves the rest of it on a collapse."""
SCREEN_AFTER = 8
"""Verdicts asked before the share decides."""


class StabilityProtocol:
    """The stability state of one env: the incremental model of the current structure
    (``model``, None in mode ``off``), the verdicts asked in this state, the refused actions."""

    def __init__(self, mode: str, rule: str | VerdictRule, layout: ActionSpace) -> None:
        self.mode = mode
        self.rule = verdict_rule(rule)
        """The verdict rule (``EnvConfig.stability_rule``, looked up once)."""
        self.layout = layout
        self.model = None
        """:class:`~assemblycomplete.geometry.stability.IncrementalStability` of the current structure."""
        self.input_stable: bool | None = None
        """Whether the episode's input stands (None in mode ``off``)."""
        self.collapsed0 = np.zeros(0, dtype=np.int64)
        """Bricks that may collapse (the input's collapsing bricks, ratcheted), build order."""
        self.max_score: float | None = None
        """The current structure's largest stability score (None in mode ``off``)."""
        self.refused: set[int] = set()
        """Actions refused in the current state (lazy mode)."""
        self._verdicts: dict[int, bool] = {}
        self._pushed: int | None = None
        self.asked = 0
        """Verdicts asked in this episode (cached ones not counted)."""
        self.collapses = 0
        """Of them, how many said the structure would not stand."""

    @property
    def enabled(self) -> bool:
        return self.mode != "off"

    @property
    def lazy(self) -> bool:
        return self.mode == "lazy"

    @property
    def exact(self) -> bool:
        return self.mode == "exact"

    def start(self, assembly: Assembly) -> None:
        """A new episode from ``assembly`` (the input)."""
        self.refused = set()
        self._verdicts = {}
        self._pushed = None
        self.asked = self.collapses = 0
        self.model = None
        self.input_stable = None
        self.collapsed0 = np.zeros(0, dtype=np.int64)
        self.max_score = None
        if self.enabled:
            self.model = self._new_model(assembly)
            self.input_stable = bool(self.model.stable)
            self.collapsed0 = np.flatnonzero(self.model.collapsing())
            self.max_score = float(self.model.result().max_score)

    def rebuild(self, assembly: Assembly) -> None:
        """The model again, of the current structure (after unpickling)."""
        if self.enabled:
            self.model = self._new_model(assembly)

    def restart_from(self, assembly: Assembly) -> None:
        """The structure changed other than by a placement (a brick was taken off): the model
        again, the state's verdicts and refusals forgotten; with an input that did not stand,
        the bricks that may collapse are those that collapse now."""
        self.refused = set()
        self._verdicts = {}
        self._pushed = None
        if self.enabled:
            self.model = self._new_model(assembly)
            self.max_score = float(self.model.result().max_score)
            if not self.input_stable:
                self.collapsed0 = np.flatnonzero(self.model.collapsing())

    def close(self) -> None:
        self.model = None

    def _new_model(self, assembly: Assembly):
        from assemblycomplete.geometry.stability import IncrementalStability
        from assemblycomplete.geometry.stability.solve import fixed_loads

        # fixed parts (foreign LDraw parts of the input) weigh on the bricks they rest on
        return IncrementalStability(
            assembly.grid_size, assembly.bricks, rule=self.rule, loads=fixed_loads(assembly), screen=True
        )

    def check(self, action: int, *, keep: bool) -> bool:
        """Would the structure stand with ``action`` placed? (Cached per state.) With ``keep``
        and a yes, the brick stays pushed on the stability model for the step to use."""
        if action in self._verdicts and not (keep and self._verdicts[action]):
            return self._verdicts[action]
        brick = self.layout.decode(action).as_brick()
        stab = self.model
        stab.screening = self.asked < SCREEN_AFTER or self.collapses >= SCREEN_SHARE * self.asked
        if self.input_stable:
            stab.push(brick)
            try:
                ok = bool(stab.stable)
            except BaseException:
                stab.pop()
                raise
            if ok and keep:
                self._pushed = action
            else:
                stab.pop()
        else:  # the input does not stand: no brick may collapse that did not collapse before
            ok = not stab.would_collapse_outside(brick, self.collapsed0)
            if ok and keep:
                stab.push(brick)
                self._pushed = action
        self._verdicts[action] = ok
        self.asked += 1
        self.collapses += not ok
        return ok

    def refuse(self, action: int) -> None:
        """Mask ``action`` until the structure changes (lazy mode: it would not stand)."""
        self.refused.add(action)

    def filter(self, cand: Candidates) -> None:
        """Clear ``cand.ok`` for the refused actions and, in ``exact`` mode, for every candidate
        that would not stand."""
        if self.refused:
            cand.ok &= ~np.isin(cand.actions, np.fromiter(self.refused, np.int64))
        if self.exact:
            for i in np.flatnonzero(cand.ok):
                cand.ok[i] = self.check(int(cand.actions[i]), keep=False)

    def placed(self, action: int, brick) -> None:
        """``action`` (``brick``) was placed: the model follows (unless the check kept it pushed)
        and the state's verdicts and refusals are forgotten."""
        if self.model is not None:
            if self._pushed != action:
                self.model.push(brick)
            self._pushed = None
            self.max_score = float(self.model.result().max_score)
            if not self.input_stable:
                # the unstable-input rule ratchets: a brick that a placement saved stays saved (no
                # later brick may make it collapse again)
                self.collapsed0 = np.flatnonzero(self.model.collapsing())
        self.refused = set()
        self._verdicts = {}

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["model"] = None  # a HiGHS model: rebuilt on unpickling (rebuild)
        state["_pushed"] = None
        state["_verdicts"] = {}
        return state


__all__ = ["StabilityProtocol"]
