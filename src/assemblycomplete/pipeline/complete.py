"""The main job: infer what an incomplete structure was meant to be, complete it, prove it.

``run_completion(cfg)`` is the one composition of the packages that both the command line
(``assemblycomplete complete``) and ``experiments/complete.py`` call. It is orchestration
only, in named steps:

1. :func:`_settings`: the config checked, the input file, the time limit, the env's config;
   then the agent (:func:`.complete_config.make_agent`: a bad agent option or a missing
   checkpoint fails before any work);
2. :func:`_load`: the input (and its ground truth) on the workspace (:mod:`.workspace`);
3. :func:`_match`: the target (:func:`.target.resolve_target`: the best library match by
   default, one named library object aligned, or a target model in the input's frame);
4. :func:`.target_plan.plan_target`: what is built towards (the matched instance or its
   generator fitted to the input) and in which stages (the evidence first);
5. :func:`_run_stages`: per stage, :func:`_open_env` (the completion task and the environment's
   first state) and :func:`_run_agent` (the episode with the configured agent, to its end or
   until ``complete.time_limit`` seconds have passed since the run began: the case is then
   ``timed_out`` and its result is what was built by then), each stage from what the one
   before built; the episodes merged into one (:mod:`.stages`);
6. :func:`_analyse`: the result's and the input's stability (the StableLego force model,
   one-shot);
7. :func:`_measure`: the episode's metrics
   (:func:`assemblycomplete.evaluation.metrics.episode_metrics`) and the seconds per stage;

and returns a :class:`CompletionResult`; :func:`.outputs.write_outputs` writes the files.

Every option is a Hydra config value (``conf/config.yaml``: ``complete``, ``env``, ``agent``,
``matcher``).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.evaluation.log_records import brick_record
from assemblycomplete.evaluation.metrics import episode_metrics, verdict
from assemblycomplete.geometry import Assembly
from omegaconf import DictConfig

from .budget import analysed, ended_by, grace
from .complete_config import CompletionError, as_dict, ldraw_library, make_agent, time_limit
from .repair import Repair, complete_with_repair, repair_enabled, repair_limits
from .target import Reference, alternatives_summary, resolve_target
from .target_plan import TargetPlan, plan_target
from .workspace import load_input, load_model, move, place_input, truth_from_metadata

__all__ = ["CompletionResult", "run_completion"]


@dataclass
class CompletionResult:
    input_file: str
    input: Assembly
    """The input on the workspace."""
    offset: tuple[int, int, int]
    """How the input was moved onto the workspace."""
    reference: Reference
    target: np.ndarray
    truth: Assembly | None
    final: Assembly
    episode: Any
    """The :class:`~assemblycomplete.agents.EpisodeResult` (steps, terminated, truncated)."""
    agent: str
    stability_mode: str
    metrics: dict[str, Any]
    stability: Any
    """The one-shot :class:`~assemblycomplete.geometry.stability.StabilityResult` of the final model."""
    input_stability: Any
    seconds: dict[str, float]
    config: dict[str, Any] = field(default_factory=dict)
    plan: TargetPlan | None = None
    """What the target is and the stages the episode ran through (:mod:`.target_plan`)."""
    repair: Repair | None = None
    """What the repair of an input that does not stand did (:mod:`.repair`; None: the input stands,
    or repair is off)."""
    inventory: Any = None
    """The colours of ``final``'s bricks, the inventory's stock left and the shortfall
    (:class:`.inventory.InventoryReport`)."""

    @property
    def colours(self) -> list[int]:
        """The LDraw colour of every brick of ``final`` (:mod:`.inventory`)."""
        return self.inventory.colouring.colours

    @property
    def bricks_given(self) -> int:
        return len(self.input)

    @property
    def removed(self) -> list:
        """The input's bricks taken off: by the repair before the completion, then by the
        episode's removal actions (``env.removal``), in that order ([] without either)."""
        return ([] if self.repair is None else list(self.repair.removed)) + episode_removals(self.episode, self.input)

    @property
    def put_back(self) -> list:
        """Of those, the ones put back (the last bricks of ``final``)."""
        return [] if self.repair is None else list(self.repair.put_back)

    @property
    def bricks_kept(self) -> int:
        """The input's bricks that stayed in place: the first bricks of ``final``."""
        return len(self.input) - len(self.removed)

    @property
    def bricks_added(self) -> int:
        return len(self.final) - self.bricks_kept - len(self.put_back)

    def summary(self, outputs: dict[str, str] | None = None) -> dict[str, Any]:
        """What ``complete --json`` prints."""
        m = self.metrics
        return {
            "reference": self.reference.name,
            "target_source": m.get("target_source"),
            "fitted": None if not m.get("fit") else m["fit"].get("changed"),
            "initial_s_com": m["initial_s_com"],
            "final_s_com": m["final_s_com"],
            "iou": m["iou"],
            "bricks_given": self.bricks_given,
            "bricks_added": self.bricks_added,
            "stable": verdict(self.stability),
            "max_score": float(self.stability.max_score),
            "input_stable": verdict(self.input_stability),
            "repair": None if self.repair is None else {
                "method": self.repair.method, "repaired": self.repair.repaired, "removed": len(self.removed),
                "put_back": len(self.put_back)},
            "timed_out": bool(m.get("timed_out", False)),
            "ended": m.get("ended"), "time_limit": m.get("time_limit"),
            "inventory": _inventory_summary(m.get("inventory")),
            "seconds": dict(self.seconds),
            "outputs": dict(outputs or {}),
            **alternatives_summary(self.reference, self.config.get("complete") or {}, m.get("alternatives")),
        }


