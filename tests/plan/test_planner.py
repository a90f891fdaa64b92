"""The planner on blocks world, with Fast Downward running: optimal towers, clearing, refusals."""

from __future__ import annotations

import pytest

from instructo.errors import PlanningError, SkillError
from instructo.plan import Fact, FactLike, Plan, Step, plan
from tests.plan.blocks import ACTIONS, action, f, facts, on_table, tower

BRICKS = ("red", "green", "blue", "yellow", "orange", "purple")


def run(state: frozenset[Fact], p: Plan) -> frozenset[Fact]:
    """The state after ``p``'s steps, each checked to be applicable."""
    now = {(fact.predicate, fact.args) for fact in state}
    for step in p.steps:
        assert ground(step.action.pre, step) <= now, f"{step} is not applicable"
        now = (now - ground(step.action.delete, step)) | ground(step.action.add, step)
    return frozenset(Fact(predicate, args) for predicate, args in now)


def ground(facts: frozenset[FactLike], step: Step) -> set[tuple[str, tuple[str, ...]]]:
    return {(fact.predicate, tuple(step.bindings.get(arg, arg) for arg in fact.args)) for fact in facts}


@pytest.mark.parametrize(("size", "length"), [(2, 2), (3, 4), (4, 6)])
def test_a_tower_from_the_table_takes_two_actions_a_brick_but_the_bottom(size: int, length: int):
    bricks = BRICKS[:size]
    result = plan(bricks, on_table(*bricks), tower(*bricks), ACTIONS)
    assert len(result) == length
    assert result.planner == "fast-downward-opt"
    assert 0.0 < result.time_s < 10.0
    assert tower(*bricks) <= run(on_table(*bricks), result)


def test_a_three_tower_is_built_from_the_bottom_up():
    result = plan(BRICKS[:3], on_table(*BRICKS[:3]), tower("red", "green", "blue"), ACTIONS)
    assert [str(step) for step in result.steps] == [
        "pick_from_table(green)",
        "stack(green, blue)",
        "pick_from_table(red)",
        "stack(red, green)",
    ]
    assert result.steps[1].bindings == {"x": "green", "y": "blue"}
    assert result.calls() == [str(step) for step in result.steps]


def test_a_goal_that_needs_a_block_cleared_first_clears_it():
    # blue is on red; the goal puts green on red, so blue must come off first
    state = facts("hand_empty", "on(blue, red)", "on_table(red)", "on_table(green)", "clear(blue)", "clear(green)")
    result = plan(("red", "green", "blue"), state, facts("on(green, red)"), ACTIONS)
    assert [step.name for step in result.steps][:2] == ["unstack", "put_on_table"]
    assert result.steps[0].bindings == {"x": "blue", "y": "red"}
    assert len(result) == 4
    assert f("on(green, red)") in run(state, result)


def test_a_goal_already_true_needs_no_steps():
    state = on_table("red", "blue") | tower("red", "blue")
    result = plan(("red", "blue"), state, tower("red", "blue"), ACTIONS)
    assert result.steps == () and str(result) == "(nothing to do)"


def test_the_satisficing_planner_also_reaches_the_goal():
    bricks = BRICKS[:4]
    result = plan(bricks, on_table(*bricks), tower(*bricks), ACTIONS, optimal=False)
    assert result.planner == "fast-downward"
    assert tower(*bricks) <= run(on_table(*bricks), result)


def test_params_bind_to_distinct_objects_unless_told_otherwise():
    # a sloppy model (learned, say) that would hold a brick over itself: its roles x and y are distinct
    loose = action("hold_over", "x y", "holding(x)", "over(x, y); hand_empty", "holding(x)")
    grab = action("grab", "x", "hand_empty", "holding(x)", "hand_empty")
    goal = facts("over(red, red)")
    assert refusal(("red",), facts("hand_empty"), goal, (loose, grab)).kind == "unreachable"
    assert len(plan(("red",), facts("hand_empty"), goal, (loose, grab), distinct_params=False)) == 2


