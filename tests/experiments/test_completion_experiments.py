"""The completion experiments: every preset composes and builds what it sweeps, and a tiny
multirun of the completion path runs end to end through joblib, the match cache, the episode
logs and the Table 1 collector (with its figure)."""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from assemblycomplete.agents import Agent
from assemblycomplete.env import EnvConfig
from assemblycomplete.evaluation.episode_log import read_episode
from assemblycomplete.evaluation.metrics import JOB_KEYS, log_metrics
from assemblycomplete.evaluation.tables import get_table
from assemblycomplete.library import find
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.utils import instantiate
from omegaconf import OmegaConf, open_dict

REPO = Path(__file__).resolve().parents[2]
CONF = REPO / "conf"

PRESETS = {  # preset: (table, jobs)
    "table1": ("table1", 15),
    "table3": ("table3", 12),
    "missing_features": ("missing_features", 12),
    "ablation_masks": ("ablation_masks", 60),
    "complete_smoke": ("table1", 2),
    "agents": ("agents", 80),
}


def _compose(overrides, hydra=False):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="config", overrides=overrides, return_hydra_config=hydra)


def _sweep(cfg) -> list[dict[str, str]]:
    """Every job of the preset's sweep, as ``{key: value}``."""
    parser = OverridesParser.create()
    axes = []
    for key, value in cfg.hydra.sweeper.params.items():
        ov = parser.parse_override(f"{key}={value}")
        values = list(ov.sweep_string_iterator()) if ov.is_sweep_override() else [ov.get_value_element_as_str()]
        axes.append([(key, str(v)) for v in values])
    return [dict(job) for job in itertools.product(*axes)]


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_completion_presets_compose_and_build_every_job(name):
    table, n_jobs = PRESETS[name]
    cfg = _compose([f"experiment={name}"], hydra=True)
    assert cfg.hydra.mode.name == "MULTIRUN" and "joblib" in cfg.hydra.launcher._target_.lower()
    cb = cfg.hydra.callbacks.collect
    assert cb._target_ == "assemblycomplete.protocols.collect.CollectCallback" and cb.name == table
    get_table(table)
    assert OmegaConf.to_container(cfg.complete)["match_cache"] == "${hydra:sweep.dir}/match_cache"
    assert cfg.complete.jobs == 1
    jobs = _sweep(cfg)
    assert len(jobs) == n_jobs
    for job in jobs:
        job_cfg = _compose([f"experiment={name}", *(f"{k}={v}" for k, v in job.items())])
        find(job_cfg.case)  # a library object
        env = EnvConfig.from_any(OmegaConf.to_container(job_cfg.env, resolve=True))
        assert isinstance(instantiate(job_cfg.agent), Agent)
        if "env.stability" in job:
            assert env.stability == job["env.stability"]


def test_table_presets_pin_the_paper_protocols():
    t1 = _compose(["experiment=table1"], hydra=True)
    assert t1.hydra.sweeper.params.case.split(",") == [
        "plane_no_wings_tail", "house_unfinished_roof", "bench_no_backrest", "table_missing_leg_top",
        "chair_paper_no_backrest"]
    assert t1.complete.reference is None and t1.complete.target is None  # matched against the whole library
    assert t1.hydra.sweeper.params.agent.split(",") == ["greedy", "ppo", "random"]
    t3 = _compose(["experiment=table3"], hydra=True)
    assert t3.complete.time_limit == 600
    assert t3.hydra.sweeper.params["env.stability"].split(",") == ["off", "lazy", "exact"]
    assert t3.hydra.sweeper.params.case.split(",") == [
        "chair_tiny_no_backrest", "temple_paper_no_roof", "bench_no_backrest", "chair_big_half"]
    ab = _compose(["experiment=ablation_masks"], hydra=True)
    assert ab.env.stability == "off"
    assert {k: v.split(",") for k, v in ab.hydra.sweeper.params.items() if k.startswith("env.")} == {
        "env.tol": ["0", "1", "2"], "env.similarity_mask": ["true", "false"], "env.reward": ["potential", "paper"]}
    mf = _compose(["experiment=missing_features"], hydra=True)
    assert mf.hydra.sweeper.params.case.split(",") == [f"chair_missing_{i}" for i in range(1, 5)]
    # an agent is a config group: the sweep is one job per (agent, input)
    with open_dict(t1):
        t1.hydra.sweeper.params.agent = "greedy"
    assert len(_sweep(t1)) == 5


