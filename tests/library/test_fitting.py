"""Targets fitted to the input: the parameter space, the fit, its stability check, the cache key."""

from __future__ import annotations

import json

import numpy as np
import pytest
from assemblycomplete.geometry.stability import analyze
from assemblycomplete.inference.target import target_grid
from assemblycomplete.library import find, generate, load_library, make_incomplete, rotate
from assemblycomplete.library import fitting as fitting_module
from assemblycomplete.library.fit_place import Placer, quarter_turn
from assemblycomplete.library.fit_result import FittedTarget
from assemblycomplete.library.fit_space import generator_defaults, space_of
from assemblycomplete.library.fitting import FitConfig, fit_key, fit_target
from assemblycomplete.library.generators import GENERATORS
from assemblycomplete.library.legolize import legolize

EYE = np.eye(4)


def _generator(obj):
    return obj.assembly.metadata["generator"]


def _at_scale_of(truth, start, remove):
    """``truth``'s incomplete variant regenerated at ``start``'s generator scale (so that the
    truth's own parameters are a point of ``start``'s space), and the truth's full parameters."""
    s_truth, s_start = _generator(truth)["scale"], _generator(start)["scale"]
    inc = make_incomplete(truth.assembly, remove, scale=s_start / s_truth, trials=2)
    return inc, {**generator_defaults(truth.category), **_generator(truth)["params"]}


# --------------------------------------------------------------------------- the parameter space
def test_every_library_object_is_a_point_of_its_categorys_space():
    """The start replays exactly to each object's own parameters; only keywords the draw holds
    fixed are pinned (the paper's chairs' back thickness)."""
    pinned = {}
    for obj in load_library():
        gen = _generator(obj)
        space = space_of(gen["category"], gen["scale"], gen["params"])
        rep = space.replay(space.start)
        assert rep.params == {**generator_defaults(obj.category), **gen["params"]}, obj.name
        assert rep.scale == gen["scale"], obj.name
        if space.pinned:
            pinned[obj.name] = space.pinned
    assert pinned == {"chair_paper": {"back_thickness": 3}, "chair_big": {"back_thickness": 4}}


def test_the_space_is_the_draws_own_with_its_dependent_ranges():
    space = space_of("chair", 1.0, {})  # the base chair: width 8, depth 8
    sites = {s.name: s for s in space.variables(space.start)}
    assert sites["width"].domain == tuple(range(5, 12))  # draw_chair's range
    assert sites["depth"].domain == tuple(range(5, 11))  # max(4, width - 3) .. width + 2
    assert "back_thickness" not in sites  # the draw holds it at 1: no variable
    wide = {s.name: s for s in space.variables({**space.start, "width": 11})}
    assert wide["depth"].domain == tuple(range(8, 14))  # follows the width
    pedestal = {s.name for s in space.variables({**space.start, "legs": "pedestal"})}
    assert "stretchers" not in pedestal  # drawn only for corner legs
    thin = space.replay({**space.start, "thin": True}).params
    assert (thin["leg"], thin["seat_thickness"]) == (1, 1)  # one draw, two keywords


def test_a_value_outside_the_draw_widens_the_domain():
    big = find("chair_big")
    gen = _generator(big)
    space = space_of("chair", gen["scale"], gen["params"])
    width = next(s for s in space.variables(space.start) if s.name == "width")
    assert width.domain == tuple(range(5, 23))  # 5..11 drawn, widened to the big chair's 22


def test_space_errors():
    with pytest.raises(ValueError, match="unknown category"):
        space_of("spaceship", 1.0, {})
    with pytest.raises(ValueError, match="no parameter 'wings'"):
        space_of("chair", 1.0, {"wings": 2})
    with pytest.raises(ValueError, match="scale"):
        space_of("chair", float("nan"), {})