def _inventory_summary(inv: dict[str, Any] | None) -> dict[str, Any] | None:
    """The ``--json`` summary's part of ``metrics.json``'s ``inventory`` (None: no inventory file)."""
    if not inv:
        return None
    keep = {k: inv[k] for k in ("file", "counts", "left", "shortfall", "shortfall_bricks")}
    return {**keep, "unusable": [f"{u['part']} x{u['count']} (line {u['line']})" for u in inv["unusable"]]}


@dataclass
class _Clock:
    """The run's time: the limit (None: none) covers the match as charged (a match read from the
    cache is charged what it took when computed, not the lookup), the set-up and the episode,
    not the caller's ``on_start`` hook (opening a log)."""

    limit: float | None
    start: float = field(default_factory=time.perf_counter)
    charge: float = 0.0
    hooks_s: float = 0.0

    def used(self) -> float:
        return time.perf_counter() - self.start + self.charge - self.hooks_s

    def left(self) -> float | None:
        """Of the time limit, for the set-up and the episode."""
        return None if self.limit is None else max(0.0, self.limit - self.used())

    def remaining(self) -> float | None:
        """For the final analyses: the limit's rest and its grace (docs/completion.md)."""
        return None if self.limit is None else self.limit + grace(self.limit) - self.used()

    def total(self) -> float:
        return time.perf_counter() - self.start + self.charge


def _agent_name(agent) -> str:
    return getattr(agent, "name", type(agent).__name__)


def _settings(cfg: DictConfig, clock: _Clock):
    """The config checked (the command line has checked it already; experiments/ have not),
    the input file, the time limit (into ``clock``) and the env's config."""
    from assemblycomplete.env import EnvConfig

    from .config_checks import check_config

    check_config(cfg, "complete")
    cc = cfg.complete
    if not cc.get("input"):
        raise CompletionError("no input model given (complete.input)")
    clock.limit = time_limit(cc)
    try:
        env_cfg = EnvConfig.from_any(as_dict(cfg.env))
    except (TypeError, ValueError) as exc:
        raise CompletionError(f"config: {exc}") from None
    return str(cc.input), env_cfg


def _load(cfg: DictConfig, input_file: str, grid) -> tuple[Assembly, tuple[int, int, int], Assembly | None]:
    """The input on the workspace, how it was moved there, and its ground truth: a given file,
    else the input's own metadata (library incomplete variants), else None."""
    cc = cfg.complete
    raw, declared = load_input(input_file, ldraw_library=ldraw_library(cc))
    query, offset = place_input(raw, grid, file=input_file, keep=declared)
    truth = None
    if cc.get("truth"):
        truth = move(load_model(str(cc.truth), ldraw_library=ldraw_library(cc)), offset, grid, file=str(cc.truth),
                     what="ground truth")
    else:
        recorded = truth_from_metadata(raw, file=input_file)
        if recorded is not None:
            truth = move(recorded, offset, grid, file=input_file, what="ground truth")
    return query, offset, truth


