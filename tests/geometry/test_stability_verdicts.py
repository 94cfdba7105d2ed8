"""The verdict rules as objects: the registry, the lookup at the boundary, and the same answers by name or object."""

from __future__ import annotations

import pickle

import pytest
from assemblycomplete.geometry import Assembly, Brick
from assemblycomplete.geometry.stability import (
    LOWER_BOUND,
    RULES,
    STABLELEGO,
    VERDICT_RULES,
    IncrementalStability,
    VerdictRule,
    analyze,
    verdict_rule,
)
from assemblycomplete.geometry.stability.oracle import oracle_analyze

GRID = (12, 12, 8)


def overhang() -> Assembly:
    """A 1x4 on one 1x1 post at its end: StableLego's optimum collapses it."""
    return Assembly(GRID, [Brick("1x1", 0, 0, 0), Brick("1x4", 0, 0, 1, 0), Brick("2x2", 6, 6, 0)])


def test_the_registry_names_each_rule_once_default_first():
    assert RULES == ("stablelego", "lower_bound") and tuple(VERDICT_RULES) == RULES
    assert VERDICT_RULES["stablelego"] is STABLELEGO and VERDICT_RULES["lower_bound"] is LOWER_BOUND
    for name, rule in VERDICT_RULES.items():
        assert isinstance(rule, VerdictRule) and rule.name == name
        assert verdict_rule(name) is rule and verdict_rule(rule) is rule
        assert pickle.loads(pickle.dumps(rule)) is rule


def test_each_rule_carries_the_behaviour_the_name_branches_chose():
    assert (STABLELEGO.canonical_default, STABLELEGO.cold_ipm, STABLELEGO.feasibility) == (False, True, False)
    assert (LOWER_BOUND.canonical_default, LOWER_BOUND.cold_ipm, LOWER_BOUND.feasibility) == (True, False, True)


@pytest.mark.parametrize("bad", ["nonsense", "StableLego", None, 3])
def test_an_unknown_rule_is_refused_naming_the_known_ones(bad):
    with pytest.raises(ValueError, match="stablelego, lower_bound"):
        verdict_rule(bad)


@pytest.mark.parametrize("name", RULES)
def test_a_rule_object_gives_exactly_what_its_name_gives(name):
    asm = overhang()
    by_name = analyze(asm, rule=name, shortcuts=False)
    by_object = analyze(asm, rule=VERDICT_RULES[name], shortcuts=False)
    def answers(res):  # (everything but the timings)
        return res.stable, res.max_score, res.bricks, res.n_variables, res.n_constraints, res.objective

    assert answers(by_name) == answers(by_object)
    inc = IncrementalStability(GRID, asm.bricks, rule=VERDICT_RULES[name])
    assert inc.rule is VERDICT_RULES[name]
    assert inc.stable == by_name.stable and list(inc.collapsing()) == [b.collapses for b in by_name.bricks]
    assert oracle_analyze(asm, rule=VERDICT_RULES[name]).stable == oracle_analyze(asm, rule=name).stable
