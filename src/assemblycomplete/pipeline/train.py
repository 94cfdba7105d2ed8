"""Training the PPO agent on incomplete structures, as the paper does (its chair only, by default).

:func:`run_training` (called by ``assemblycomplete train`` and ``experiments/train.py``):

1. the training tasks: each input of ``train.inputs`` on the workspace with its target — the
   best library match (as the main job would find it; matched once and kept in the output
   folder's ``match_cache``, keyed on the input, the matcher and the library's bytes, so a
   resumed run trains on the same targets and a rebuilt library matches again);
2. :func:`assemblycomplete.agents.training.train` on ``ppo.n_envs`` parallel environments of
   those tasks (``env`` config; the experiment sets the stability mode off during training:
   one LP per step would dominate the hour, and an agent that tries an unstable brick at test
   time is refused it by the lazy rule anyway);
3. every ``train.eval_every`` steps one greedy-deterministic episode of the current policy on
   each evaluation input, logged as MCAP (``eval/step_<n>/<input>.mcap``) and as ``eval/*``
   figures in SB3's logs;
4. the final model (``model.zip``), the exact config (``config.yaml``), SB3's progress CSV and a
   training-curve PNG in the output folder.
"""

from __future__ import annotations

import io
import os
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np
from assemblycomplete.core.limits import read_bytes
from omegaconf import DictConfig, OmegaConf

from .complete_config import CompletionError
from .config_checks import check_config
from .target import resolve_target
from .workspace import load_input, place_input


def _library_path(name_or_path: str) -> str:
    p = Path(name_or_path)
    if p.exists():
        return str(p)
    from assemblycomplete.library import find

    try:
        return str(find(name_or_path).path)
    except KeyError as exc:
        raise CompletionError(f"train.inputs: {name_or_path}: neither a file nor a library object ({exc.args[0]})") from None


def build_tasks(cfg: DictConfig, inputs, cache: Path | None = None):
    """The :class:`~assemblycomplete.env.CompletionTask` of every input (matched targets).
    ``cache``: a match-cache directory (:mod:`.match_cache`: keyed on the input, the matcher's
    config and the library's bytes, so a changed library or matcher matches again)."""
    from assemblycomplete.env import CompletionTask, EnvConfig

    grid = EnvConfig.from_any(OmegaConf.to_container(cfg.env, resolve=True)).grid_size
    over: dict[str, Any] = {"target": None, "reference": None}
    if cache is not None:
        over["match_cache"] = str(cache)
    from assemblycomplete.inference.pointcloud import InferenceError

    sub = OmegaConf.merge(cfg, {"complete": over})
    tasks = []
    for name in inputs:
        path = _library_path(str(name))
        model, declared = load_input(path)
        query, offset = place_input(model, grid, file=path, keep=declared)
        try:
            _, target, _ = resolve_target(sub, query, offset, path)
        except InferenceError as exc:  # (too few voxels to register, ...): about this input
            raise exc.located(file=path) from None
        tasks.append(CompletionTask(query, target, name=Path(path).stem))
    return tasks


class EnvFactory:
    """A picklable ``lambda: AssemblyCompleteEnv(tasks=..., config=...)`` for the subprocesses."""

    def __init__(self, tasks, env_config) -> None:
        self.tasks = tasks
        self.env_config = env_config

    def __call__(self):
        from assemblycomplete.core.processes import prepare_worker
        from assemblycomplete.env import AssemblyCompleteEnv

        prepare_worker()  # (in a SubprocVecEnv worker: dies with the trainer, leaves signals to it)
        return AssemblyCompleteEnv(tasks=self.tasks, config=self.env_config)


