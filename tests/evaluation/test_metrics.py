"""Episode metrics: the geometry package's similarity, brick counts, per-stage seconds."""

from __future__ import annotations

import numpy as np
import pytest
from assemblycomplete.evaluation.episode_log import read_episode
from assemblycomplete.evaluation.metrics import EPISODE_METRICS, episode_metrics, log_metrics, stage_seconds
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.similarity import coverage, iou, s_com

from .episodes import (
    GRID,
    INPUT_BRICKS,
    TARGET_BRICKS,
    brick_dict,
    step_records,
    write_log,
)


def _occ(bricks, grid=GRID):
    return Assembly(grid, bricks).occupancy


def test_metrics_of_a_partial_completion():
    final = TARGET_BRICKS[:6]
    target = _occ(TARGET_BRICKS)
    truth = _occ(TARGET_BRICKS[:8])  # a ground truth that differs from the reference
    steps = step_records(3)
    m = episode_metrics(final, target, INPUT_BRICKS, truth, steps=steps)
    assert list(m) == list(EPISODE_METRICS)
    f, i = _occ(final), _occ(INPUT_BRICKS)
    assert m["final_s_com"] == pytest.approx(s_com(f, target), abs=1e-12)
    assert m["initial_s_com"] == pytest.approx(s_com(i, target), abs=1e-12)
    assert m["iou"] == pytest.approx(iou(f, target)) and m["initial_iou"] == pytest.approx(iou(i, target))
    assert m["coverage"] == pytest.approx(coverage(f, target))
    assert m["truth_iou"] == pytest.approx(iou(f, truth)) and m["truth_s_com"] == pytest.approx(s_com(f, truth))
    assert m["truth_initial_iou"] == pytest.approx(iou(i, truth))
    assert m["truth_initial_s_com"] == pytest.approx(s_com(i, truth))
    assert (m["bricks_given"], m["bricks_added"], m["steps"], m["refusals"]) == (3, 3, 3, 1)
    assert m["stage_seconds"]["masks"] == pytest.approx(0.03) and m["stage_seconds"]["step"] == pytest.approx(0.15)
    assert m["stage_seconds"]["similarity"] == pytest.approx(0.06) and m["truth_known"]


def test_inputs_as_records_cells_or_grids_of_another_shape():
    target_cells = np.argwhere(_occ(TARGET_BRICKS))
    a = episode_metrics([brick_dict(b) for b in TARGET_BRICKS], target_cells.tolist(),
                        [brick_dict(b) for b in INPUT_BRICKS])
    b = episode_metrics(_occ(TARGET_BRICKS, (20, 20, 20)), target_cells, np.argwhere(_occ(INPUT_BRICKS)))
    assert a["final_s_com"] == b["final_s_com"] == 1.0 and a["iou"] == b["iou"] == 1.0
    assert a["initial_s_com"] == pytest.approx(b["initial_s_com"])
    assert a["bricks_added"] == 6 and b["bricks_added"] is None and b["truth_iou"] is None and b["steps"] is None


def test_empty_input_and_mismatch():
    m = episode_metrics(INPUT_BRICKS, _occ(TARGET_BRICKS), [])
    assert m["initial_s_com"] == 0.0 and m["initial_iou"] == 0.0 and m["bricks_given"] == 0
    with pytest.raises(ValueError, match="does not contain every cell of the initial one"):
        episode_metrics(INPUT_BRICKS[:1], _occ(TARGET_BRICKS), INPUT_BRICKS)
    with pytest.raises(ValueError, match="does not fit"):
        episode_metrics(INPUT_BRICKS, _occ(TARGET_BRICKS, (20, 20, 20)), INPUT_BRICKS, grid_size=GRID)
    with pytest.raises(ValueError, match=r"final\[0\]: unknown brick type"):
        episode_metrics([{"type": "9x9", "x": 0, "y": 0, "z": 0, "ori": 0}], _occ(TARGET_BRICKS), [])
    assert stage_seconds([{"seconds": {"masks": 1.0, "other": 5.0}}, {"seconds": None}, {}])["masks"] == 1.0


def test_log_metrics_from_the_log_alone(tmp_path):
    steps = step_records(4)
    path = tmp_path / "e.mcap"
    write_log(path, steps)
    m = log_metrics(read_episode(path))
    assert m["final_s_com"] == pytest.approx(steps[-1]["s_com"], abs=1e-12)
    assert m["coverage"] == pytest.approx(steps[-1]["overlap"])
    assert m["truth_iou"] == m["iou"] and m["bricks_added"] == 4 and m["steps"] == 4
    assert Brick("2x2", 2, 2, 0) in read_episode(path).final_bricks


def test_what_the_run_reports_and_the_job_row_under_the_one_set_of_names():
    from types import SimpleNamespace

    from assemblycomplete.evaluation.metrics import JOB_KEYS, job_row

    initial, final = Assembly(GRID, INPUT_BRICKS), Assembly(GRID, TARGET_BRICKS[:6])
    reference = SimpleNamespace(name="r", category="c", source="match", s_com=0.5, cached=True)
    episode = SimpleNamespace(refusals=2, terminated=True, truncated=False, total_reward=0.25, timed_out=False)
    stability = SimpleNamespace(stable=True, max_score=0.1, collapsing=[])
    m = episode_metrics(final, _occ(TARGET_BRICKS), initial, None, steps=step_records(3), reference=reference,
                        episode=episode, stability=stability, input_stability=SimpleNamespace(stable=None,
                        max_score=float("nan"), collapsing=[]), agent="greedy", stability_mode="lazy",
                        time_limit=None, ended="covered")
    assert list(m) == list(EPISODE_METRICS) and m["truth_s_com"] is None and not m["truth_known"]
    assert (m["refusals"], m["match_cached"], m["stable"], m["input_stable"], m["fixed_parts"]) == (2, True, True, None, 0)
    assert m["stability_analysed"] and m["bricks_added"] == 3 and m["reference_source"] == "match"
    with pytest.raises(TypeError, match="unknown metrics refused"):
        episode_metrics(final, _occ(TARGET_BRICKS), initial, refused=1)
    seconds = {"match": 1.0, "target": 2.0, "episode": 3.0, "stability": 4.0, "total": 10.0}
    row = job_row(m, seconds, case="x", seed=0)
    assert list(row) == list(JOB_KEYS) and row["case"] == "x" and row["seconds_completion"] == 5.0
    assert row["seconds_masks"] == pytest.approx(0.03) and row["reference"] == "r" and row["episode_log"] is None
    with pytest.raises(TypeError, match="unknown keys seconds_setup"):
        job_row(m, seconds, seconds_setup=1.0)
