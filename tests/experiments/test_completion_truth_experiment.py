"""experiment=completion_truth: the preset composes into the default pipeline's jobs, one per
shard, and a tiny multirun runs end to end through joblib, the match cache, the run store and
the collector (table and figure)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from assemblycomplete.env import EnvConfig
from assemblycomplete.evaluation.tables import get_table
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tiny_library import tiny_library

from assemblycomplete.protocols.completion_truth import ROW, job_options  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
CONF = REPO / "conf"


def _compose(overrides, hydra=False):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="config", overrides=overrides, return_hydra_config=hydra)


def test_the_preset_is_the_default_pipeline_sharded():
    cfg = _compose(["experiment=completion_truth"], hydra=True)
    assert cfg.hydra.mode.name == "MULTIRUN" and "joblib" in cfg.hydra.launcher._target_.lower()
    assert cfg.hydra.launcher.n_jobs == 2
    cb = cfg.hydra.callbacks.collect
    assert cb._target_ == "assemblycomplete.protocols.collect.CollectCallback" and cb.name == "completion_truth"
    assert get_table("completion_truth").figures is not None and cb.figures == "results/figures"
    assert OmegaConf.to_container(cfg.complete)["match_cache"] == "${hydra:sweep.dir}/match_cache"
    assert cfg.complete.jobs == 1 and cfg.complete.time_limit == 10 and cfg.complete.reference is None
    assert type(instantiate(cfg.agent)).__name__ == "GreedyAgent"
    assert EnvConfig.from_any(OmegaConf.to_container(cfg.env, resolve=True)).stability == "lazy"
    assert not cfg.library.include_incomplete  # matched against the complete objects, as `complete` does
    assert cfg.completion_truth.option is None and "default" in job_options(cfg)
    assert cfg.matcher.recognizer == "default"  # the default matcher, answered by the k-fold models:
    assert cfg.completion_truth.recognizer_folds == "results/checkpoints/recognizer_folds"
    parser = OverridesParser.create()
    params = cfg.hydra.sweeper.params
    shards = parser.parse_override(f"completion_truth.shard={params['completion_truth.shard']}")
    values = [int(v) for v in shards.sweep_string_iterator()]
    assert values == list(range(int(params["completion_truth.shards"])))
    assert int(params["completion_truth.shards"]) % 4 != 0  # each shard holds every cut kind (they cycle by 4)


@pytest.mark.slow
def test_tiny_completion_truth_multirun_end_to_end(tmp_path):
    lib = tiny_library(tmp_path / "lib")
    sweep = tmp_path / "sweep"
    proc = subprocess.run(
        [sys.executable, str(REPO / "experiments" / "completion_truth.py"), "experiment=completion_truth",
         f"hydra.sweep.dir={sweep}", f"+library.directory={lib}", "completion_truth.query_sets=[family_out,cuts]",
         "completion_truth.shards=2", "completion_truth.shard=0,1", "~completion_truth.options",
         "+completion_truth.options={default:{},tol1:{env.tol:1}}", "table.out=null", "table.figures=null"],
        cwd=REPO, env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True, text=True, timeout=400,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    jobs = [json.loads((sweep / str(i) / "metrics.json").read_text()) for i in range(2)]
    assert [m["queries"] for m in jobs] == [3, 2] and all(m["errors"] == 0 for m in jobs)
    rows = [r for m in jobs for r in m["per_query"]]
    assert len(rows) == 10 and {r["option"] for r in rows} == {"default", "tol1"}
    for m in jobs:
        assert m["table"] == "completion_truth" and set(m["options"]) == {"default", "tol1"} and m["git_revision"]
        for r in m["per_query"]:
            assert set(ROW) <= set(r)
            assert (sweep / str(jobs.index(m)) / r["query_file"]).is_file()
            assert (sweep / str(jobs.index(m)) / r["completed_file"]).is_file()
    assert all(r["match_cached"] for r in rows if r["option"] == "tol1")  # the default's match, read back
    md = (sweep / "completion_truth.md").read_text()
    assert "| **default** (the defaults) | family_out | 1 |" in md and "| tol1 (`env.tol=1`) | cuts | 4 |" in md
    assert "Runs (2; from the run store" in md and "experiment=completion_truth" in md
    assert (sweep / "completion_truth.csv").read_text().count("\n") == 1 + 10
    assert (sweep / "figures" / "completion_truth.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