def _eval_callback(tasks, env_config, every: int, out: Path, cfg: DictConfig):
    from assemblycomplete.agents import run_episode
    from assemblycomplete.agents.ppo import PPOAgent
    from assemblycomplete.core.provenance import git_revision
    from assemblycomplete.env import AssemblyCompleteEnv
    from assemblycomplete.evaluation.episode_log import EpisodeWriter
    from assemblycomplete.evaluation.log_records import EPISODE_SCHEMA_ID, brick_record
    from stable_baselines3.common.callbacks import BaseCallback

    class EvalEpisodes(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_at = every

        def _on_step(self) -> bool:
            if self.model.num_timesteps < self.next_at:
                return True
            self.next_at = self.model.num_timesteps + every
            self.evaluate()
            return True

        def _on_training_end(self) -> None:
            self.evaluate()

        def evaluate(self) -> None:
            agent = PPOAgent.from_policy(self.model.policy)  # (puts the policy in evaluation mode)
            step_dir = out / "eval" / f"step_{self.model.num_timesteps}"
            step_dir.mkdir(parents=True, exist_ok=True)
            finals = []
            for task in tasks:
                env = AssemblyCompleteEnv(task, config=env_config)
                record = {
                    "schema": EPISODE_SCHEMA_ID,
                    "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                    "git_revision": git_revision(),
                    "hydra_overrides": [],
                    "config": OmegaConf.to_container(cfg, resolve=True),
                    "agent": "ppo",
                    "stability_mode": env_config.stability,
                    "grid_size": list(env_config.grid_size),
                    "input": {"file": task.name, "name": task.name, "bricks": [brick_record(b) for b in task.initial],
                              "stable": None},
                    "reference": None,
                    "transform": None,
                    "target": {"cells": np.argwhere(task.target).tolist()},
                    "allowed": {"tol": int(env_config.tol)},
                    "truth": None,
                }
                with EpisodeWriter(step_dir / f"{task.name}.mcap", record, scene=False) as log:
                    res = run_episode(env, agent, on_step=lambda rec: log.step(rec.as_dict()))
                    bricks = [brick_record(b) for b in env.assembly]
                    log.result({"bricks": bricks, "bricks_given": env.n_given, "bricks_added": len(res.steps),
                                "terminated": res.terminated, "truncated": res.truncated, "interrupted": False,
                                "metrics": {"final_s_com": env.s_com, "coverage": env.overlap}, "stability": None,
                                "seconds": {"episode": res.seconds}})
                finals.append(env.s_com)
                self.logger.record(f"eval/{task.name}_final_s_com", env.s_com)
                self.logger.record(f"eval/{task.name}_return", res.total_reward)
            self.logger.record("eval/mean_final_s_com", float(np.mean(finals)))
            self.logger.record("time/total_timesteps", self.model.num_timesteps)  # (the row's x in the curve)
            self.logger.dump(self.model.num_timesteps)

    return EvalEpisodes()


def merged_progress(out: Path):
    """Every progress CSV under ``out`` (a resumed run writes its own) as one DataFrame in step
    order, or None. Rows an older run logged without a step count (its evaluations) take the
    step of the row before them, the rollout they followed."""
    import pandas as pd

    frames = []
    for p in sorted(out.glob("**/progress.csv")):
        if p.stat().st_size:
            df = pd.read_csv(io.BytesIO(read_bytes(p)))
            if "time/total_timesteps" in df:
                df["time/total_timesteps"] = df["time/total_timesteps"].ffill()
            frames.append(df)
    if not frames:
        return None
    return pd.concat(frames, ignore_index=True).sort_values("time/total_timesteps", kind="stable")


def training_curve(out: Path, png: Path) -> None:
    """Episode return and evaluation ``S_com`` over the environment steps (every progress CSV)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    df = merged_progress(out)
    if df is None:
        raise CompletionError(f"{out}: no progress.csv to draw a training curve from")
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    steps = df["time/total_timesteps"]
    for ax, col, title in (
        (axes[0], "rollout/ep_rew_mean", "mean episode return (training)"),
        (axes[1], "eval/mean_final_s_com", "final S_com, deterministic evaluation"),
        (axes[2], "train/entropy_loss", "entropy loss"),
    ):
        if col in df:
            ok = df[col].notna()
            ax.plot(steps[ok], df[col][ok], marker="." if col.startswith("eval") else None)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("environment steps")
    fig.tight_layout()
    from assemblycomplete.geometry.render import save_figure

    try:
        save_figure(fig, png, dpi=110)
    finally:
        plt.close(fig)


PUBLISHED = ("model.zip", "config.yaml", "progress.csv", "training_curve.png")


def publish(out: Path, dest: Path) -> str:
    """Copy what the repository commits of a training run (the final model, its exact config, the
    training log and curve) from ``out`` to ``dest``, each file atomically."""
    from assemblycomplete.core.atomic import atomic_write

    merged = merged_progress(out)
    for name in PUBLISHED:
        if name == "progress.csv":
            if merged is not None:
                atomic_write(dest / name, lambda p: merged.to_csv(p, index=False))
            continue
        # the run's own file, copied (not read through the input limit: a policy may exceed it)
        atomic_write(dest / name, lambda p, src=out / name: shutil.copyfile(src, p))
    return str(dest)


def run_training(cfg: DictConfig, *, out_dir: str | os.PathLike | None = None, resume: bool = False,
                 progress: bool = True) -> dict[str, Any]:
    """Train the PPO agent as ``cfg`` says (see the module docstring); returns a summary."""
    from assemblycomplete.agents.configs import PPOConfig
    from assemblycomplete.agents.training import latest_checkpoint, train
    from assemblycomplete.env import EnvConfig

    t0 = time.perf_counter()
    check_config(cfg, "train")  # (the command line has checked it already; experiments/ have not)
    out = Path(out_dir or cfg.train.out)
    try:
        ppo = PPOConfig.from_any(OmegaConf.to_container(cfg.ppo, resolve=True))
        env_config = EnvConfig.from_any(OmegaConf.to_container(cfg.env, resolve=True))
    except (TypeError, ValueError) as exc:  # before any matching: a bad option fails at once
        raise CompletionError(f"config: {exc}") from None
    resume = bool(resume or cfg.train.get("resume", False))
    checkpoint = None
    if resume:
        checkpoint = latest_checkpoint(out / "checkpoints")
        if checkpoint is None:
            raise CompletionError(f"{out / 'checkpoints'}: no checkpoint to resume from")
    tasks = build_tasks(cfg, list(cfg.train.inputs), cache=out / "match_cache")
    eval_tasks = build_tasks(cfg, list(cfg.train.eval_inputs), cache=out / "match_cache") if cfg.train.eval_inputs else tasks
    out.mkdir(parents=True, exist_ok=True)
    log_dir = out if checkpoint is None else out / f"resumed_{checkpoint.stem.split('_')[1]}"
    OmegaConf.save(cfg, out / ("config.yaml" if checkpoint is None else f"config_resumed_{checkpoint.stem}.yaml"))
    callbacks = [_eval_callback(eval_tasks, env_config, int(cfg.train.eval_every), out, cfg)] if cfg.train.eval_every else []
    model = train(EnvFactory(tasks, env_config), ppo, log_dir, resume=checkpoint, callbacks=callbacks,
                  progress=progress)
    model.save(out / "model.zip")
    training_curve(out, out / "training_curve.png")
    published = None
    if cfg.train.get("publish"):
        from .hydra_config import repo_path

        published = publish(out, repo_path(cfg.train.publish))
    summary = {
        "published": published,
        "out": str(out),
        "model": str(out / "model.zip"),
        "timesteps": int(model.num_timesteps),
        "resumed_from": None if checkpoint is None else str(checkpoint),
        "tasks": [t.name for t in tasks],
        "seconds": time.perf_counter() - t0,
    }
    _record(summary, out)
    return summary


def _record(summary: dict[str, Any], out: Path) -> None:
    """The run's figures and artifacts, into the run in progress (the run store's record)."""
    from .tracking import current_run

    run = current_run()
    if run is None:
        return
    figures = {k: summary[k] for k in ("timesteps", "seconds", "resumed_from")}
    progress = merged_progress(out)
    if progress is not None and "eval/mean_final_s_com" in progress:
        evals = progress["eval/mean_final_s_com"].dropna()
        if len(evals):
            figures["eval_mean_final_s_com"] = float(evals.iloc[-1])
    run.log(metrics=figures, artifacts={
        "model": summary["model"], "config": out / "config.yaml", "checkpoints": out / "checkpoints",
        "training_curve": out / "training_curve.png", "logs": out, "published": summary["published"]})
