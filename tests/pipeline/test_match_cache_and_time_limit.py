"""The pipeline's match cache (same result as matching each time) and its wall-clock limit."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.library import find, load_library

from assemblycomplete.pipeline.complete import run_completion
from assemblycomplete.pipeline.complete_config import CompletionError
from assemblycomplete.pipeline.hydra_config import compose
from assemblycomplete.pipeline.match_cache import MatchCache, match_key
from assemblycomplete.pipeline.run import LOG_NAME, complete_and_write

CASE = "chair_tiny_no_backrest"
KEEP = ("chair_tiny", "stool_small")  # the library matched against (kept small for the test run)


def _cfg(*extra: str):
    inp = find(CASE).path
    return compose(["experiment=complete", f"complete.input='{inp}'", "env.stability=off", "complete.log=false",
                    "complete.jobs=1", *extra])


def _exclude() -> str:
    names = [o.name for o in load_library() if o.name not in KEEP]
    return "complete.exclude=[" + ",".join(names) + "]"


def _same(a, b) -> None:
    assert (a.reference.name, a.reference.category, a.reference.source) == \
           (b.reference.name, b.reference.category, b.reference.source)
    assert a.reference.s_com == b.reference.s_com
    assert np.array_equal(a.reference.transform, b.reference.transform)
    assert a.reference.ranking == b.reference.ranking
    assert np.array_equal(a.target, b.target)
    for k in ("initial_s_com", "final_s_com", "iou", "truth_s_com", "bricks_added"):
        assert a.metrics[k] == b.metrics[k], k


@pytest.mark.parametrize("source", ["reference", "match"])
def test_a_cached_match_is_the_match(tmp_path, source):
    pick = ["complete.reference=chair_tiny"] if source == "reference" else [_exclude()]
    fresh = run_completion(_cfg(*pick))
    cache = f"complete.match_cache='{tmp_path / 'mc'}'"
    first = run_completion(_cfg(*pick, cache))
    again = run_completion(_cfg(*pick, cache))
    assert not fresh.reference.cached and not first.reference.cached and again.reference.cached
    assert again.metrics["match_cached"] and not first.metrics["match_cached"]
    _same(fresh, first)
    _same(fresh, again)
    assert fresh.reference.source == ("library" if source == "reference" else "match")
    # a hit is charged the seconds the match took when it was computed, not the lookup
    assert again.seconds["match"] == first.seconds["match"] > 0
    assert again.seconds["total"] >= again.seconds["match"]
    assert len(list((tmp_path / "mc").glob("*.npz"))) == 1


def test_the_key_follows_what_the_match_depends_on(tmp_path):
    q = np.zeros((4, 4, 4), bool)
    q[1, 1, 0] = True
    base = dict(matcher={"ranking": "partial"}, library={"include_incomplete": False}, objects=["a:1", "b:2"])
    k = match_key(q, **base)
    assert k == match_key(q.copy(), **base)
    q2 = q.copy()
    q2[2, 2, 0] = True
    assert match_key(q2, **base) != k
    assert match_key(q, **{**base, "matcher": {"ranking": "s_com"}}) != k
    assert match_key(q, **{**base, "objects": ["a:1", "b:3"]}) != k  # a rebuilt library file
    assert match_key(q, **base, exclude=["a"]) != k
    assert match_key(q, **base, reference="a") != k
    cache = MatchCache(tmp_path)
    assert cache.get(k) is None
    target = np.zeros((5, 6, 7), bool)
    target[1:3, 2, 4] = True
    cache.put(k, {"name": "a", "seconds": 1.5}, target)
    rec, back = cache.get(k)
    assert rec == {"name": "a", "seconds": 1.5} and back.shape == target.shape and np.array_equal(back, target)


def test_a_run_past_its_time_limit_is_timed_out(tmp_path):
    cfg = _cfg("complete.reference=chair_tiny", "complete.time_limit=0.001", f"complete.out='{tmp_path / 'out'}'",
               "complete.log=true")
    result, outputs = complete_and_write(cfg, tmp_path / "out")
    m = result.metrics
    assert m["timed_out"] and m["time_limit"] == 0.001 and not m["terminated"] and not m["truncated"]
    assert result.bricks_added == 0 and len(result.final) == len(result.input)
    assert "completed.ldr" in outputs and LOG_NAME not in outputs  # stopped before its first state
    ok = run_completion(_cfg("complete.reference=chair_tiny", "complete.time_limit=600"))
    assert not ok.metrics["timed_out"] and ok.metrics["terminated"] and ok.bricks_added > 0


@pytest.mark.parametrize("value", ["0", "-3", "abc", "inf"])
def test_a_bad_time_limit_is_refused(value):
    with pytest.raises(CompletionError, match="complete.time_limit"):
        run_completion(_cfg("complete.reference=chair_tiny", f"complete.time_limit={value}"))


def test_an_episode_cut_by_the_limit_keeps_its_steps_in_the_result_and_the_log(tmp_path, monkeypatch):
    import time

    from assemblycomplete.agents import baselines
    from assemblycomplete.evaluation.episode_log import read_episode

    act = baselines.RandomAgent.act

    def slow(self, obs, mask, env=None):
        time.sleep(0.4)
        return act(self, obs, mask, env)

    monkeypatch.setattr(baselines.RandomAgent, "act", slow)
    obj = find(CASE)
    out = tmp_path / "out"
    cfg = compose(["experiment=complete", f"complete.input='{obj.path}'", f"complete.target='{obj.truth_path}'",
                   "env.stability=off", "agent=random", "complete.time_limit=1.5", f"complete.out='{out}'"])
    result, outputs = complete_and_write(cfg, out)
    assert result.metrics["timed_out"] and 1 <= result.bricks_added <= 4
    assert [s.brick for s in result.episode.steps] == list(result.final.bricks[len(result.input):])
    log = read_episode(outputs[LOG_NAME])
    assert log.complete and len(log.steps) == result.bricks_added
    assert log.result["metrics"]["timed_out"] is True
    assert [(b.type, b.x, b.y, b.z, b.ori) for b in log.final_bricks] == \
           [(b.type, b.x, b.y, b.z, b.ori) for b in result.final]


def test_a_stage_run_before_in_the_process_is_read_back(monkeypatch):
    """The same input, target, environment, agent and seed: the stage's episode is read back (no
    environment opened), the same result and the seconds it took when it ran; a hook, another
    seed or another environment option runs it again."""
    from assemblycomplete.env import AssemblyCompleteEnv

    from assemblycomplete.pipeline.stages import forget_episodes

    forget_episodes()
    opened = []

    class Counting(AssemblyCompleteEnv):
        def __init__(self, *args, **kwargs):
            opened.append(1)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr("assemblycomplete.env.AssemblyCompleteEnv", Counting)
    pick = ("complete.reference=chair_tiny",)
    first = run_completion(_cfg(*pick))
    n = len(opened)
    assert n >= 1
    again = run_completion(_cfg(*pick))
    assert len(opened) == n  # read back
    assert [b for b in again.final.bricks] == [b for b in first.final.bricks]
    assert again.metrics["bricks_added"] == first.metrics["bricks_added"] > 0
    assert again.seconds["episode"] == first.seconds["episode"] and again.seconds["target"] == first.seconds["target"]
    run_completion(_cfg(*pick), on_step=lambda env, rec: None)
    assert len(opened) == 2 * n  # a hook sees every step: run again
    run_completion(_cfg(*pick, "seed=1"))
    assert len(opened) == 3 * n
    run_completion(_cfg(*pick, "env.alpha=0.7"))
    assert len(opened) == 4 * n
    forget_episodes()
    run_completion(_cfg(*pick))
    assert len(opened) == 5 * n


def test_a_retrained_recognizer_is_another_matcher_for_the_cache(tmp_path):
    """The match cache keys on the recognizer's checkpoint digest, not its path: a checkpoint
    replaced in place is matched again, the same checkpoint is read back."""
    import shutil

    from assemblycomplete.inference.recognizer import DEFAULT_CHECKPOINT

    from assemblycomplete.pipeline.hydra_config import REPO

    ckpt = tmp_path / "recognizer.pt"
    shutil.copyfile(DEFAULT_CHECKPOINT, ckpt)
    extra = [_exclude(), f"complete.match_cache='{tmp_path / 'mc'}'", f"matcher.recognizer='{ckpt}'"]
    first = run_completion(_cfg(*extra))
    again = run_completion(_cfg(*extra))
    assert not first.reference.cached and again.reference.cached
    shutil.copyfile(REPO / "results" / "checkpoints" / "recognizer_folds" / "fold0.pt", ckpt)
    retrained = run_completion(_cfg(*extra))
    assert not retrained.reference.cached
