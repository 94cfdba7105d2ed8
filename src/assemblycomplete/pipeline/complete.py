"""The main job: infer what an incomplete structure was meant to be, complete it, prove it.

``run_completion(cfg)`` is the one composition of the packages that both the command line
(``assemblycomplete complete``) and ``experiments/complete.py`` call:

1. load the input and put it on the workspace (:mod:`.workspace`);
2. the target: match the input against the object library (default), or align one named
   library object (``complete.reference``), or take a target model in the input's frame
   (``complete.target``);
3. run the completion environment with the configured agent to the end of the episode (or
   until ``complete.time_limit`` seconds have passed since the run began: the case is then
   ``timed_out`` and its result is what was built by then);
4. analyse the result's stability (the StableLego force model, one-shot);
5. return a :class:`CompletionResult`; :func:`.outputs.write_outputs` writes the files.

Every option is a Hydra config value (``conf/config.yaml``: ``complete``, ``env``, ``agent``,
``matcher``). ``complete.match_cache`` (a directory, :mod:`.match_cache`) lets the jobs of a
sweep share one match per input.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.geometry import Assembly
from assemblycomplete.geometry.errors import AssemblyError
from assemblycomplete.geometry.processes import available_cpus, cap_jobs
from omegaconf import DictConfig, OmegaConf

from .budget import analysed, ended_by, grace, verdict
from .workspace import load_input, load_model, move, place_input, truth_from_metadata


class CompletionError(AssemblyError):
    """A completion request that cannot be carried out (names the file or the value)."""


@dataclass
class Reference:
    name: str
    category: str | None
    source: str
    """``match`` (best of the library), ``library`` (the named object, aligned) or ``file``."""
    transform: np.ndarray | None
    """4x4 from the reference's own voxel coordinates to the workspace (None for a target file)."""
    s_com: float | None = None
    """``S_com`` of the input to the aligned reference, as the matcher scored it."""
    ranking: list[dict] | None = None
    """The matcher's ranking (best first), when the library was matched."""
    cached: bool = False
    """Read from ``complete.match_cache`` (computed by an earlier run with the same key)."""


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

    @property
    def bricks_given(self) -> int:
        return len(self.input)

    @property
    def bricks_added(self) -> int:
        return len(self.final) - len(self.input)

    def summary(self, outputs: dict[str, str] | None = None) -> dict[str, Any]:
        """What ``complete --json`` prints."""
        m = self.metrics
        return {
            "reference": self.reference.name,
            "initial_s_com": m["initial_s_com"],
            "final_s_com": m["final_s_com"],
            "iou": m["iou"],
            "bricks_given": self.bricks_given,
            "bricks_added": self.bricks_added,
            "stable": verdict(self.stability),
            "max_score": float(self.stability.max_score),
            "input_stable": verdict(self.input_stability),
            "timed_out": bool(m.get("timed_out", False)),
            "ended": m.get("ended"),
            "time_limit": m.get("time_limit"),
            "seconds": dict(self.seconds),
            "outputs": dict(outputs or {}),
        }


