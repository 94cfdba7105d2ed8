"""Training the PPO agent: sb3-contrib's MaskablePPO with the voxel policy and the compact buffer.

:func:`train` builds (or resumes) the model on parallel copies of the completion environment,
logs SB3's figures to CSV and TensorBoard, saves checkpoints, and shows a progress bar.
Resuming from a checkpoint continues its step count (``model.num_timesteps``) up to
``total_timesteps``. Every hyper-parameter is a field of :class:`~.configs.PPOConfig`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback

from .configs import PPOConfig


class TimeBudget(BaseCallback):
    """Stops ``learn`` once ``minutes`` of wall time have passed since training started."""

    def __init__(self, minutes: float) -> None:
        super().__init__()
        self.seconds = 60.0 * float(minutes)
        self.start = 0.0

    def _on_training_start(self) -> None:
        import time

        self.start = time.monotonic()

    def _on_step(self) -> bool:
        import time

        if time.monotonic() - self.start < self.seconds:
            return True
        return False


class ProgressBar(BaseCallback):
    """A tqdm bar of environment steps (stderr), with the mean episode return of the last 100."""

    def __init__(self, total: int, enabled: bool = True) -> None:
        super().__init__()
        self.total = int(total)
        self.enabled = enabled
        self.bar = None

    def _on_training_start(self) -> None:
        if self.enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, initial=self.model.num_timesteps, unit="step", desc="training",
                            dynamic_ncols=True)

    def _on_step(self) -> bool:
        if self.bar is not None:
            self.bar.update(self.model.num_timesteps - self.bar.n)
            buf = self.model.ep_info_buffer
            if buf:
                self.bar.set_postfix_str(f"return {np.mean([e['r'] for e in buf]):.3f}")
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()


def make_vec_env(env_fn, n_envs: int, kind: str, seed: int):
    """``n_envs`` copies of ``env_fn()`` (each wrapped in SB3's Monitor), seeded ``seed + i``."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [_MonitoredEnv(env_fn) for _ in range(n_envs)]
    vec = SubprocVecEnv(fns, start_method="spawn") if kind == "subproc" else DummyVecEnv(fns)
    vec.seed(seed)
    return vec


class _MonitoredEnv:
    """A picklable ``lambda: Monitor(env_fn())``."""

    def __init__(self, env_fn) -> None:
        self.env_fn = env_fn

    def __call__(self):
        from stable_baselines3.common.monitor import Monitor

        return Monitor(self.env_fn())


def build_model(vec_env, cfg: PPOConfig, *, tensorboard_log: str | None = None):
    from sb3_contrib import MaskablePPO

    from .buffer import CompactMaskableDictRolloutBuffer
    from .policy import VoxelMaskablePolicy, head_channels

    channels = head_channels(vec_env.observation_space, vec_env.action_space)  # (saved with the checkpoint)
    return MaskablePPO(
        VoxelMaskablePolicy,
        vec_env,
        learning_rate=cfg.learning_rate,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        clip_range=cfg.clip_range,
        ent_coef=cfg.ent_coef,
        vf_coef=cfg.vf_coef,
        max_grad_norm=cfg.max_grad_norm,
        rollout_buffer_class=CompactMaskableDictRolloutBuffer,
        policy_kwargs={"net_kwargs": {"width": cfg.width, "context": cfg.context, "channels": channels}, "pad": cfg.pad},
        tensorboard_log=tensorboard_log,
        seed=cfg.seed,
        device=cfg.device,
        verbose=0,
    )


def latest_checkpoint(directory: str | os.PathLike) -> Path | None:
    """The checkpoint with the largest step count in ``directory`` (``ppo_<steps>_steps.zip``)."""
    best, best_steps = None, -1
    for p in Path(directory).glob("ppo_*_steps.zip"):
        try:
            steps = int(p.stem.split("_")[1])
        except (IndexError, ValueError):
            continue
        if steps > best_steps:
            best, best_steps = p, steps
    return best


def train(env_fn, cfg: PPOConfig, out_dir: str | os.PathLike, *, resume: str | os.PathLike | None = None,
          callbacks: Sequence[BaseCallback] = (), progress: bool = True):
    """Train (or resume) MaskablePPO on ``cfg.n_envs`` copies of ``env_fn()``; checkpoints go to
    ``out_dir/checkpoints``, SB3's logs (CSV, TensorBoard) to ``out_dir``; returns the model."""
    from stable_baselines3.common.logger import configure

    from .ppo import load_model

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if cfg.torch_threads:
        th.set_num_threads(int(cfg.torch_threads))
    vec = make_vec_env(env_fn, cfg.n_envs, cfg.vec_env, cfg.seed)
    try:
        if resume is not None:
            model = load_model(resume, env=vec, device=cfg.device)
        else:
            model = build_model(vec, cfg)
        model.set_logger(configure(str(out), ["csv", "tensorboard"]))
        remaining = int(cfg.total_timesteps) - int(model.num_timesteps)
        cbs = [
            CheckpointCallback(save_freq=max(1, cfg.checkpoint_every // cfg.n_envs), save_path=str(out / "checkpoints"),
                               name_prefix="ppo"),
            ProgressBar(cfg.total_timesteps, enabled=progress),
            *callbacks,
        ]
        if cfg.max_minutes is not None:
            cbs.insert(0, TimeBudget(cfg.max_minutes))
        if remaining > 0:
            model.learn(remaining, callback=CallbackList(cbs), reset_num_timesteps=resume is None,
                        tb_log_name="ppo")
        return model
    finally:
        vec.close()
