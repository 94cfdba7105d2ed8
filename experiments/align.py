"""Hydra entry point: one alignment job, e.g. one cell of the paper's Table 2.

    .venv/bin/python experiments/align.py trial.category=chair method=ransac_icp
    .venv/bin/python experiments/align.py experiment=table2        # the whole table (multirun)

The job builds the aligner from the config (``hydra.utils.instantiate``), runs
``trial.count`` alignment trials of ``trial.category`` and writes ``metrics.json`` into its
Hydra output directory; ``experiments/collect.py`` turns a multirun directory into a table.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path

import _signals  # noqa: F401 - before hydra and NumPy: blocks the stop signals before any thread starts
import hydra
from assemblycomplete.geometry.atomic import atomic_write_text  # first: pins the BLAS kernels (geometry.blas)
from assemblycomplete.geometry.provenance import provenance
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from assemblycomplete.pipeline.tracking import hydra_job

log = logging.getLogger(__name__)


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
@hydra_job("align")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float:
    sys.path.insert(0, str(Path(__file__).resolve().parent))  # the protocol beside this file (also in joblib workers)
    from table2_protocol import run_alignment_trials

    t0 = time.perf_counter()
    prov = provenance()  # at the start: the code and environment this job runs with
    aligner = instantiate(cfg.aligner)
    tr = cfg.trial
    trials = run_alignment_trials(
        aligner,
        tr.category,
        count=tr.count,
        seed=cfg.seed,
        factor_ranges=OmegaConf.to_container(tr.factor_ranges),
        offset=tr.offset,
        remove=None if tr.remove is None else list(tr.remove),
        iou_threshold=tr.iou_threshold,
        library_seed=tr.library_seed,
        cache_dir=tr.cache_dir,
        generator=tr.generator,
    )
    hc = HydraConfig.get()
    choices = {k: v for k, v in hc.runtime.choices.items() if not k.startswith("hydra")}
    success = sum(t["success"] for t in trials) / len(trials)
    metrics = {
        "category": tr.category,
        "method": choices.get("method") or f"{choices.get('scaling')}+{choices.get('registration')}",
        "chain": choices.get("registration"),
        "choices": choices,
        "seed": cfg.seed,
        "trials": len(trials),
        "success_rate": success,
        "mean_iou": sum(t["iou"] for t in trials) / len(trials),
        "seconds": time.perf_counter() - t0,
        "overrides": list(hc.overrides.task),
        "provenance": prov,
        "git_revision": prov["revision"],
        "per_trial": trials,
    }
    out = Path(hc.runtime.output_dir)
    atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    log.info("%s / %s: success %.0f%% over %d trials", metrics["method"], tr.category, 100 * success, len(trials))
    return success


if __name__ == "__main__":
    main()
