"""Hydra entry point: train the PPO agent.

    .venv/bin/python experiments/train.py experiment=train_ppo                 # the committed checkpoint
    .venv/bin/python experiments/train.py experiment=train_ppo train.resume=true   # after an interruption

See :mod:`assemblycomplete.pipeline.train` for what a run does and writes.
"""

from __future__ import annotations

import json
import logging

import _signals  # noqa: F401 - before hydra and NumPy: blocks the stop signals before any thread starts
import hydra
from omegaconf import DictConfig

from assemblycomplete.pipeline.tracking import hydra_job

log = logging.getLogger(__name__)


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
@hydra_job("train")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float:
    from assemblycomplete.pipeline.train import run_training

    summary = run_training(cfg, resume=bool(cfg.train.resume), progress=bool(cfg.train.progress))
    log.info("trained: %s", json.dumps(summary))
    return float(summary["timesteps"])


if __name__ == "__main__":
    main()
