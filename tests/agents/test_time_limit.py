"""run_episode's wall-clock limit and the time_limit helper behind it."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from assemblycomplete.agents import GreedyAgent, RandomAgent, TimeLimitExceeded, run_episode, time_limit
from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask, EnvConfig
from assemblycomplete.geometry import Assembly, Brick


def slab_env(stability: str = "off") -> AssemblyCompleteEnv:
    """A 1x1 column under a 8x8 slab target: many bricks to place."""
    X, Y, Z = 10, 10, 4
    target = np.zeros((X, Y, Z), bool)
    target[4, 4, :2] = True
    target[1:9, 1:9, 2:4] = True
    init = Assembly((X, Y, Z), [Brick("1x1", 4, 4, z) for z in range(2)], name="column")
    return AssemblyCompleteEnv(CompletionTask(init, target, name="slab"), config=EnvConfig(grid_size=(X, Y, Z),
                                                                                           stability=stability))


class SlowAgent(RandomAgent):
    """A random agent that thinks for ``delay`` seconds per choice."""

    def __init__(self, delay: float) -> None:
        super().__init__(seed=0)
        self.delay = delay

    def act(self, obs, mask, env=None):
        time.sleep(self.delay)
        return super().act(obs, mask, env)


def _busy(seconds: float) -> None:
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        sum(range(1000))


def test_time_limit_interrupts_a_long_computation():
    t0 = time.perf_counter()
    with pytest.raises(TimeLimitExceeded):
        with time_limit(0.2):
            _busy(5.0)
    assert time.perf_counter() - t0 < 2.0


def test_time_limit_lets_a_short_block_finish_and_disarms():
    with time_limit(5.0) as limit:
        _busy(0.01)
        assert 0 < limit.remaining() <= 5.0 and not limit.expired()
    _busy(0.05)  # no stray alarm later
    with time_limit(None) as limit:
        assert limit.remaining() is None and not limit.expired()


def test_a_held_block_is_not_cut_and_raises_at_its_release():
    done = []
    with pytest.raises(TimeLimitExceeded):
        with time_limit(0.05) as limit:
            with limit.shielded():
                _busy(0.3)
                done.append(True)
    assert done == [True]


def test_zero_negative_and_off_main_thread():
    with pytest.raises(TimeLimitExceeded):
        with time_limit(0):
            pass
    with pytest.raises(ValueError, match="non-negative"):
        with time_limit(-1):
            pass
    seen = {}

    def worker():  # no SIGALRM here: the block is not interrupted, but the limit still expires
        with time_limit(0.05) as limit:
            _busy(0.2)
            seen["expired"] = limit.expired()

    t = threading.Thread(target=worker)
    t.start()
    t.join()
    assert seen == {"expired": True}


def test_run_episode_stops_at_the_limit_with_the_steps_it_took():
    env = slab_env()
    full = run_episode(env, SlowAgent(0.0), seed=0)
    assert full.terminated and not full.timed_out and full.time_limit is None and len(full.steps) >= 5
    res = run_episode(env, SlowAgent(0.1), seed=0, time_limit=0.35)
    assert res.timed_out and not res.terminated and not res.truncated and res.time_limit == 0.35
    assert 1 <= len(res.steps) < len(full.steps)
    assert res.seconds < 2.0
    # the steps are the record: every one of them is in the environment's structure, in order
    placed = env.assembly.bricks[env.n_given:]
    assert [s.brick for s in res.steps] == list(placed[: len(res.steps)])
    assert [s.index for s in res.steps] == list(range(len(res.steps)))


def test_on_step_is_never_cut():
    env = slab_env()
    seen = []

    def slow_hook(rec):
        _busy(0.3)  # longer than the limit: the record must still be complete
        seen.append(rec.index)

    res = run_episode(env, GreedyAgent(), seed=0, on_step=slow_hook, time_limit=0.1)
    assert res.timed_out
    assert seen == [s.index for s in res.steps] and len(seen) >= 1


def test_a_generous_limit_changes_nothing():
    a = run_episode(slab_env(), GreedyAgent(), seed=0)
    b = run_episode(slab_env(), GreedyAgent(), seed=0, time_limit=300)
    assert not b.timed_out and b.terminated
    assert [s.action for s in a.steps] == [s.action for s in b.steps]
