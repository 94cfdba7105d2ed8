"""The Hydra tree composes, builds its objects, and runs multiruns through joblib and submitit."""

import json
import os
import subprocess
import sys
from pathlib import Path

import assemblycomplete.env  # noqa: F401 - registers the env's defaults (env/base) with Hydra
import pytest
from assemblycomplete.inference.alignment import Aligner
from assemblycomplete.inference.matching import Matcher
from assemblycomplete.inference.registration import PRESETS, Registration, RegistrationConfig
from assemblycomplete.inference.scaling import PCAScaler
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.utils import instantiate

REPO = Path(__file__).resolve().parents[2]
CONF = REPO / "conf"
EXPERIMENTS = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))
SINGLE_RUNS = {"complete", "train_ppo"}
"""Presets of one run (the main job, training); every other preset is a table's multirun."""
MULTIRUNS = [e for e in EXPERIMENTS if e not in SINGLE_RUNS]


def _compose(overrides, hydra=False):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="config", overrides=overrides, return_hydra_config=hydra)


def test_experiments_exist():
    assert {"table2", "matching", "matching_full", "smoke"} <= set(EXPERIMENTS)


@pytest.mark.parametrize("name", sorted(SINGLE_RUNS))
def test_single_run_presets_compose_and_build(name):
    from assemblycomplete.agents.configs import PPOConfig
    from assemblycomplete.env import EnvConfig
    from omegaconf import OmegaConf

    cfg = _compose([f"experiment={name}"], hydra=True)
    assert cfg.hydra.mode is None or cfg.hydra.mode.name == "RUN"
    env = instantiate(cfg.env)
    assert isinstance(env, EnvConfig) and env.grid_size == (48, 48, 48)
    assert isinstance(instantiate(cfg.matcher), Matcher)
    PPOConfig.from_any(OmegaConf.to_container(cfg.ppo, resolve=True))
    if name == "complete":
        assert type(instantiate(cfg.agent)).__name__ == "GreedyAgent" and cfg.complete.input
    else:
        assert env.stability == "off" and list(cfg.train.inputs) == ["chair_paper_no_backrest"]
        assert str(cfg.train.publish).endswith("results/checkpoints/ppo_chair")


@pytest.mark.parametrize("name", MULTIRUNS)
def test_every_experiment_composes_and_builds(name):
    cfg = _compose([f"experiment={name}"], hydra=True)
    assert cfg.hydra.mode.name == "MULTIRUN"
    assert cfg.hydra.sweeper.params, "an experiment preset sweeps something"
    assert "joblib" in cfg.hydra.launcher._target_.lower()
    aligner = instantiate(cfg.aligner)
    assert isinstance(aligner, Aligner)
    assert isinstance(aligner.scaling, PCAScaler) and isinstance(aligner.registration, Registration)
    assert isinstance(instantiate(cfg.matcher), Matcher)
    assert cfg.hydra.callbacks.collect._target_ == "assemblycomplete.protocols.collect.CollectCallback"


def test_table2_sweeps_methods_and_objects():
    cfg = _compose(["experiment=table2"], hydra=True)
    params = cfg.hydra.sweeper.params
    assert params["method"].split(",") == ["no_scale", "ransac", "icp", "ransac_icp"]
    assert params["registration"].split(",") == ["paper", "ransac_icp"]  # the paper's chain beside ours
    assert params["trial.category"].split(",") == ["chair", "house", "bench", "plane"]
    assert cfg.trial.count == 20 and cfg.trial.iou_threshold == 0.6
    assert [list(r) for r in cfg.trial.factor_ranges] == [[0.55, 0.8], [1.25, 1.8]]
    from hydra.utils import get_class

    trials = cfg.hydra.callbacks.trials._target_
    assert trials == "assemblycomplete.protocols.table2_trials.TrialsCallback" and get_class(trials)


@pytest.mark.parametrize(
    "method, scaling, registration",
    [("no_scale", False, "ransac_icp"), ("ransac", True, "ransac"), ("icp", True, "icp"), ("ransac_icp", True, "ransac_icp")],
)
def test_method_presets(method, scaling, registration):
    a = instantiate(_compose([f"method={method}"]).aligner)
    assert a.scaling.enabled is scaling and a.registration.method == registration
    assert isinstance(a.registration.config, RegistrationConfig)
    # the same method on the paper's chain: the method set, everything else the paper's
    p = instantiate(_compose([f"method={method}", "registration=paper"]).aligner)
    assert p.registration.config == PRESETS["paper"].replace(method=registration)


