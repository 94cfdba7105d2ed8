"""``assemblycomplete bench complete`` (:func:`run_complete`): whole completions, end to end.

The greedy agent end to end on the tiny chair, the temple and the big chair with about half its
bricks removed, each with the stability mode ``off`` and ``lazy``, the target from aligning the
known reference (matching excluded; the full library match of the same input is timed once and
reported beside it). The tiny chair is also completed by the plain oracle episode (per-action
rules, ``S_com`` recomputed for every candidate): ``same_answer`` says both chose the same bricks.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

from .common import library_file, machine_load

CASES = (
    ("tiny_chair", "chair_tiny_no_backrest", "chair_tiny"),
    ("temple", "temple_paper_no_roof", "temple_paper"),
    ("big_chair", "chair_big_half", "chair_big"),
)
"""(key, library input, reference) of the end-to-end cases."""


def _case_config(inp: str, reference: str, stability: str):
    from assemblycomplete.pipeline.hydra_config import compose, quote

    return compose([
        f"complete.input={quote(inp)}", f"complete.reference={quote(reference)}", f"env.stability={stability}",
        "complete.log=false", "complete.progress=false", "complete.jobs=1",
    ])


def _case_figures(key: str, inp: str, reference: str, repeats: int, base) -> dict[str, Any]:
    """One case with the stability mode off and lazy, and the whole library matched against
    the same input once (what ``complete`` adds without ``--reference``)."""
    from assemblycomplete.library import load_library
    from hydra.utils import instantiate

    from assemblycomplete.pipeline.complete import run_completion

    out: dict[str, Any] = {}
    path = str(library_file(inp).path)
    for mode in ("off", "lazy"):
        runs, wall, cpu = [], [], []
        for _ in range(max(1, repeats)):
            t0, c0 = time.perf_counter(), time.process_time()
            runs.append(run_completion(_case_config(path, reference, mode)))
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        secs = [r.seconds["target"] + r.seconds["episode"] + r.seconds["stability"] for r in runs]
        r = runs[0]
        out[f"{key}_{mode}_seconds"] = statistics.median(secs)
        out[f"{key}_{mode}_total_seconds"] = statistics.median(wall)  # the whole run, alignment included
        out[f"{key}_{mode}_total_cpu_seconds"] = statistics.median(cpu)  # the same run's CPU time (every thread)
        out[f"{key}_{mode}_episode_seconds"] = statistics.median(x.seconds["episode"] for x in runs)
        out[f"{key}_{mode}_align_seconds"] = statistics.median(x.seconds["match"] for x in runs)
        out[f"{key}_{mode}_bricks_added"] = r.bricks_added
        out[f"{key}_{mode}_final_s_com"] = r.metrics["final_s_com"]
        out[f"{key}_{mode}_stable"] = bool(r.stability.stable)
        out[f"{key}_{mode}_refusals"] = int(r.episode.refusals)
    matcher = instantiate(base.matcher)
    matcher.n_jobs = 1
    query = library_file(inp).assembly
    t0 = time.perf_counter()
    best = matcher.match(query, load_library()).best
    out[f"{key}_match_seconds"] = time.perf_counter() - t0
    out[f"{key}_match_best"] = best.name
    out[f"{key}_input_bricks"] = len(query)
    return out


def _oracle_figures(base) -> dict[str, Any]:
    """The tiny chair completed by the env and by the plain oracle episode (rules per action,
    ``S_com`` recomputed): their times and whether they chose the same bricks."""
    from assemblycomplete.agents import GreedyAgent, run_episode
    from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask, EnvConfig
    from assemblycomplete.env.oracle import oracle_greedy_episode

    from assemblycomplete.pipeline.complete import run_completion

    r = run_completion(_case_config(str(library_file(CASES[0][1]).path), CASES[0][2], "off"))
    cfg = EnvConfig.from_any(dict(base.env), stability="off")
    task = CompletionTask(r.input, r.target)
    t0 = time.perf_counter()
    env = AssemblyCompleteEnv(task, config=cfg)
    fast = [s.action for s in run_episode(env, GreedyAgent()).steps]
    fast_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = oracle_greedy_episode(task, cfg)
    ref_s = time.perf_counter() - t0
    return {
        "tiny_chair_reference_episode_seconds": ref_s,
        "tiny_chair_fast_episode_seconds": fast_s,
        "tiny_chair_reference_ratio": ref_s / fast_s,
        "same_answer": fast == ref,
    }


def run_complete(repeats: int = 1, seed: int = 0) -> dict[str, Any]:
    """The figures of ``bench complete`` (see the module's docstring)."""
    from assemblycomplete.pipeline.hydra_config import compose

    out: dict[str, Any] = machine_load()  # before any work
    base = compose([])
    for key, inp, reference in CASES:
        out.update(_case_figures(key, inp, reference, repeats, base))
    out.update(_oracle_figures(base))
    out["targets"] = {
        "masks_ms": 20, "similarity_ms": 100, "big_chair_off_s": 60, "big_chair_lazy_s": 120, "tiny_chair_lazy_s": 2,
    }
    return out
