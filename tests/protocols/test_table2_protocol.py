"""The Table 2 protocol (src/assemblycomplete/protocols/table2.py): trial draws and the ground-truth pose."""


import numpy as np
import pytest
from assemblycomplete.inference.alignment import Aligner
from assemblycomplete.inference.registration import PRESETS
from assemblycomplete.inference.target import uniform_scale
from assemblycomplete.library import generate, incomplete_pair

from assemblycomplete.protocols.table2 import (  # noqa: E402
    bbox_centre,
    ground_truth_pose,
    random_pose,
    run_alignment_trials,
    trial_factor,
)


def test_ground_truth_pose_is_close_to_nominal():
    truth = incomplete_pair(generate("chair"), ["backrest:0.5"], scale=1.4)[1]
    ref = generate("chair").occupancy
    for chain in PRESETS.values():  # the oracle is the same for both chains
        t = ground_truth_pose(ref, truth.occupancy, 1.4, Aligner(registration=chain))
        assert uniform_scale(t) == pytest.approx(1.4, rel=0.1)
        assert np.allclose(t[2, :3] / uniform_scale(t), [0, 0, 1], atol=1e-9)  # upright


def test_trial_helpers():
    rng = np.random.default_rng(0)
    f = np.array([trial_factor(rng, [[0.55, 0.8], [1.25, 1.8]]) for _ in range(2000)])
    assert (((f >= 0.55) & (f <= 0.8)) | ((f >= 1.25) & (f <= 1.8))).all()
    assert 0.25 < np.mean(f < 1) < 0.45  # weighted by the interval lengths 0.25 : 0.55
    with pytest.raises(ValueError):
        trial_factor(rng, [])
    g = np.zeros((8, 8, 8), bool)
    g[1:3, 2:6, 0:4] = True
    assert np.allclose(bbox_centre(g), [2, 4, 2])
    t, theta, off = random_pose(np.array([2.0, 4.0, 2.0]), rng, 5.0)
    assert np.allclose(t[:3, :3] @ [2, 4, 2] + t[:3, 3], np.array([2, 4, 2]) + off)
    assert abs(off[0]) <= 5 and 0 <= off[2] <= 1.25 and 0 <= theta < 2 * np.pi


def test_one_trial_of_each_chain():
    for name, chain in PRESETS.items():
        rows = run_alignment_trials(Aligner(registration=chain), "chair", count=1, factor_ranges=[[0.6, 0.65]])
        assert len(rows) == 1 and 0.0 <= rows[0]["iou"] <= 1.0, name
        assert rows[0]["success"] == (rows[0]["iou"] >= 0.6)
    with pytest.raises(ValueError, match="count"):
        run_alignment_trials(Aligner(), "chair", count=0)