# --------------------------------------------------------------------------- placement
def test_the_fast_path_places_exactly_as_target_grid():
    obj = find("chair_3").assembly
    gen = obj.metadata["generator"]
    occ = GENERATORS["chair"](gen["scale"], **gen["params"]).occupancy
    rng = np.random.default_rng(7)
    for trial in range(40):
        c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][trial % 4]
        t = np.eye(4)
        t[:2, :2] = [[c, -s], [s, c]]
        t[:3, 3] = rng.uniform(-6, 6, 3).round(int(rng.integers(0, 4)))
        ground = [None, 0, 2][trial % 3]
        placer = Placer(obj.grid_size, t, (48, 48, 48), ground=ground)
        assert placer.fast
        flat, clipped = placer.place(occ)
        tg = target_grid(placer.reference_grid(occ), placer.transform, (48, 48, 48), ground=ground, warn=False)
        assert np.array_equal(flat, np.flatnonzero(tg.grid)) and clipped == tg.clipped, t
    turned = np.eye(4)
    turned[:2, :2] = [[np.cos(0.2), -np.sin(0.2)], [np.sin(0.2), np.cos(0.2)]]
    assert not quarter_turn(turned) and not quarter_turn(np.diag([1.1, 1.1, 1.1, 1.0]))


# --------------------------------------------------------------------------- the fit
@pytest.mark.parametrize("name", ["chair_3", "table_2", "house_1", "plane_paper"])
def test_a_complete_object_from_its_own_parameters_keeps_them(name):
    obj = find(name)
    fit = fit_target(obj, obj.assembly.occupancy, EYE, ground=0)
    assert fit.fallback is None and fit.stable is True
    assert fit.changed == {} and fit.shift == (0, 0)
    assert fit.params == {**generator_defaults(obj.category), **_generator(obj)["params"]}
    assert np.array_equal(fit.grid, obj.assembly.occupancy)
    assert fit.score == fit.start_score == np.count_nonzero(obj.assembly.occupancy)
    assert fit.checks == 0  # its own parameters stand as the library recorded them


def test_a_quarter_turned_input_takes_the_fast_path():
    obj = find("table_2")
    query = rotate(obj.assembly, 1).occupancy
    ref, q = np.argwhere(obj.assembly.occupancy), np.argwhere(query)
    t = np.eye(4)
    t[:2, :2] = [[0, -1], [1, 0]]  # (x, y) -> (-y, x): cell y lands on -y - 1
    t[0, 3] = q[:, 0].min() + ref[:, 1].max() + 1
    t[1, 3] = q[:, 1].min() - ref[:, 0].min()
    fit = fit_target(obj, query, t, ground=0)
    assert fit.fast_path and fit.fallback is None
    assert fit.changed == {} and fit.shift == (0, 0) and np.array_equal(fit.grid, query)


def test_a_general_pose_takes_the_sampled_path():
    obj = find("house_1")
    t = np.eye(4)
    a = 0.05
    t[:3, :3] = 1.1 * np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    t[:3, 3] = [-2.3, 1.7, 0.0]
    query = target_grid(obj.assembly.occupancy, t, (48, 48, 48), ground=0, warn=False).grid
    fit = fit_target(obj, query, t, ground=0)
    assert not fit.fast_path and fit.fallback is None
    assert fit.changed == {} and fit.shift == (0, 0) and np.array_equal(fit.grid, query)


def test_the_scale_moves_only_when_the_config_lets_it():
    query = generate("table", scale=1.2, trials=1).occupancy  # the base table, 1.2 times larger
    fit = fit_target(find("table"), query, EYE, ground=0, config=FitConfig(scale_factors=(0.9, 1.0, 1.1, 1.2)))
    assert fit.changed == {"scale": (1.0, 1.2)} and fit.scale == 1.2 and np.array_equal(fit.grid, query)
    kept = fit_target(find("table"), query, EYE, ground=0)
    assert kept.scale == 1.0 and "scale" not in kept.changed


def test_hidden_parts_stay_as_the_matched_object_has_them():
    """The paper's chair without its backrest, from its own complete chair: the backrest the input
    does not show keeps the matched object's values (its cells cost nothing while they stay)."""
    inc = find("chair_paper_no_backrest").assembly
    fit = fit_target(find("chair_paper"), inc.occupancy, EYE, ground=0)
    assert fit.fallback is None and fit.changed == {} and fit.shift == (0, 0)


