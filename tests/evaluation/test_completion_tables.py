"""The completion tables (Table 1, Table 3, missing features, ablation): rows from synthetic
job metrics, the paper's figures beside ours, timeouts, figures; the committed tables are the
builder's rendering of their committed csv."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from assemblycomplete.evaluation.metrics import JOB_KEYS
from assemblycomplete.evaluation.tables import get_table, write_table
from assemblycomplete.evaluation.tables.completion import completion_frame

from .episodes import write_log

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / "results"


def _row(**over) -> dict:
    row = dict.fromkeys(JOB_KEYS)
    row.update(
        case="bench_no_backrest", agent="greedy", stability_mode="lazy", env_tol=1, env_similarity_mask=True,
        env_reward="potential", reference="bench_paper", reference_category="bench", reference_source="match",
        reference_bricks=184, truth_bricks=150, match_cached=False, initial_s_com=0.75, final_s_com=0.9,
        initial_iou=0.6, iou=0.8, coverage=0.9, truth_known=True, truth_initial_s_com=0.74, truth_s_com=0.88,
        truth_initial_iou=0.55, truth_iou=0.77, bricks_given=131, bricks_added=13, steps=13, refusals=2,
        terminated=True, truncated=False, timed_out=False, time_limit=None, stable=True, max_score=0.3,
        input_stable=True, seconds_match=60.0, seconds_setup=0.5, seconds_episode=2.0, seconds_completion=2.5,
        seconds_analysis=0.2, seconds_total=63.0, seconds_masks=0.1, seconds_similarity=0.4, seconds_stability=1.2,
        seconds_policy=0.05, seconds_step=1.9, episode_log="completion/episode.mcap",
    )
    row.update(over)
    return row


def _jobs(root: Path, rows: list[dict]) -> Path:
    for i, r in enumerate(rows):
        d = root / str(i)
        d.mkdir(parents=True)
        (d / "metrics.json").write_text(json.dumps({**r, "seconds": {"total": 1.0}, "choices": {}}))
    return root


def test_completion_frame_orders_jobs_and_rejects_other_sweeps(tmp_path):
    rows = [_row(case="b", agent="random"), _row(case="a", agent="random", stability_mode="exact"),
            _row(case="a", agent="greedy", stability_mode="exact"), _row(case="a", agent="greedy", stability_mode="off")]
    f = completion_frame(_jobs(tmp_path / "s", rows), cases=["b", "a"])
    assert list(zip(f["case"], f["agent"], f["stability_mode"])) == [
        ("b", "random", "lazy"), ("a", "greedy", "off"), ("a", "greedy", "exact"), ("a", "random", "exact")]
    assert list(f.columns) == [*JOB_KEYS, "job"]
    other = tmp_path / "t2"
    (other / "0").mkdir(parents=True)
    (other / "0" / "metrics.json").write_text(json.dumps({"category": "chair", "success_rate": 1.0}))
    with pytest.raises(ValueError, match="not a completion multirun"):
        completion_frame(other)


def test_table1_rows_put_the_papers_figures_beside_ours(tmp_path):
    sweep = _jobs(tmp_path / "s", [
        _row(case="chair_paper_no_backrest", reference="chair_paper", stable=False, initial_s_com=0.8, final_s_com=0.912),
        _row(), _row(agent="random", final_s_com=0.8, stable=True),
    ])
    out = write_table(get_table("table1"), sweep, tmp_path / "t1", command="cmd")
    t = out.frame
    assert list(t["object"]) == ["Bench", "Bench", "Chair"]  # the paper's order, then the agents
    assert list(t["agent"]) == ["greedy", "random", "greedy"]
    chair = t.iloc[2]
    assert (chair.final_s_com_pct, chair.paper_final_pct, chair.paper_initial_pct) == (91.2, 89.6, 77.5)
    assert not chair.stable and not chair.paper_stable
    md = out.markdown
    assert "| Bench | greedy | bench_paper | 75.0 % / 82.8 % | 90.0 % / 94.9 % | ✓ / ✓ |" in md
    assert "| Chair | greedy | chair_paper | 80.0 % / 77.5 % | 91.2 % / 89.6 % | ✗ / ✗ |" in md
    assert "| Bench | greedy | 74.0 % | 88.0 % | 55.0 % | 77.0 % | 80.0 % | 131 + 13 (original: 150) |" in md
    assert "| Bench | greedy | 60.00 | 0.10 | 0.40 | 1.20 | 0.05 | 0.20 | 63.00 |" in md
    assert "Stability rule: lazy." in md
    assert (tmp_path / "t1.csv").read_text().splitlines()[0].startswith("object,case,agent,")


def test_table3_shows_timeouts_with_the_limit_and_the_papers_crosses(tmp_path):
    base = dict(case="chair_big_half", reference="chair_big", reference_bricks=587, time_limit=600.0)
    sweep = _jobs(tmp_path / "s", [
        _row(**base, stability_mode="off", final_s_com=0.958, seconds_match=30.0, seconds_completion=8.0),
        _row(**base, stability_mode="exact", timed_out=True, final_s_com=0.44, seconds_match=30.0,
             seconds_completion=570.0),
        _row(case="chair_tiny_no_backrest", reference="chair_tiny", reference_bricks=18, stability_mode="exact",
             final_s_com=1.0, seconds_match=3.0, seconds_completion=1.5, time_limit=600.0),
    ])
    out = write_table(get_table("table3"), sweep, tmp_path / "t3")
    t = out.frame
    assert list(t["object"]) == ["Tiny chair", "Big chair", "Big chair"]
    big_exact = t.iloc[2]
    assert big_exact.timed_out and big_exact.paper_timeout and big_exact.seconds == 600.0
    md = out.markdown
    assert "| Object | stability off | stability exact |" in md  # the rules the sweep ran
    assert "| Tiny chair (18, paper 17) | - | 100.0 % / 100.0 % |" in md
    assert "| Big chair (587) | 95.8 % / 89.6 % | timeout (600 s), 44.0 % by then / ✗ |" in md
    assert "| Big chair (587) | 38.00 (8.00) / 3412.95 s | timeout (600 s) / ✗ |" in md
    assert "| Tiny chair (18, paper 17) | - | 4.50 (1.50) / 158.4 s |" in md
    assert "Time limit per run: 600 s." in md


def test_missing_features_and_ablation_rows(tmp_path):
    mf = _jobs(tmp_path / "mf", [
        _row(case=f"chair_missing_{n}", reference="chair", features_removed=", ".join(["backrest", "leg", "post",
                                                                                     "seat:0.5"][:n]),
             final_s_com=1.0 - n / 100, episode_log=None)
        for n in (2, 1, 4, 3)
    ])
    t = write_table(get_table("missing_features"), mf, tmp_path / "mf_t").frame
    assert list(t["features"]) == [1, 2, 3, 4] and list(t["final_s_com_pct"]) == [99.0, 98.0, 97.0, 96.0]
    assert t.iloc[3]["removed"] == "backrest, leg, post, seat:0.5"
    rows = [_row(case=c, env_tol=tol, env_similarity_mask=sim, env_reward=rw, final_s_com=0.5 + tol / 10 + (0.1 if sim else 0),
                 stability_mode="off")
            for tol in (0, 1) for sim in (True, False) for rw in ("potential",) for c in ("plane_no_wings_tail", "table_missing_leg_top")]
    out = write_table(get_table("ablation_masks"), _jobs(tmp_path / "ab", rows), tmp_path / "ab_t")
    assert len(out.frame) == 8
    md = out.markdown
    assert "| greedy, tol 0, similarity on, reward potential | 60.0 % | 60.0 % | **60.0 %** |" in md
    assert "| greedy, tol 1, similarity off, reward potential | 60.0 % | 60.0 % | **60.0 %** |" in md
    lines = md.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("| Setting | Plane | Table | Mean |"))
    assert lines[first + 2].startswith("| greedy, tol 0, similarity on,")
    assert lines[first + 3].startswith("| greedy, tol 0, similarity off,")


def test_missing_features_draws_its_figures_from_the_logs(tmp_path):
    rows = []
    for n in (1, 2):
        d = tmp_path / "s" / str(n - 1) / "completion"
        d.mkdir(parents=True)
        write_log(d / "episode.mcap")
        rows.append(_row(case=f"chair_missing_{n}", features_removed="backrest" if n == 1 else "backrest, seat"))
    for i, r in enumerate(rows):
        (tmp_path / "s" / str(i) / "metrics.json").write_text(json.dumps(r))
    out = write_table(get_table("missing_features"), tmp_path / "s", tmp_path / "figs" / "missing_features",
                      figures_dir=tmp_path / "figs")
    names = sorted(p.name for p in out.paths)
    assert names == ["missing_features.csv", "missing_features.md", "missing_features.png",
                     "missing_features_sheet.png"]
    for p in out.paths:
        if p.suffix == ".png":
            assert p.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("name, path", [
    ("table1", "tables/table1"), ("table3", "tables/table3"), ("ablation_masks", "tables/ablation_masks"),
    ("missing_features", "figures/missing_features"),
])
def test_committed_tables_are_the_builders_rendering_of_their_csv(name, path):
    csv, md = RESULTS / f"{path}.csv", RESULTS / f"{path}.md"
    if not csv.is_file():
        pytest.skip(f"{csv} not generated yet")
    frame = pd.read_csv(csv, keep_default_na=True)
    frame = frame.astype(object).where(frame.notna(), None)
    body = "\n".join(get_table(name).markdown(frame))
    assert md.read_text().split("Produced by:")[0].rstrip() == body.rstrip()


def test_agents_table_means_and_spreads_over_seeds(tmp_path):
    rows = [_row(case="chair_paper_no_backrest", agent="greedy", seed=0, final_s_com=0.99, reference="chair_paper"),
            _row(case="stool_incomplete", agent="greedy", seed=0, final_s_com=0.95, reference="stool")]
    rows += [_row(case="stool_incomplete", agent="random", seed=s, final_s_com=v, stable=s != 2, reference="stool")
             for s, v in ((0, 0.80), (1, 0.90), (2, 0.85))]
    sweep = _jobs(tmp_path / "s", rows)
    out = write_table(get_table("agents"), sweep, tmp_path / "agents", command="cmd")
    t = out.frame
    rand = t[(t["case"] == "stool_incomplete") & (t["agent"] == "random")].iloc[0]
    assert rand["runs"] == 3 and rand["seeds"] == "0,1,2" and rand["stable_runs"] == 2
    assert rand["final_s_com_mean"] == pytest.approx(0.85) and rand["final_s_com_spread"] == pytest.approx(0.0408248, rel=1e-4)
    greedy = t[(t["case"] == "chair_paper_no_backrest")].iloc[0]
    assert bool(greedy["seen"]) and greedy["final_s_com_spread"] is None or pd.isna(greedy["final_s_com_spread"])
    md = out.markdown
    assert "| Chair (trained on) | greedy | chair_paper | 99.0 % |" in md
    assert "| Stool (unseen) | random | stool | 85.0 ± 4.1 % |" in md and "| 2/3 |" in md
    assert "seconds_completion_mean" not in (tmp_path / "agents.csv").read_text().splitlines()[0]
