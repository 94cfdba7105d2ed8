"""``search``: a beam search over whole episodes, the planning baseline beside greedy and random.

The agent plans from the state it is asked in and then follows its plan:

1. **A simulator** of the state: a fresh environment on the current structure, the same target,
   rules and config, with the bricks the real one has left and the stability mode ``off`` (one LP
   per simulated step would cost more than the search; the real environment's stability mode
   still checks every brick the plan places).
2. **Beam search** over the masked actions: each of the ``width`` best partial episodes is
   expanded by its ``branch`` actions of largest immediate reward (ties: the lower action index),
   every child stepped on a copy of its parent's simulator; the children are ranked by the reward
   summed along their path (with the default potential reward that is ``Phi(end) - Phi(start)``,
   whatever the order: the overlap with the target plus its ``S_com``) and the best ``width`` kept
   (ties: the lexicographically lower action sequence). A path ends when its episode does (no
   valid action, target covered, ``env.max_steps``) or after ``horizon`` bricks.
3. **The greedy path** from the same state is a candidate too, so the plan chosen -- the ended
   path of largest summed reward -- is never worse than the greedy agent's in the simulator.
4. **Following**: the plan's actions (its first ``commit``, with a receding horizon) are played
   in order while the real state is the one the plan expects and the action is valid there; a refused step (the lazy stability mode found the brick
   would not stand) or any other deviation makes the agent plan again from the real state, with
   the actions the real mask rules out left out of the first step.

Everything is deterministic: the same state gives the same plan. Cost: about ``width * branch``
simulated steps and environment copies per brick of the plan.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .base import NoValidAction

__all__ = ["SearchAgent"]


@dataclass(eq=False)
class _Path:
    env: Any
    actions: list[int] = field(default_factory=list)
    value: float = 0.0
    done: bool = False

    def key(self) -> tuple:
        return (-self.value, self.actions)


def _top(env, k: int, allowed: np.ndarray | None = None) -> list[tuple[int, float]]:
    """The ``k`` valid actions of largest reward (ties: lower index), as (action, reward)."""
    actions, rewards = env.candidate_rewards()
    if allowed is not None:
        keep = allowed[actions]
        actions, rewards = actions[keep], rewards[keep]
    order = np.lexsort((actions, -rewards))[:k]
    return [(int(actions[i]), float(rewards[i])) for i in order]


def _step(path: _Path, action: int, horizon: int | None) -> _Path:
    env = copy.deepcopy(path.env)
    _, reward, terminated, truncated, _ = env.step(action)
    actions = [*path.actions, action]
    done = bool(terminated or truncated) or (horizon is not None and len(actions) >= horizon)
    return _Path(env, actions, path.value + float(reward), done)


class SearchAgent:
    """Beam search over whole episodes (module docstring): ``width`` paths kept, ``branch``
    children each, at most ``horizon`` bricks per plan (None: to the episode's end), of which the
    first ``commit`` are played before the agent plans again (None: all of them). The defaults,
    a receding horizon of 6 bricks replanned every 3, were as good as whole-episode plans on the
    chair's tight inventories (tests/agents/test_search.py) and end within a completion's time
    limit where whole-episode plans of 40 bricks did not."""

    name = "search"

    def __init__(self, width: int = 4, branch: int = 4, horizon: int | None = 6, commit: int | None = 3) -> None:
        for what, v in (("width", width), ("branch", branch)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"agent.{what} must be a positive integer, got {v!r}")
        for what, v in (("horizon", horizon), ("commit", commit)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise ValueError(f"agent.{what} must be a positive integer or null, got {v!r}")
        self.width, self.branch, self.horizon, self.commit = width, branch, horizon, commit
        self._plan: list[int] = []
        self._at = -1
        self.plans = 0
        """How many plans were made (one per episode unless the real environment deviated)."""

    def reset(self, seed: int | None = None) -> None:
        self._plan, self._at = [], -1

    def act(self, obs: Any, mask: np.ndarray, env: Any) -> int:
        mask = np.asarray(mask, dtype=bool)
        if not (self._plan and self._at == len(env.assembly) and mask[self._plan[0]]):
            self._plan = self.plan(env, mask)[: self.commit]  # (None: the whole plan)
            self.plans += 1
        if not self._plan:
            raise NoValidAction("no valid action: the episode is over")
        action = self._plan.pop(0)
        self._at = len(env.assembly) + 1
        return action

    # ------------------------------------------------------------------ planning
    def simulator(self, env):
        """A copy of ``env``'s current state to plan in (stability mode ``off``)."""
        from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask

        cfg = dataclasses.replace(env.config, stability="off", inventory=[int(v) for v in env.inventory],
                                  max_steps=max(1, env.config.max_steps - env.placed))
        task = CompletionTask(env.assembly.copy(), env.target, name=f"{env.task.name} (plan)")
        return AssemblyCompleteEnv(task, config=cfg)

    def plan(self, env, mask: np.ndarray) -> list[int]:
        """The actions of the best ended path from ``env``'s state (first step within ``mask``)."""
        root = _Path(self.simulator(env))
        ended = [self._greedy(root, mask)]
        beam, allowed = [root], mask
        while beam:
            children = []
            for path in beam:
                kids = [_step(path, action, self.horizon) for action, _ in _top(path.env, self.branch, allowed)]
                if not kids and path.actions:  # no valid action: the path's episode is over
                    ended.append(path)
                children += kids
            allowed = None
            children.sort(key=_Path.key)
            ended += [c for c in children if c.done]
            beam = [c for c in children if not c.done][: self.width]
            kept = {id(c) for c in beam}
            for c in children:
                if id(c) not in kept:
                    c.env = None  # (the copies are large: keep only the beam's)
        ended = [p for p in ended if p.actions]
        return min(ended, key=_Path.key).actions if ended else []

    def _greedy(self, root: _Path, mask: np.ndarray) -> _Path:
        """The greedy agent's path from the root (first step within ``mask``)."""
        env = copy.deepcopy(root.env)
        path = _Path(None, [], 0.0, True)
        allowed = mask
        while not (self.horizon is not None and len(path.actions) >= self.horizon):
            best = _top(env, 1, allowed)
            allowed = None
            if not best:
                break
            _, reward, terminated, truncated, _ = env.step(best[0][0])
            path.actions.append(best[0][0])
            path.value += float(reward)
            if terminated or truncated:
                break
        return path
