"""``AssemblyComplete-v0``: complete a LEGO structure brick by brick under the action masks.

The Markov decision process of the paper (state = current structure, target, inventory;
action = one placement; transition = add the brick, take it from the inventory):

- **Observation** ``{"grid": uint8 (3, X, Y, Z), "inventory": float32 (8,)}``; the grid's
  channels are the current occupancy, the target and the allowed region (the target dilated
  by the boundary tolerance), each 0/1; the inventory counts the bricks left per type.
- **Action** one flat index over ``(brick, ori, x, y, z)`` (:mod:`.actions`), the whole grid
  included (``Discrete(16 * X * Y * Z)``). :meth:`AssemblyCompleteEnv.action_masks` gives the
  valid ones (mask rules of :mod:`.masks`, then the stability mask rule); ``action_space.sample()``
  draws uniformly among them (with an explicit ``mask=`` it is plain ``Discrete.sample``).
  ``step`` with a masked action raises :class:`InvalidActionError` naming the first mask rule
  it breaks, and changes nothing.
- **Reward** (:mod:`.reward`) potential-based by default, the paper's literal form by config.
- **Episode** terminated when no action is valid or every target cell is filled; truncated
  after ``max_steps`` placed bricks.

Stability (``EnvConfig.stability``, the *stability mode*, :mod:`.stability_protocol`; ``lazy``
by default, in code as in ``conf/env/default.yaml`` and the CLI): ``off``; ``exact`` masks every candidate whose placement would not stand (one incremental LP check per candidate);
``lazy`` checks only the action taken: if the structure would not stand, the step is *refused*
(state unchanged, reward 0, ``info["refused"] = True``) and that action is masked until the
structure changes, so the agent picks again. Because the refused actions are exactly the
unstable ones it tried, an argmax agent ends on the argmax over the stable actions, and a
sampling agent on the distribution restricted to them: the same as ``exact``, at one LP check
per try. When a placement is accepted the refusals are forgotten (a brick that cannot stand now
may stand once another supports it). If the input itself does not stand, the mask rule is "no
brick collapses that did not collapse before", so that supports can be added; ``info`` and the
outputs then say the input was unstable. What "stands" means is the *verdict rule*
(``EnvConfig.stability_rule``).

The pieces: the action space and its error in :mod:`.action_space`, mask rules 1-6 in
:mod:`.masks` (the env asks :meth:`.masks.GeometricMasks.broken` which of rules 1-5 an action
breaks), the stability mask rule in :mod:`.stability_protocol`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from assemblycomplete.geometry import Assembly
from assemblycomplete.geometry.bricks import CATALOGUE
from assemblycomplete.geometry.similarity import IncrementalSimilarity, brick_cells
from gymnasium import spaces

from .action_space import Candidates, InvalidActionError, ValidActionSpace
from .actions import CHANNEL_FOOTPRINTS, N_BRICKS, ActionSpace
from .config import EnvConfig, inventory_counts
from .masks import GeometricMasks, allowed_region, candidate_cells, similarity_mask
from .removal import removal_actions, removal_mask, removal_rewards, take_off, why_not_removable
from .reward import Reward
from .stability_protocol import StabilityProtocol
from .task import CompletionTask, default_task
from .timing import StageSeconds


class AssemblyCompleteEnv(gym.Env):
    """Complete ``task`` (default: :func:`.task.default_task`) under ``config`` (or keyword overrides).

    ``tasks``: several tasks of one grid size; each ``reset`` picks one with the env's seeded
    random generator (``options={"task": i}`` picks task ``i``).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: CompletionTask | None = None,
        *,
        tasks: Sequence[CompletionTask] | None = None,
        config: EnvConfig | dict | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__()
        self.config = EnvConfig.from_any(config, **overrides)
        if task is not None and tasks is not None:
            raise ValueError("give either task or tasks, not both")
        if tasks is None:
            tasks = [task if task is not None else default_task(self.config.grid_size)]
        self.tasks: list[CompletionTask] = list(tasks)
        if not self.tasks:
            raise ValueError("no task to complete")
        for t in self.tasks:
            if t.grid_size != self.config.grid_size:
                raise ValueError(
                    f"task {t.name!r} is on a {'x'.join(map(str, t.grid_size))} grid, but env.grid_size is "
                    f"{'x'.join(map(str, self.config.grid_size))}"
                )
        self.layout = ActionSpace(self.config.grid_size)
        self._inventory0 = np.array(inventory_counts(self.config.inventory), dtype=np.int64)
        cap = float(max(1, int(self._inventory0.max())))
        X, Y, Z = self.config.grid_size
        self.observation_space = spaces.Dict(
            {
                "grid": spaces.Box(0, 1, shape=(3, X, Y, Z), dtype=np.uint8),
                "inventory": spaces.Box(0.0, cap, shape=(N_BRICKS,), dtype=np.float32),
            }
        )
        removals = int(np.prod(self.config.grid_size)) if self.config.removal else 0  # (channel 16: .removal)
        self.action_space = ValidActionSpace(self.layout.n + removals, self)
        self.reward_fn = Reward(self.config.reward, self.config.c, self.config.d)
        self.stability_protocol = StabilityProtocol(self.config.stability, self.config.stability_rule, self.layout)
        self._start(self.tasks[0])

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        if "task" in options:
            i = int(options["task"])
            if not 0 <= i < len(self.tasks):
                raise ValueError(f"options['task'] = {i}: there are {len(self.tasks)} task(s)")
            task = self.tasks[i]
        elif len(self.tasks) > 1:
            task = self.tasks[int(self.np_random.integers(len(self.tasks)))]
        else:
            task = self.tasks[0]
        if task is not self.task or self._touched:
            self._start(task)  # (an untouched first state of the same task is reused)
        return self._observation(), self._info(refused=False, seconds={})

    def step(self, action):
        t_step = time.perf_counter()
        # any step (even one cut short by an exception or a time limit) makes the next reset
        # rebuild the state rather than reuse it
        self._touched = True
        a = self._as_action(action)
        if a >= self.layout.n:
            return self._take_off(a, t_step)
        cand = self._candidates()
        pos = cand.position(a)
        if pos is None or not cand.ok[pos]:
            rule, detail = self.broken_rule(a)
            raise InvalidActionError(a, rule, detail)
        p = self.layout.decode(a)
        brick = p.as_brick()
        seconds: dict[str, float] = {}
        valid_before = int(cand.ok.sum())
        protocol = self.stability_protocol
        if protocol.lazy:
            t0 = time.perf_counter()
            stands = protocol.check(a, keep=True)
            seconds["stability"] = time.perf_counter() - t0
            if not stands:
                cand.ok[pos] = False
                protocol.refuse(a)
                self.refusals += 1
                self._mask = None
                seconds["step"] = time.perf_counter() - t_step
                terminated = not cand.ok.any()
                info = self._info(refused=True, seconds=seconds, valid_before=valid_before)
                return self._observation(), 0.0, terminated, False, info
        # --- transition
        s_before, inter_before = self._s_com, self._inter
        s_after, inter_after = float(cand.s_com[pos]), int(cand.intersection[pos])
        self.assembly.add(brick)
        self.inventory[p.brick] -= 1
        t0 = time.perf_counter()
        self._geo.place(p.channel, p.x, p.y, p.z, int(self.inventory[p.brick]))
        seconds["masks"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        fx, fy = (int(v) for v in CHANNEL_FOOTPRINTS[p.channel])
        self._sim.add(brick_cells((fx, fy), [[p.x, p.y, p.z]])[0])
        self._s_com = self._sim.s_com()
        self._inter = int(self._sim.intersection)
        seconds["similarity"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        protocol.placed(a, brick)
        if protocol.model is not None:
            seconds["stability"] = seconds.get("stability", 0.0) + time.perf_counter() - t0
        self.placed += 1
        self._cand = None
        self._mask = None
        self._removable = None
        reward = self.reward_fn(s_before, inter_before, s_after, inter_after, self.target_count)
        # --- the next state's masks (termination needs them)
        self._candidates(seconds)
        terminated = bool(not self._cand.ok.any())  # (a covered target leaves no candidate)
        truncated = bool(not terminated and self.placed >= self.config.max_steps)
        seconds["step"] = time.perf_counter() - t_step
        info = self._info(refused=False, seconds=seconds, valid_before=valid_before)
        return self._observation(), float(reward), terminated, truncated, info

    def action_masks(self) -> np.ndarray:
        """Bool ``(n,)``: the valid actions of the current state (every rule applied; with
        ``removal``, the valid removals too: :mod:`.removal`)."""
        if self._mask is None:
            cand = self._candidates()
            mask = np.zeros(self.action_space.n, dtype=bool)
            mask[cand.actions[cand.ok]] = True
            if self.config.removal and self.n_given:
                mask[removal_actions(self)[removal_mask(self)]] = True
            self._mask = mask
        return self._mask.copy()

    def close(self) -> None:
        self.stability_protocol.close()
        self._touched = True  # a closed env's next reset starts afresh

    # ------------------------------------------------------------------ beyond gymnasium
    def observation(self) -> dict[str, np.ndarray]:
        """The observation of the current state (a fresh copy)."""
        return self._observation()

    def start_mask(self) -> np.ndarray:
        """The valid actions of the episode's first state (bool ``(n,)``, read-only)."""
        return self._mask0

    def valid_actions(self) -> np.ndarray:
        """The valid actions, ascending (what :meth:`action_masks` marks True)."""
        return np.flatnonzero(self.action_masks()).astype(np.int64)

    def candidate_rewards(self) -> tuple[np.ndarray, np.ndarray]:
        """``(actions, rewards)``: every valid action (ascending) and the reward its step would
        give, computed exactly from the similarity rule's scores (what a greedy agent maximises)."""
        cand = self._candidates()
        ok = cand.ok
        r = self.reward_fn.batch(self._s_com, self._inter, cand.s_com[ok], cand.intersection[ok], self.target_count)
        if not (self.config.removal and self.n_given and removal_mask(self).any()):
            return cand.actions[ok].copy(), r
        which = np.flatnonzero(removal_mask(self))
        s_after, inter_after = removal_rewards(self, which)
        rr = self.reward_fn.batch(self._s_com, self._inter, s_after, inter_after, self.target_count)
        return np.concatenate([cand.actions[ok], removal_actions(self)[which]]), np.concatenate([r, rr])

    def broken_rule(self, action) -> tuple[str, str]:
        """The first mask rule ``action`` breaks in the current state, and why; ``("none", ...)``
        if valid. Rules 1-5 are asked of :meth:`.masks.GeometricMasks.broken`."""
        a = self._as_action(action)
        if a >= self.layout.n:
            why = why_not_removable(self, a)
            return ("none", f"removal {a} is valid") if why is None else ("removal", why)
        p = self.layout.decode(a)
        rule = self._geo.broken(p.channel, p.x, p.y, p.z)
        what = p.describe()
        if rule is not None:
            return rule, self._why(rule, p)
        cand = self._candidates()
        pos = cand.position(a)
        if pos is not None:
            if self.config.similarity_mask and not similarity_mask(cand.s_com[pos : pos + 1], self._s_com,
                                                                   self.config.epsilon)[0]:
                return "similarity", (
                    f"{what} gives S_com {cand.s_com[pos]:.6f}, not above {self._s_com:.6f} + {self.config.epsilon:g}"
                )
            if not cand.ok[pos]:
                refused = a in self.stability_protocol.refused
                how = "refused earlier in this state" if refused else "would not stand"
                return "stability", f"{what}: the structure {how}"
        return "none", f"{what} is valid"

    def _why(self, rule: str, p) -> str:
        """The explanation of why placement ``p`` breaks mask rule ``rule`` (one of rules 1-5)."""
        what = p.describe()
        if rule == "in_grid":
            if CATALOGUE[p.brick].square and p.ori == 1:
                return f"{what}: a square brick has only orientation 0"
            X, Y, Z = self.config.grid_size
            return f"{what} leaves the {X}x{Y}x{Z} grid"
        if rule == "boundary":
            return f"{what} has cells more than {self.config.tol} cell(s) away from the target"
        if rule == "collision":
            return f"{what} overlaps a brick already placed"
        if rule == "inventory":
            return f"no {CATALOGUE[p.brick].name} brick left"
        return f"{what} has no brick directly below or above it"

    def decode(self, action):
        """The :class:`~.actions.Placement` of a flat index."""
        return self.layout.decode(self._as_action(action))

    @property
    def s_com(self) -> float:
        """``S_com(current, target)``."""
        return self._s_com

    @property
    def overlap(self) -> float:
        """``|current ∩ target| / |target|``."""
        return self._inter / self.target_count

    @property
    def input_stable(self) -> bool | None:
        """Whether the episode's input stands under the verdict rule (None in stability mode ``off``)."""
        return self.stability_protocol.input_stable

    @property
    def stability_max_score(self) -> float | None:
        """The current structure's largest stability score (None in stability mode ``off``)."""
        return self.stability_protocol.max_score

    @property
    def added(self) -> list:
        """The bricks placed in this episode, in order."""
        return list(self.assembly.bricks[self.n_given :])

    # ------------------------------------------------------------------ internals
    def _start(self, task: CompletionTask) -> None:
        self.task = task
        self.assembly: Assembly = task.initial.copy()
        self.n_given = len(self.assembly)
        self.target = task.target
        self.target_count = int(self.target.sum())
        self.allowed = allowed_region(self.target, self.config.tol)
        self.inventory = self._inventory0.copy()
        occ = self.assembly.occupancy
        self._geo = GeometricMasks(occ, self.allowed, self.inventory)
        self._box = _bbox(self.allowed)
        self._sim = IncrementalSimilarity(self.target, self.config.alpha, self.config.beta, current=occ)
        self._s_com = self._sim.s_com()
        self._inter = int(self._sim.intersection)
        self.placed = 0
        self.refusals = 0
        self.removed: list = []
        """The input's bricks taken off in this episode, in order (``removal``)."""
        self._removable: np.ndarray | None = None
        self._touched = False
        self._cand: Candidates | None = None
        self._mask: np.ndarray | None = None
        self.stability_protocol.start(self.assembly)
        self._mask0 = self.action_masks()
        self._mask0.flags.writeable = False

    def _candidates(self, seconds: dict[str, float] | None = None) -> Candidates:
        """Rules 1-5 (kept incrementally), then the exact ``S_com`` of every survivor (rule 6),
        then stability in ``exact`` mode; cached until the next placement."""
        if self._cand is not None:
            return self._cand
        if self.config.stop_when_covered and self._inter == self.target_count:
            # the target is covered: the episode is over (even in its first state); nothing to score
            self._cand = Candidates.none()
            return self._cand
        t0 = time.perf_counter()
        (x0, y0, z0), (x1, y1, z1) = self._box
        sub = self._geo.valid[:, x0:x1, y0:y1, z0:z1]
        c, x, y, z = np.nonzero(sub)
        x, y, z = x + x0, y + y0, z + z0
        actions = np.ravel_multi_index((c, x, y, z), self.layout.mask_shape).astype(np.int64)
        t1 = time.perf_counter()
        groups = candidate_cells(c, x, y, z)
        if groups:
            parts = self._sim.score_candidates(groups, return_parts=True)
            s_new, inter_new = parts["s_com"], parts["intersection"].astype(np.int64)
        else:
            s_new, inter_new = np.zeros(0), np.zeros(0, np.int64)
        cand = Candidates(actions, s_new, inter_new)
        if self.config.similarity_mask:
            cand.ok &= similarity_mask(s_new, self._s_com, self.config.epsilon)
        t2 = time.perf_counter()
        self.stability_protocol.filter(cand)
        t3 = time.perf_counter()
        if seconds is not None:
            seconds["masks"] = seconds.get("masks", 0.0) + (t1 - t0)
            seconds["similarity"] = seconds.get("similarity", 0.0) + (t2 - t1)
            if self.stability_protocol.exact:
                seconds["stability"] = seconds.get("stability", 0.0) + (t3 - t2)
        self._cand = cand
        return cand

    def _take_off(self, a: int, t_step: float):
        """``step`` for a removal action (:func:`.removal.take_off`)."""
        if why_not_removable(self, a) is not None:
            raise InvalidActionError(a, "removal", why_not_removable(self, a))
        valid_before = int(self.action_masks().sum())
        reward, seconds, brick = take_off(self, a)
        self._candidates(seconds)
        terminated = bool(not self._cand.ok.any())
        seconds["step"] = time.perf_counter() - t_step
        info = self._info(refused=False, seconds=seconds, valid_before=valid_before)
        info["removed"] = brick
        return self._observation(), reward, terminated, False, info

    def _observation(self) -> dict[str, np.ndarray]:
        X, Y, Z = self.config.grid_size
        grid = np.empty((3, X, Y, Z), dtype=np.uint8)
        grid[0] = self.assembly.occupancy
        grid[1] = self.target
        grid[2] = self.allowed
        return {"grid": grid, "inventory": self.inventory.astype(np.float32)}

    def _info(self, *, refused: bool, seconds: dict[str, float], valid_before: int | None = None) -> dict[str, Any]:
        cand = self._candidates()
        return {
            "s_com": float(self._s_com),
            "overlap": float(self._inter / self.target_count),
            "valid_actions": int(cand.ok.sum()),
            "valid_actions_before": valid_before,
            "refused": bool(refused),
            "placed": int(self.placed),
            "stability_max_score": self.stability_max_score,
            "input_stable": self.input_stable,
            "seconds": StageSeconds(seconds),
            **({"removed": None, "removals": len(self.removed)} if self.config.removal else {}),
        }

    def _as_action(self, action) -> int:
        arr = np.asarray(action)
        if arr.size != 1 or arr.dtype.kind not in "iu":
            raise InvalidActionError(-1, "in_grid", f"an action must be one integer index, got {action!r}")
        a = int(arr.reshape(()))
        if not 0 <= a < self.action_space.n:
            raise InvalidActionError(a, "in_grid", f"outside the action space [0, {self.action_space.n})")
        return a

    # ------------------------------------------------------------------ pickling
    def __getstate__(self) -> dict:
        return dict(self.__dict__)  # (the stability protocol drops its HiGHS model)

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.action_space.attach(self)
        self.stability_protocol.rebuild(self.assembly)


def _bbox(grid: np.ndarray) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    idx = np.argwhere(grid)
    if len(idx) == 0:
        return (0, 0, 0), (0, 0, 0)
    lo, hi = idx.min(axis=0), idx.max(axis=0) + 1
    return tuple(int(v) for v in lo), tuple(int(v) for v in hi)  # type: ignore[return-value]


__all__ = ["AssemblyCompleteEnv"]