@pytest.mark.parametrize(("truth", "start", "remove", "hidden"), [
    # chair_2's backrest panel is gone: its style cannot be seen (the posts keep its height)
    ("chair_2", "chair_3", ["backrest"], {"backrest"}),
    ("table_2", "table_6", ["tabletop:0.5"], set()),
    # bench_3's backrest is gone: its height and rails went with it (its arms do not show them)
    ("bench_3", "bench", ["backrest"], {"backrest", "back_height", "rail_height"}),
])
def test_recovers_the_parameters_from_an_incomplete_variant_of_another_object(truth, start, remove, hidden):
    """Every parameter the variant shows is recovered exactly; ``hidden`` ones (held by the removed
    part) are not asserted. Parameters that make no difference to the shape (an arm height without
    armrests) are compared through the shape: the fitted target equals the truth's cells."""
    truth_obj, start_obj = find(truth), find(start)
    inc, want = _at_scale_of(truth_obj, start_obj, remove)
    fit = fit_target(start_obj, inc.occupancy, EYE, ground=0)
    assert fit.fallback is None and fit.stable is True
    assert fit.scale == _generator(start_obj)["scale"]
    start_differs = {k for k in want if fit.start_params[k] != want[k]} - hidden
    assert start_differs, "the start must differ from the truth for the test to mean anything"
    wrong = {k: (fit.params[k], want[k]) for k in start_differs if fit.params[k] != want[k]}
    inert = {k for k in wrong if _same_shape(truth_obj.category, fit.scale, fit.params, k, want[k])}
    assert set(wrong) - inert == set(), wrong
    assert fit.score > fit.start_score


def _same_shape(category, scale, params, key, value) -> bool:
    gen = GENERATORS[category]
    return np.array_equal(gen(scale, **params).occupancy, gen(scale, **{**params, key: value}).occupancy)


def test_the_fitted_target_of_a_stable_input_stands():
    truth, start = find("chair_2"), find("chair_3")
    inc, _ = _at_scale_of(truth, start, ["backrest"])
    assert analyze(inc).stable
    fit = fit_target(start, inc.occupancy, EYE, ground=0)
    assert fit.stable is True and fit.fallback is None and fit.checks >= 1 and fit.bricks
    shape = GENERATORS["chair"](fit.scale, **fit.params)
    asm = legolize(shape, seed=0, trials=FitConfig().legolize_trials, grid_size=shape.size)
    assert asm.metadata["legolize"]["floating"] == 0 and analyze(asm).stable


def test_fixed_cells_stay_in_the_target_and_count_as_input():
    obj = find("chair_3")
    occ = obj.assembly.occupancy
    fixed = np.zeros_like(occ)
    fixed[2:6, 2:6, 0:3] = True  # a foreign part beside the chair, off its cells
    assert not (fixed & occ).any()
    fit = fit_target(obj, occ | fixed, EYE, ground=0, fixed=fixed)
    assert fit.grid[fixed].all()
    assert fit.changed == {} and np.array_equal(fit.grid, occ | fixed)
    assert fit.counts["covered"] == fit.counts["input"] == np.count_nonzero(occ | fixed)


def test_a_search_whose_candidates_do_not_stand_falls_back(monkeypatch):
    truth, start = find("chair_2"), find("chair_3")
    inc, _ = _at_scale_of(truth, start, ["backrest"])
    monkeypatch.setattr(fitting_module, "check_stands", lambda *a, **k: (False, "it collapses", 10))
    fit = fit_target(start, inc.occupancy, EYE, ground=0, config=FitConfig(stand_tries=2))
    assert fit.fallback and "it collapses" in fit.fallback and fit.checks == 2
    assert fit.changed == {} and fit.params == fit.start_params
    want = target_grid(start.assembly.occupancy, EYE, inc.occupancy.shape, ground=0, warn=False).grid
    assert np.array_equal(fit.grid, want) and fit.score == fit.start_score


def test_the_search_limits_end_it_early_and_say_so():
    truth, start = find("chair_2"), find("chair_3")
    inc, _ = _at_scale_of(truth, start, ["backrest"])
    fit = fit_target(start, inc.occupancy, EYE, ground=0, config=FitConfig(max_evaluations=5))
    assert fit.search["stopped"] == "max_evaluations" and fit.evaluations == 5
    assert fit.fallback is None and fit.score >= fit.start_score


def test_a_reference_without_generator_metadata_falls_back():
    asm = find("chair_3").assembly.copy()
    asm.metadata = {}
    fit = fit_target(asm, asm.occupancy, EYE, ground=0)
    assert fit.fallback and "generator metadata" in fit.fallback
    assert np.array_equal(fit.grid, asm.occupancy)


