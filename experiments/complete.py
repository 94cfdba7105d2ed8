"""Hydra entry point: one completion run (the main job), e.g. one row of a completion table.

    .venv/bin/python experiments/complete.py experiment=complete complete.input=examples/chair_no_backrest.ldr
    .venv/bin/python experiments/complete.py -m experiment=complete agent=greedy,random   # a multirun

The job runs :func:`assemblycomplete.pipeline.run.complete_and_write` (the same composition as
``assemblycomplete complete``), with the outputs and the episode log in ``complete.out`` or,
by default, ``completion/`` in the job's Hydra output directory, and writes the job's
``metrics.json`` into that directory for the table builders (every figure of the run, the
job's choices and overrides, the git revision).
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from assemblycomplete.geometry.atomic import atomic_write_text
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

log = logging.getLogger(__name__)


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> float:
    from assemblycomplete.geometry.provenance import git_revision

    from assemblycomplete.pipeline.outputs import json_text
    from assemblycomplete.pipeline.run import complete_and_write

    hc = HydraConfig.get()
    job_dir = Path(hc.runtime.output_dir)
    out = Path(cfg.complete.out) if cfg.complete.out else job_dir / "completion"
    overrides = list(hc.overrides.task)
    result, outputs = complete_and_write(cfg, out, progress=False, overrides=overrides)
    choices = {k: v for k, v in hc.runtime.choices.items() if not k.startswith("hydra")}
    metrics = {
        **result.summary(outputs),
        **{k: v for k, v in result.metrics.items() if k not in ("reference",)},
        "input": result.input_file,
        "choices": choices,
        "overrides": overrides,
        "git_revision": git_revision(),
    }
    atomic_write_text(job_dir / "metrics.json", json_text(metrics))
    log.info("%s -> %s: S_com %.4f -> %.4f, +%d bricks, %s", result.input_file, result.reference.name,
             result.metrics["initial_s_com"], result.metrics["final_s_com"], result.bricks_added,
             "stable" if result.stability.stable else "not stable")
    return float(result.metrics["final_s_com"])


if __name__ == "__main__":
    main()