def _match(cfg: DictConfig, query: Assembly, offset, input_file: str, clock: _Clock) -> tuple[Reference, np.ndarray, float]:
    """The target and where it came from (:func:`.target.resolve_target`), and the seconds the
    match is charged (into ``clock``)."""
    from assemblycomplete.inference.pointcloud import InferenceError

    t_match = time.perf_counter()
    try:
        reference, target, match_s = resolve_target(cfg, query, offset, input_file)
    except InferenceError as exc:  # (too few voxels to register, ...): about the input file
        raise exc.located(file=input_file) from None
    clock.charge = match_s - (time.perf_counter() - t_match)
    if not target.any():
        raise CompletionError("the target is empty: nothing to complete towards", file=input_file)
    return reference, target, match_s


def _open_env(query: Assembly, target: np.ndarray, truth: Assembly | None, input_file: str, env_cfg, clock: _Clock):
    """The completion task and its environment (None: the time limit passed while the first
    state's masks were computed, e.g. the exact stability mode's on a large structure), and
    the seconds that took."""
    from assemblycomplete.agents import TimeLimitExceeded
    from assemblycomplete.agents import time_limit as agent_time_limit
    from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask
    from assemblycomplete.geometry.stability.highs import SolveTimeLimit, solve_deadline

    t0 = time.perf_counter()
    task = CompletionTask(query, target, name=Path(input_file).stem,
                          truth=truth.occupancy.copy() if truth is not None else None)
    env = None
    try:
        with agent_time_limit(clock.left()), solve_deadline(clock.left()):  # (an LP solve: the solver's own limit)
            env = AssemblyCompleteEnv(task, config=env_cfg)
    except (TimeLimitExceeded, SolveTimeLimit):
        pass
    return task, env, time.perf_counter() - t0


def _run_agent(cfg: DictConfig, env, agent, start: Assembly, clock: _Clock, on_step, progress):
    """The episode (a timed-out one when there is no environment), the final structure and the
    seconds the episode took."""
    from assemblycomplete.agents import EpisodeResult, run_episode

    def step_hook(rec) -> None:
        if on_step is not None:
            on_step(env, rec)
        if progress is not None:
            progress(rec)

    t0 = time.perf_counter()
    if env is not None:
        episode = run_episode(env, agent, seed=int(cfg.get("seed", 0)), on_step=step_hook, time_limit=clock.left())
    else:
        episode = EpisodeResult(timed_out=True, time_limit=0.0)
    episode_s = time.perf_counter() - t0
    if episode.timed_out:  # the steps are the record (a step cut by the limit is not among them)
        final = start.copy()
        for rec in episode.steps:
            final.add(rec.brick)
    else:
        final = env.assembly.copy()
    return episode, final, episode_s


def _run_stages(cfg: DictConfig, plan: TargetPlan, query: Assembly, truth: Assembly | None, input_file: str,
                env_cfg, agent, clock: _Clock, hooks) -> tuple[Any, Assembly, Any, float, float, list[dict]]:
    """The episode towards each of the plan's stage targets in turn, each stage starting from
    what the one before built (:mod:`.target_plan`); the episodes merged into one
    (:func:`.stages.merge_episodes`), the final structure, the last stage's task (None if it was
    read back: a stage that ran before in this process, without hooks, :func:`.stages.kept_episode`), the seconds of
    the set-ups and of the episodes, and a record per stage."""
    from assemblycomplete.env.config import inventory_counts

    from .inventory import stage_inventory
    from .stages import episode_key, keep_episode, kept_episode, merge_episodes

    on_start, on_step, progress = hooks
    recall = on_start is None and on_step is None and progress is None  # (a hook sees every step: run them)
    current, episodes, records, setup_s, episode_s, task = query, [], [], 0.0, 0.0, None
    counts = inventory_counts(env_cfg.inventory)
    for i, stage_target in enumerate(plan.stages):  # each stage with the bricks the ones before left
        stage_cfg = dataclasses.replace(env_cfg, inventory=stage_inventory(counts, current, query))
        if plan.stage_names[i] == "evidence":  # only bricks wholly on agreed cells (the boundary rule at 0)
            stage_cfg = dataclasses.replace(stage_cfg, tol=min(env_cfg.tol, plan.evidence_tol))
        key = episode_key(current, stage_target, stage_cfg, as_dict(cfg.agent), int(cfg.get("seed", 0))) \
            if recall else None
        hit = kept_episode(key) if key is not None else None
        if hit is not None:  # this stage ran before in this process (another option of the same input)
            episode, final, s_setup, s = hit
            setup_s += s_setup
        else:
            task, env, s_setup = _open_env(current, stage_target, truth, input_file, stage_cfg, clock)
            setup_s += s_setup
            if i == 0 and on_start is not None and env is not None:
                t0 = time.perf_counter()
                on_start(env, task)
                clock.hooks_s = time.perf_counter() - t0
            episode, final, s = _run_agent(cfg, env, agent, current, clock, on_step, progress)
            if key is not None:
                keep_episode(key, episode, final, s_setup, s)
        episode_s += s
        episodes.append(episode)
        records.append({"stage": plan.stage_names[i], "target_cells": int(stage_target.sum()),
                        "bricks_added": len(final) - len(current)})
        current = final
        if episode.timed_out:
            break
    current.name = f"{query.name or Path(input_file).stem} completed"
    return merge_episodes(episodes), current, task, setup_s, episode_s, records