def refusal(*args: object, **kwargs: object) -> PlanningError:
    with pytest.raises(PlanningError) as refused:
        plan(*args, **kwargs)  # type: ignore[arg-type]
    assert isinstance(refused.value, SkillError)
    return refused.value


def test_a_goal_about_an_unknown_object_is_refused_with_the_known_ones():
    error = refusal(("red", "blue"), on_table("red", "blue"), facts("on(pink, blue)"), ACTIONS)
    assert str(error) == "unknown object 'pink' in on(pink, blue) (goal); known: blue, red"
    assert (error.kind, error.facts) == ("unknown_object", ("on(pink, blue)",))


def test_a_predicate_no_action_makes_true_is_refused_with_what_they_give():
    error = refusal(("red", "tray"), on_table("red", "tray"), facts("at(red, tray)"), ACTIONS)
    assert str(error) == "no skill makes at(red, tray) true; skills give: clear, hand_empty, holding, on, on_table"
    assert error.kind == "no_skill"


def test_a_goal_in_a_circle_is_refused_before_planning_naming_the_facts():
    error = refusal(("red", "blue"), on_table("red", "blue"), facts("on(red, blue)", "on(blue, red)"), ACTIONS)
    assert error.kind == "contradictory"
    assert sorted(error.facts) == ["on(blue, red)", "on(red, blue)"]
    assert "on(red, blue)" in str(error) and "on(blue, red)" in str(error) and "circle of on" in str(error)
    longer = facts("on(red, green)", "on(green, blue)", "on(blue, red)", "on(yellow, red)")
    error = refusal(("red", "green", "blue", "yellow"), on_table("red", "green", "blue", "yellow"), longer, ACTIONS)
    assert sorted(error.facts) == ["on(blue, red)", "on(green, blue)", "on(red, green)"]


def test_a_brick_on_itself_is_a_circle():
    assert refusal(("red",), on_table("red"), facts("on(red, red)"), ACTIONS).facts == ("on(red, red)",)


def test_an_unreachable_goal_says_so_naming_the_goal_facts():
    # two bricks on one: no circle, but no action can get there
    goal = facts("on(red, blue)", "on(green, blue)")
    error = refusal(("red", "green", "blue"), on_table("red", "green", "blue"), goal, ACTIONS)
    assert error.kind == "unreachable"
    assert str(error).startswith("the goal on(green, blue), on(red, blue) cannot be reached from the state")
    assert error.facts == ("on(green, blue)", "on(red, blue)")


def test_a_predicate_with_two_arities_is_refused():
    error = refusal(("red", "blue"), on_table("red", "blue"), facts("on(red)"), ACTIONS)
    assert error.kind == "bad_arity"
    assert "on takes 1 argument(s) in on(red) but 2 in" in str(error) or "on takes 2" in str(error)


def test_an_action_over_a_name_that_is_neither_param_nor_object_is_refused():
    stray = action("put", "x", "holding(x)", "at(x, tray)", "holding(x)")
    error = refusal(("red",), facts("holding(red)"), facts("at(red, bin)"), (stray,))
    assert error.kind == "bad_action"
    assert str(error) == "skill put's at(x, tray) names 'tray', neither one of its params (x) nor an object"


def test_an_action_may_name_an_object_as_a_constant():
    put = action("put", "x", "holding(x)", "at(x, tray); hand_empty", "holding(x)")
    result = plan(("red", "tray"), facts("holding(red)"), facts("at(red, tray)"), (put,))
    assert [str(step) for step in result.steps] == ["put(red)"]


def test_two_actions_of_one_name_are_refused():
    assert refusal(("red",), on_table("red"), facts("holding(red)"), (*ACTIONS, ACTIONS[0])).kind == "bad_action"


def test_the_package_exports_exactly_its_interface():
    import instructo.plan

    assert sorted(instructo.plan.__all__) == sorted(
        ["ACYCLIC", "FORMS", "ActionLike", "Fact", "FactLike", "Plan", "Step", "check", "parse_goal", "plan", "show"]
    )
    assert all(hasattr(instructo.plan, name) for name in instructo.plan.__all__)