def test_matching_presets():
    cfg = _compose(["experiment=matching"], hydra=True)
    assert list(cfg.matching.query_sets) == ["family_out", "cuts", "foreign"]
    assert cfg.hydra.sweeper.params["matcher.recognizer"].split(",") == ["default", "null"]  # fused, geometric
    assert cfg.matching.recognizer_folds == "results/checkpoints/recognizer_folds" and cfg.table.figures
    assert instantiate(cfg.matcher).shortlist == 8
    full = _compose(["experiment=matching_full"], hydra=True)
    assert instantiate(full.matcher).shortlist == 0 and full.hydra.sweeper.params["matcher.recognizer"] == "null"


def test_groups_swap_independently():
    cfg = _compose(["scaling=none", "registration=upright", "seed=7"])
    a = instantiate(cfg.aligner)
    assert not a.scaling.enabled and a.registration.upright and a.registration.seed == 7
    for name in ("none", "icp", "ransac"):
        assert instantiate(_compose([f"registration={name}"]).registration).method == name


@pytest.mark.parametrize("launcher, target", [("slurm", "SlurmLauncher"), ("local", "LocalLauncher"), ("joblib", "JoblibLauncher")])
def test_launcher_configs(launcher, target):
    cfg = _compose([f"hydra/launcher={launcher}"], hydra=True)
    assert cfg.hydra.launcher._target_.endswith(target)
    if launcher == "slurm":
        assert cfg.hydra.launcher.cpus_per_task == 2 and cfg.hydra.launcher.timeout_min == 30
        assert "export ASSEMBLYCOMPLETE_RUNS_INDEX=off" in cfg.hydra.launcher.setup  # no SQLite on the nodes


def _run(args, cwd, timeout=240, **env_vars):
    env = dict(os.environ, MPLBACKEND="Agg", **env_vars)
    proc = subprocess.run(
        [sys.executable, str(REPO / "experiments" / "align.py"), *args],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def test_tiny_multirun_through_joblib_and_collector(tmp_path):
    sweep = tmp_path / "sweep"
    _run(["experiment=smoke", f"hydra.sweep.dir={sweep}"], cwd=REPO)
    jobs = sorted(sweep.glob("*/metrics.json"))
    assert len(jobs) == 2
    cats = set()
    for path in jobs:
        m = json.loads(path.read_text())
        assert m["trials"] == 1 and m["method"] == "ransac_icp" and 0.0 <= m["success_rate"] <= 1.0
        assert len(m["per_trial"]) == 1 and 0.55 <= m["per_trial"][0]["factor"] <= 0.6
        cats.add(m["category"])
    assert cats == {"chair", "plane"}
    md = (sweep / "table2.md").read_text()
    assert "| Chair |" in md and "| Plane |" in md and "experiment=smoke" in md
    assert (sweep / "table2.csv").read_text().startswith("object,method,chain,trials,success_pct,paper_pct")


def test_submitit_local_launcher(tmp_path):
    sweep = tmp_path / "sub"
    shared = tmp_path / "shared_runs"  # as on a cluster: the store named in the config, jobs write only their records
    _run(["-m", "hydra/launcher=local", "trial.count=1", "trial.factor_ranges=[[0.55,0.6]]",
          "trial.category=chair", "method=icp", f"hydra.sweep.dir={sweep}", f"tracking.store={shared}"], cwd=REPO,
         ASSEMBLYCOMPLETE_RUNS_INDEX="off")
    m = json.loads((sweep / "0" / "metrics.json").read_text())
    assert m["category"] == "chair" and m["method"] == "icp"
    from assemblycomplete.evaluation.runs import RunStore

    assert not (shared / "index.sqlite").exists()  # no job touched the index
    (run,) = RunStore(shared).records()  # the first listing builds it from the record files
    assert run["status"] == "finished" and run["sweep"]["dir"] == str(sweep) and run["sweep"]["id"]
    assert run["metrics"]["category"] == "chair" and (shared / "index.sqlite").exists()


def test_same_seed_same_metrics(tmp_path):
    out = []
    for i in range(2):
        d = tmp_path / f"run{i}"
        _run(["trial.count=2", "trial.factor_ranges=[[0.55,0.65]]", "trial.category=plane", "method=ransac_icp",
              f"hydra.run.dir={d}"], cwd=REPO)
        m = json.loads((d / "metrics.json").read_text())
        out.append([(t["factor"], t["iou"], t["scale"]) for t in m["per_trial"]])
    assert out[0] == out[1]