def episode_removals(episode, given: Assembly) -> list:
    """The bricks of ``given`` (the input) the episode's removal actions took off
    (``env.removal``), in step order (a later stage may take off a brick an earlier one placed:
    not the input's, so not listed)."""
    poses = {b.pose() for b in given}
    return [s.brick for s in episode.steps if getattr(s, "kind", "place") == "remove" and s.brick.pose() in poses]


def _analyse(final: Assembly, query: Assembly, rule: str, clock: _Clock, input_stability=None):
    """The one-shot stability analyses of the result and of the input (within the limit's rest
    and its grace; the input's unless given), and the seconds the result's took."""
    t0 = time.perf_counter()
    stability = analysed(final, rule, clock.remaining, clock.limit)
    stability_s = time.perf_counter() - t0
    if input_stability is None:
        input_stability = analysed(query, rule, clock.remaining, clock.limit)
    return stability, input_stability, stability_s


def _measure(query: Assembly, target: np.ndarray, truth: Assembly | None, final: Assembly, episode,
             reference: Reference, agent, env_cfg, analyses, clock: _Clock, ended: str,
             repair: Repair | None = None) -> dict[str, Any]:
    """The episode's metrics (:func:`assemblycomplete.evaluation.metrics.episode_metrics`)."""
    stability, input_stability = analyses
    taken = ([] if repair is None else list(repair.removed)) + episode_removals(episode, query)
    moved = {} if repair is None and not taken else {
        "taken_off": taken, "put_back": 0 if repair is None else len(repair.put_back)}
    return episode_metrics(
        final, target, query, None if truth is None else truth.occupancy, alpha=env_cfg.alpha, beta=env_cfg.beta,
        steps=episode.steps, reference=reference, episode=episode, stability=stability,
        input_stability=input_stability, agent=_agent_name(agent), stability_mode=env_cfg.stability,
        time_limit=clock.limit, ended=ended, **moved,
    )