def test_tiny_completion_multirun_end_to_end(tmp_path):
    sweep = tmp_path / "sweep"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, str(REPO / "experiments" / "complete.py"), "experiment=complete_smoke",
         f"hydra.sweep.dir={sweep}"],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=400,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    rows = [json.loads((sweep / str(i) / "metrics.json").read_text()) for i in range(2)]
    for m in rows:
        assert set(JOB_KEYS) <= set(m), sorted(set(JOB_KEYS) - set(m))
        assert m["case"] == "chair_tiny_no_backrest" and m["stability_mode"] == "off"
        assert m["reference"] == "chair_tiny" and m["truth_known"] and m["truth_s_com"] is not None
        assert m["final_s_com"] >= m["initial_s_com"] and not m["timed_out"] and m["terminated"]
        # the job's episode log is the record of the run: its metrics are the job's
        log = read_episode(sweep / str(rows.index(m)) / m["episode_log"])
        assert log.complete and len(log.steps) == m["steps"] == m["bricks_added"]
        again = log_metrics(log)
        assert again["final_s_com"] == pytest.approx(m["final_s_com"], abs=1e-12)
        assert again["truth_s_com"] == pytest.approx(m["truth_s_com"], abs=1e-12)
    assert [m["agent"] for m in rows] == ["greedy", "random"]
    # one match for the two agents (run in parallel): the job that took the lock second read it back
    assert sorted(m["match_cached"] for m in rows) == [False, True]
    assert rows[0]["seconds_match"] == rows[1]["seconds_match"]
    assert len(list((sweep / "match_cache").glob("*.npz"))) == 1
    md = (sweep / "table1.md").read_text()
    assert "| chair_tiny_no_backrest | greedy | chair_tiny |" in md and "experiment=complete_smoke" in md
    assert "Provenance: revision" in md and "assemblycomplete-agents" in md
    # built from the run store: the footer names the two jobs' runs (docs/tracking.md)
    from assemblycomplete.evaluation.runs import RunStore

    runs = RunStore().records(sweep_dir=sweep)
    assert len(runs) == 2 and {r["status"] for r in runs} == {"finished"}
    assert all(f"`{r['id']}`" in md for r in runs) and "Runs (2; from the run store" in md
    assert {r["metrics"]["agent"] for r in runs} == {"greedy", "random"}
    assert all(Path(r["artifacts"]["episode.mcap"]).is_file() for r in runs)
    header = (sweep / "table1.csv").read_text().splitlines()[0]
    assert header.startswith("object,case,agent,stability_mode,reference,initial_s_com_pct,paper_initial_pct")
    png = sweep / "figures" / "fig4_completions.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


PCT_TOL = 0.05 + 1e-6
"""How far a fresh run's S_com (in %) may be from the committed csv's, which rounds to 0.1 %:
half a rounding step, plus 1e-6 % so that a value on a rounding boundary, whose last bits differ
between CPUs, is not read as a change."""


def _committed_row(table: str, **where) -> dict:
    import csv

    rows = list(csv.DictReader((REPO / "results" / "tables" / f"{table}.csv").read_text().splitlines()))
    found = [r for r in rows if all(r[k] == v for k, v in where.items())]
    assert len(found) == 1, (table, where)
    return found[0]


@pytest.mark.slow
@pytest.mark.parametrize("preset, case, extra, table", [
    ("table1", "table_missing_leg_top", [], "table1"),
    ("table1", "house_unfinished_roof", [], "table1"),
    ("table3", "chair_tiny_no_backrest", ["env.stability=off"], "table3"),
])
def test_a_fresh_run_reproduces_a_committed_row(tmp_path, preset, case, extra, table):
    """One job of the preset, run on its own, gives the committed row's figures (matching is
    seeded and single-threaded; the greedy agent is deterministic)."""
    run_dir = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, str(REPO / "experiments" / "complete.py"), f"experiment={preset}", "hydra.mode=RUN",
         f"case={case}", "agent=greedy", "complete.match_cache=null", *extra, f"hydra.run.dir={run_dir}"],
        cwd=REPO, env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True, text=True, timeout=1200,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    m = json.loads((run_dir / "metrics.json").read_text())
    where = {"case": case, "agent": "greedy"} | ({"stability_mode": "off"} if extra else {})
    row = _committed_row(table, **where)
    assert m["reference"] == row["reference"]  # the decisions exactly (which object, stable, how many bricks)
    keys = ["final_s_com", "truth_s_com"] + (["initial_s_com"] if table == "table1" else [])
    for k in keys:  # the figures to the committed rounding: within half a step of 0.1 %, plus 1e-6 % of CPU noise
        assert abs(100 * m[k] - float(row[f"{k}_pct"])) <= PCT_TOL, (k, 100 * m[k], row[f"{k}_pct"])
    if table == "table1":
        assert str(m["stable"]) == row["stable"] and m["bricks_added"] == int(row["bricks_added"])