def _instantiate(node, what: str, **kwargs):
    """``hydra.utils.instantiate``; a config value the target refuses (a ``ValueError`` or
    ``TypeError``, e.g. ``seed=abc``) is a :class:`CompletionError` naming ``what``."""
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate

    try:
        return instantiate(node, **kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__ or exc
        if isinstance(cause, (ValueError, TypeError)):
            raise CompletionError(f"{what}: {cause}") from None
        raise


def make_agent(cfg: DictConfig):
    """The agent of ``cfg.agent``; a missing or unusable PPO checkpoint is a :class:`CompletionError`."""
    from hydra.errors import InstantiationException

    from .hydra_config import repo_path

    kwargs = {}
    if cfg.agent.get("checkpoint"):
        kwargs["checkpoint"] = str(repo_path(cfg.agent.checkpoint))
    try:
        return _instantiate(cfg.agent, "agent", **kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__ or exc
        if isinstance(cause, FileNotFoundError):
            raise CompletionError(
                f"{cause.filename}: no such checkpoint (train one with `assemblycomplete train`, or set agent.checkpoint)"
            ) from None
        raise


def _as_dict(cfg) -> dict[str, Any]:
    if isinstance(cfg, DictConfig):
        return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]
    return dict(cfg)


def resolve_target(cfg: DictConfig, query: Assembly, offset, input_file: str) -> tuple[Reference, np.ndarray, float]:
    """The target grid on the workspace and where it came from; seconds spent matching (for a
    match read from ``complete.match_cache``: the seconds it took when it was computed)."""
    cc = cfg.complete
    grid = tuple(query.grid_size)
    if cc.get("target") and cc.get("reference"):
        raise CompletionError("give either a target model or a library reference, not both")
    t0 = time.perf_counter()
    if cc.get("target"):
        path = str(cc.target)
        model = move(load_model(path, ldraw_library=_library(cc)), offset, grid, file=path, what="target")
        target = model.occupancy.copy()
        if not (target & query.occupancy).any():
            raise CompletionError(
                f"the target does not overlap the input {input_file} (both are taken in the input file's frame)",
                file=path,
            )
        ref = Reference(model.name or Path(path).stem, model.category, "file", None)
        return ref, target, 0.0
    matcher = _instantiate(cfg.matcher, "matcher")
    jobs = cc.get("jobs")
    matcher.n_jobs = cap_jobs(int(jobs), "complete.jobs") if jobs is not None else min(8, available_cpus())
    if cc.get("reference"):
        from assemblycomplete.inference.library import find

        name = str(cc.reference)
        try:
            obj = find(name)
        except KeyError as exc:
            raise CompletionError(f"--reference {name}: {exc.args[0]}") from None
        objects: list[Any] = [obj]

        def compute() -> tuple[Reference, np.ndarray, float]:
            alignment = matcher.aligner.align(
                obj.assembly, query.occupancy, name=obj.name, category=obj.category,
                partial=matcher.partial,
            )
            seconds = time.perf_counter() - t0
            ref = Reference(obj.name, obj.category, "library", np.asarray(alignment.transform), float(alignment.s_com))
            return ref, np.asarray(alignment.target, dtype=bool), seconds
    else:
        library = list(_instantiate(cfg.library, "library"))
        exclude = [str(v) for v in (cc.get("exclude") or [])]
        skip = set(exclude)
        objects = [o for o in library if getattr(o, "name", None) not in skip]

        def compute() -> tuple[Reference, np.ndarray, float]:
            result = matcher.match(query, library, exclude=exclude)
            seconds = time.perf_counter() - t0
            best = result.best
            ranking = [a.summary() for a in result.ranking]
            ref = Reference(str(best.name), best.category, "match", np.asarray(best.transform), float(best.s_com),
                            ranking)
            return ref, np.asarray(best.target, dtype=bool), seconds

    if not cc.get("match_cache"):
        return compute()
    return _cached_match(cfg, query, objects, compute)


def _cached_match(cfg: DictConfig, query: Assembly, objects: list[Any], compute) -> tuple[Reference, np.ndarray, float]:
    """``compute()``'s match through the cache in ``complete.match_cache`` (:mod:`.match_cache`)."""
    from .match_cache import MatchCache, match_key, object_digest

    cc = cfg.complete
    cache = MatchCache(str(cc.match_cache))
    key = match_key(
        query.occupancy, _as_dict(cfg.matcher), None if cc.get("reference") else _as_dict(cfg.library),
        [object_digest(o) for o in objects], exclude=[str(v) for v in (cc.get("exclude") or [])],
        reference=str(cc.reference) if cc.get("reference") else None,
    )
    with cache.lock(key):
        hit = cache.get(key)
        if hit is not None:
            rec, target = hit
            transform = None if rec["transform"] is None else np.asarray(rec["transform"], dtype=float)
            ref = Reference(rec["name"], rec["category"], rec["source"], transform, rec["s_com"], rec["ranking"],
                            cached=True)
            return ref, target, float(rec["seconds"])
        ref, target, seconds = compute()
        cache.put(key, {
            "name": ref.name, "category": ref.category, "source": ref.source,
            "transform": None if ref.transform is None else np.asarray(ref.transform).tolist(),
            "s_com": ref.s_com, "ranking": ref.ranking, "seconds": seconds,
        }, target)
    return ref, target, seconds


def _metrics(task_target: np.ndarray, initial: np.ndarray, final: np.ndarray, truth: np.ndarray | None,
             alpha: float, beta: float) -> dict[str, Any]:
    from assemblycomplete.geometry.similarity import coverage, iou, s_com

    out: dict[str, Any] = {
        "initial_s_com": float(s_com(initial, task_target, alpha, beta)),
        "final_s_com": float(s_com(final, task_target, alpha, beta)),
        "initial_iou": float(iou(initial, task_target)),
        "iou": float(iou(final, task_target)),
        "coverage": float(coverage(final, task_target)),
        "truth_initial_s_com": None,
        "truth_s_com": None,
        "truth_initial_iou": None,
        "truth_iou": None,
    }
    if truth is not None:
        out.update(
            truth_initial_s_com=float(s_com(initial, truth, alpha, beta)),
            truth_s_com=float(s_com(final, truth, alpha, beta)),
            truth_initial_iou=float(iou(initial, truth)),
            truth_iou=float(iou(final, truth)),
        )
    return out


def _library(cc) -> str | None:
    """``complete.ldraw_library``: the LDraw parts library for parts beyond the catalogue."""
    value = cc.get("ldraw_library")
    return None if value is None else str(value)


def _time_limit(cc) -> float | None:
    """``complete.time_limit`` in seconds (None: no limit)."""
    value = cc.get("time_limit")
    if value is None:
        return None
    try:
        limit = float(value)
    except (TypeError, ValueError):
        raise CompletionError(f"complete.time_limit must be a number of seconds or null, got {value!r}") from None
    if not limit > 0 or limit == float("inf"):
        raise CompletionError(f"complete.time_limit must be a positive number of seconds, got {value!r}")
    return limit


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
    from assemblycomplete.agents import EpisodeResult, TimeLimitExceeded, run_episode, time_limit
    from assemblycomplete.env import AssemblyCompleteEnv, CompletionTask, EnvConfig
    from assemblycomplete.geometry.stability.highs import SolveTimeLimit, solve_deadline
    from assemblycomplete.inference.pointcloud import InferenceError

    from .config_checks import check_config

    t_total = time.perf_counter()
    check_config(cfg, "complete")  # (the command line has checked it already; experiments/ have not)
    cc = cfg.complete
    if not cc.get("input"):
        raise CompletionError("no input model given (complete.input)")
    limit = _time_limit(cc)
    input_file = str(cc.input)
    try:
        env_cfg = EnvConfig.from_any(_as_dict(cfg.env))
    except (TypeError, ValueError) as exc:
        raise CompletionError(f"config: {exc}") from None
    agent = make_agent(cfg)  # before the match: a bad agent option or a missing checkpoint fails at once
    grid = env_cfg.grid_size
    raw, declared = load_input(input_file, ldraw_library=_library(cc))
    query, offset = place_input(raw, grid, file=input_file, keep=declared)
    # ground truth: a given file, else the input's own metadata (library incomplete variants)
    truth = None
    if cc.get("truth"):
        truth = move(load_model(str(cc.truth), ldraw_library=_library(cc)), offset, grid, file=str(cc.truth),
                     what="ground truth")
    else:
        recorded = truth_from_metadata(raw, file=input_file)
        if recorded is not None:
            truth = move(recorded, offset, grid, file=input_file, what="ground truth")
    t_match = time.perf_counter()
    try:
        reference, target, match_s = resolve_target(cfg, query, offset, input_file)
    except InferenceError as exc:  # (too few voxels to register, ...): about the input file
        raise exc.located(file=input_file) from None
    # a match read from the cache is charged what it took when computed, not the lookup
    charge = match_s - (time.perf_counter() - t_match)
    if not target.any():
        raise CompletionError("the target is empty: nothing to complete towards", file=input_file)
    hooks_s = 0.0  # the caller's on_start (opening a log) is not the run's time

    def left() -> float | None:  # of the time limit (the match as charged, the set-up and the episode)
        return None if limit is None else max(0.0, limit - (time.perf_counter() - t_total + charge - hooks_s))

    t0 = time.perf_counter()
    task = CompletionTask(query, target, name=Path(input_file).stem,
                          truth=truth.occupancy.copy() if truth is not None else None)
    env = None
    try:  # the first state's masks (the exact stability rule's on a large structure) may take long
        with time_limit(left()), solve_deadline(left()):  # (an LP solve is cut by the solver's own limit)
            env = AssemblyCompleteEnv(task, config=env_cfg)
    except (TimeLimitExceeded, SolveTimeLimit):
        pass
    target_s = time.perf_counter() - t0
    if on_start is not None and env is not None:
        t0 = time.perf_counter()
        on_start({"env": env, "reference": reference, "task": task, "offset": offset,
                  "agent": getattr(agent, "name", type(agent).__name__)})
        hooks_s = time.perf_counter() - t0

    def step_hook(rec) -> None:
        if on_step is not None:
            on_step(env, rec)
        if progress is not None:
            progress(rec)

    t0 = time.perf_counter()
    if env is not None:
        episode = run_episode(env, agent, seed=int(cfg.get("seed", 0)), on_step=step_hook, time_limit=left())
    else:
        episode = EpisodeResult(timed_out=True, time_limit=0.0)
    episode_s = time.perf_counter() - t0
    if episode.timed_out:  # the steps are the record (a step cut by the limit is not among them)
        final = query.copy()
        for rec in episode.steps:
            final.add(rec.brick)
    else:
        final = env.assembly.copy()
    final.name = f"{query.name or task.name} completed"
    ended = ended_by(episode, target, final.occupancy)
    # bricks_given: the first bricks are the input (what `assemblycomplete instructions` starts from)
    final.metadata = {"completed_from": input_file, "reference": reference.name, "bricks_given": len(query)}
    t0 = time.perf_counter()

    def remaining() -> float | None:  # the final analyses: the limit's rest and its grace (docs/completion.md)
        return None if limit is None else limit + grace(limit) - (time.perf_counter() - t_total + charge - hooks_s)

    stability = analysed(final, env_cfg.stability_rule, remaining, limit)
    stability_s = time.perf_counter() - t0
    input_stability = analysed(query, env_cfg.stability_rule, remaining, limit)
    metrics = _metrics(target, query.occupancy, final.occupancy, task.truth, env_cfg.alpha, env_cfg.beta)
    metrics.update(
        reference=reference.name,
        reference_category=reference.category,
        reference_source=reference.source,
        matched_s_com=reference.s_com,
        agent=getattr(agent, "name", type(agent).__name__),
        stability_mode=env_cfg.stability,
        bricks_given=len(query),
        bricks_added=len(final) - len(query),
        fixed_parts=len(query.fixed),
        fixed_cells=int(query.fixed_occupancy.sum()),
        steps=len(episode.steps),
        refusals=episode.refusals,
        terminated=episode.terminated,
        truncated=episode.truncated,
        total_reward=episode.total_reward,
        stable=verdict(stability),
        stability_analysed=verdict(stability) is not None,
        max_score=float(stability.max_score),
        collapsing=list(stability.collapsing),
        input_stable=verdict(input_stability),
        input_collapsing=list(input_stability.collapsing),
        truth_known=task.truth is not None,
        time_limit=limit,
        timed_out=bool(episode.timed_out),
        ended=ended,
        match_cached=bool(reference.cached),
    )
    stage: dict[str, float] = {}
    for rec in episode.steps:
        for k, v in rec.seconds.items():
            stage[k] = stage.get(k, 0.0) + float(v)
    metrics["stage_seconds"] = stage
    seconds = {
        "match": match_s,
        "target": target_s,
        "episode": episode_s,
        "stability": stability_s,
        "total": time.perf_counter() - t_total + charge,
    }
    return CompletionResult(
        input_file=input_file,
        input=query,
        offset=offset,
        reference=reference,
        target=target,
        truth=truth,
        final=final,
        episode=episode,
        agent=metrics["agent"],
        stability_mode=env_cfg.stability,
        metrics=metrics,
        stability=stability,
        input_stability=input_stability,
        seconds=seconds,
        config=_as_dict(cfg),
    )