def test_bad_arguments_are_refused():
    obj = find("chair_3")
    occ = obj.assembly.occupancy
    with pytest.raises(ValueError, match="bool occupancy grid"):
        fit_target(obj, occ.astype(np.uint8), EYE)
    with pytest.raises(ValueError, match="bool occupancy grid"):
        fit_target(obj, occ[0], EYE)
    with pytest.raises(ValueError, match="empty"):
        fit_target(obj, np.zeros_like(occ), EYE)
    with pytest.raises(ValueError, match="fixed grid"):
        fit_target(obj, occ, EYE, fixed=np.zeros((4, 4, 4), dtype=bool))
    with pytest.raises(ValueError, match="4x4"):
        fit_target(obj, occ, np.eye(3))
    with pytest.raises(ValueError, match="4x4"):
        fit_target(obj, occ, np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="library object or an Assembly"):
        fit_target("chair_3", occ, EYE)
    with pytest.raises(ValueError, match="FitConfig"):
        fit_target(obj, occ, EYE, config={"sweeps": 1})


# --------------------------------------------------------------------------- config, record, key
@pytest.mark.parametrize(("field", "value"), [
    ("lambda_under", -0.1), ("lambda_in", float("nan")), ("lambda_out", float("inf")), ("lambda_in", "0.1"),
    ("lambda_out", True), ("sweeps", 0), ("sweeps", 1.5), ("sweeps", True), ("shift_radius", -1),
    ("shift_radius", 9), ("scale_factors", ()), ("scale_factors", (0.0,)), ("scale_factors", "1.0"),
    ("scale_factors", (float("nan"),)), ("legolize_trials", 0), ("stand_tries", 0), ("max_evaluations", 0),
    ("time_budget", 0), ("time_budget", -1.0), ("time_budget", float("inf")),
])
def test_bad_config_values_are_refused(field, value):
    with pytest.raises(ValueError, match=f"FitConfig.{field}:"):
        FitConfig(**{field: value})


def test_config_is_frozen_and_takes_lists():
    cfg = FitConfig(scale_factors=[0.9, 1.0, 1.1])
    assert cfg.scale_factors == (0.9, 1.0, 1.1)
    with pytest.raises(AttributeError):
        cfg.sweeps = 2  # type: ignore[misc]


def test_the_record_reads_back_and_a_damaged_one_is_refused():
    truth, start = find("chair_2"), find("chair_3")
    inc, _ = _at_scale_of(truth, start, ["backrest"])
    fit = fit_target(start, inc.occupancy, EYE, ground=0)
    record = json.loads(json.dumps(fit.to_record()))
    back = FittedTarget.from_record(record)
    assert np.array_equal(back.grid, fit.grid)
    assert back.summary() == fit.summary() and back.changed == fit.changed
    for damage, match in [
        ({"version": 99}, "version"),
        ({"score": "high"}, "score"),
        ({"grid": {**record["grid"], "bits": record["grid"]["bits"][:-8]}}, "grid.bits"),
        ({"grid": {**record["grid"], "shape": [48, 48]}}, "grid.shape"),
        ({"changed": {"width": [1]}}, "changed"),
    ]:
        with pytest.raises(ValueError, match=match):
            FittedTarget.from_record({**record, **damage})
    with pytest.raises(ValueError, match="missing field 'params'"):
        FittedTarget.from_record({k: v for k, v in record.items() if k != "params"})


def test_the_cache_key_changes_with_every_input():
    obj = find("chair_3")
    q = make_incomplete(obj.assembly, ["backrest"]).occupancy
    key = fit_key(q, obj, EYE, FitConfig())
    assert len(key) == 64 and key == fit_key(q.copy(), obj, EYE.copy(), FitConfig())
    other_q = q.copy()
    other_q[0, 0, 0] = True
    moved = EYE.copy()
    moved[0, 3] = 0.01
    nudged = EYE.copy()
    nudged[0, 3] = 1e-9  # below the stated tolerance (6 decimals): the same transform
    edited = obj.assembly.copy()
    edited.metadata = {**edited.metadata, "generator": {**edited.metadata["generator"], "seed": 5}}
    fixed = np.zeros_like(q)
    fixed[0, 0, 0] = True
    variants = [
        fit_key(other_q, obj, EYE), fit_key(q, find("chair_4"), EYE), fit_key(q, edited, EYE),
        fit_key(q, obj, moved), fit_key(q, obj, EYE, FitConfig(lambda_in=0.2)), fit_key(q, obj, EYE, FitConfig(sweeps=2)),
        fit_key(q, obj, EYE, ground=0), fit_key(q | fixed, obj, EYE, fixed=fixed),
    ]
    assert key not in variants and len(set(variants)) == len(variants)
    assert fit_key(q, obj, nudged) == key