def run_completion(
    cfg: DictConfig,
    *,
    on_step: Callable[[Any, Any], None] | None = None,
    on_start: Callable[[dict[str, Any]], None] | None = None,
    progress: Callable[[Any], None] | None = None,
) -> CompletionResult:
    """Complete ``cfg.complete.input`` (see the module docstring).

    ``on_start(info)`` is called once the environment is ready (``info``: the episode record
    of the run, for logs); ``on_step(env, step_record)`` after every placed brick; both may
    be None."""
    from .inventory import configured_inventory

    clock = _Clock(None)
    input_file, env_cfg = _settings(cfg, clock)
    inventory = configured_inventory(cfg.complete)  # before any work: an unreadable file fails at once
    unlimited_cfg = env_cfg
    if inventory is not None:  # the file's counts per type replace env.inventory
        env_cfg = dataclasses.replace(env_cfg, inventory=inventory.counts())
    agent = make_agent(cfg)  # before the match: a bad agent option or a missing checkpoint fails at once
    query, offset, truth = _load(cfg, input_file, env_cfg.grid_size)
    reference, target, match_s = _match(cfg, query, offset, input_file, clock)
    t0 = time.perf_counter()
    plan = plan_target(cfg, query, reference, target)
    plan_s = time.perf_counter() - t0

    def stages_from(start: Assembly, hooks, removed, stages_cfg=env_cfg) -> tuple:
        def started(env, task) -> None:
            hooks[0]({"env": env, "reference": reference, "task": task, "offset": offset,
                      "agent": _agent_name(agent), "removed": list(removed)})

        return _run_stages(cfg, plan, start, truth, input_file, stages_cfg, agent, clock,
                           (started if hooks[0] is not None else None, hooks[1], hooks[2]))

    outcome, input_stability, repair = complete_with_repair(
        query, stages_from, (on_start, on_step, progress), env_cfg.stability_rule, clock, repair_enabled(cfg),
        repair_limits(cfg))
    episode, final, task, target_s, episode_s, stages = outcome
    target = plan.target
    ended = ended_by(episode, target, final.occupancy)
    # bricks_given: the first bricks are the input's that stayed (what `assemblycomplete instructions` starts from)
    taken = ([] if repair is None else list(repair.removed)) + episode_removals(episode, query)
    final.metadata = {"completed_from": input_file, "reference": reference.name, "bricks_given": len(query) - len(taken)}
    stability, input_stability, stability_s = _analyse(final, query, env_cfg.stability_rule, clock, input_stability)
    if repair is not None:
        repair.repaired = verdict(stability) is True
    if taken:
        final.metadata.update(bricks_taken_off=[brick_record(b) for b in taken],
                              bricks_put_back=0 if repair is None else len(repair.put_back))
    metrics = _measure(query, target, truth, final, episode, reference, agent, env_cfg, (stability, input_stability),
                       clock, ended, repair)
    metrics.update(plan.metrics(stages))
    metrics["repair"] = None if repair is None else repair.summary()
    colours = _colours(cfg, (query, repair, episode, final), stages_from, (env_cfg, unlimited_cfg), inventory)
    metrics.update(colours.metrics(final))
    seconds = {"match": match_s, "fit": plan_s, "target": target_s, "episode": episode_s, "stability": stability_s,
               "total": clock.total()}
    return CompletionResult(
        input_file=input_file, input=query, offset=offset, reference=reference, target=target, truth=truth,
        final=final, episode=episode, agent=metrics["agent"], stability_mode=env_cfg.stability, metrics=metrics,
        stability=stability, input_stability=input_stability, seconds=seconds, config=as_dict(cfg), plan=plan,
        repair=repair, inventory=colours,
    )


def _colours(cfg: DictConfig, run: tuple, stages_from, env_cfgs, inventory):
    """The colours of ``final`` and, with an inventory, its shortfall (:func:`.inventory.report`):
    when a brick type ran out, the completion is run again without the inventory's limit (the
    same plan, agent and start: the input less what a repair took off) and what it uses beyond
    the stock is the shortfall. ``run``: the input, the repair (or None), the episode and the
    result; ``stages_from``: :func:`run_completion`'s staged completion from a start."""
    from assemblycomplete.env.config import inventory_counts
    from assemblycomplete.geometry.stability.removal import without

    from .inventory import Given, given_colours, ran_out, report

    query, repair, episode, final = run
    env_cfg, unlimited_cfg = env_cfgs
    aside = [] if repair is None else list(repair.removed)
    back = 0 if repair is None else len(repair.put_back)
    given = Given(list(query.bricks), given_colours(str(cfg.complete.input), query, ldraw_library=ldraw_library(cfg.complete)),
                  aside, back)
    poses = {b.pose() for b in aside}
    start = without(query, [i for i, b in enumerate(query) if b.pose() in poses])
    unlimited = None  # (the bricks put back are the input's: not the stock's)
    if inventory is not None and ran_out(inventory_counts(env_cfg.inventory), final.bricks[:len(final) - back], start):
        u_episode, u_final = stages_from(start, (None, None, None), tuple(aside), unlimited_cfg)[:2]
        unlimited = (u_final, episode_removals(u_episode, start))
    return report(final, given, episode_removals(episode, query), inventory, unlimited)
