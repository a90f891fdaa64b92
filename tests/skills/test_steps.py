from __future__ import annotations

import pytest

from instructo.api.commands import BUILT_IN_SKILLS
from instructo.errors import ValidationError
from instructo.kg.records import SkillNode
from instructo.skills.steps import Condition, Step, bind_tree, flatten, substitute, validate_step

PICKUP = next(s for s in BUILT_IN_SKILLS if s.name == "pickup_brick")
DROP = next(s for s in BUILT_IN_SKILLS if s.name == "drop_brick")


def test_pickup_flattens_to_base_steps_with_holding_checks():
    steps = flatten(PICKUP.children, {**PICKUP.params, "offset": 0.03})
    assert [(s.base_skill, s.name) for s in steps] == [
        ("Perception", "Locate"),
        ("Cartesian", "Approach"),
        ("Gripper", "Suction on"),
        ("Cartesian", "Descend"),
        ("Gripper", "Grasp"),
        ("Cartesian", "Move up"),
    ]
    assert steps[0].preconditions == (Condition("not_holding"),)  # Not holding? anything, before Locate
    assert steps[4].postconditions == (Condition("holding", "target"),)  # Holding? the target, before Move up
    assert steps[5].postconditions == (Condition("holding", "target"),)  # and after it
    assert steps[1].data["target"]["offset"] == [0.0, 0.0, 0.03]
    assert steps[1].data["target"]["style"] == "normal"
    for step in steps:
        validate_step(step)


def test_leading_condition_becomes_a_precondition():
    steps = flatten(DROP.children, {**DROP.params, "offset": 0.02, "orientation": [0.0, 0.0, 1.0]})
    assert steps[0].preconditions == (Condition("holding"),)  # drop_brick names no object: holding any
    assert steps[0].data["target"]["translation"] == [0.0, 0.0, -0.02]
    assert steps[0].data["target"]["rotation"] == [0.0, 0.0, 1.0]


def test_missing_parameter_is_named():
    with pytest.raises(ValidationError, match=r"needs parameter 'offset'; it was given \["):
        flatten(PICKUP.children, PICKUP.params)


def test_substitute_scales_and_recurses():
    assert substitute({"a": [{"param": "x", "scale": -2}], "b": {"param": "y"}}, {"x": 1.5, "y": "s"}) == {
        "a": [-3.0],
        "b": "s",
    }


def test_bind_tree_renames_roles_and_fills_parameters():
    bound = bind_tree(PICKUP.children, {**PICKUP.params, "offset": 0.05}, {"target": "yellow"})
    steps = flatten(bound)
    assert steps[0].data == {"object": "yellow"}
    assert steps[1].data["target"]["object"] == "yellow" and steps[1].data["target"]["offset"][2] == 0.05
    assert steps[0].roles() == ("yellow",) and steps[1].roles() == ("yellow",)
    assert steps[4].postconditions == (Condition("holding", "yellow"),)  # the condition's object is renamed too
    assert steps[5].roles() == ("yellow",)


def test_bind_tree_writes_the_velocity_each_move_ran_with():
    drop = next(s for s in BUILT_IN_SKILLS if s.name == "drop_brick")
    bound = bind_tree(drop.children, {**drop.params, "offset": 0.03, "orientation": [0.0, 0.0, 0.0]}, {})
    speeds = [s.data.get("speed") for s in flatten(bound) if s.base_skill == "Cartesian"]
    assert speeds == [0.06, 0.06]  # drop_brick's own 0.06 m/s, not the 0.10 default
    pickup = flatten(bind_tree(PICKUP.children, {**PICKUP.params, "offset": 0.03}, {"target": "red"}))
    assert [s.data.get("speed") for s in pickup if s.base_skill == "Cartesian"] == [0.10, 0.03, 0.10]


@pytest.mark.parametrize(
    "step, message",
    [
        (Step("Teleport", "x"), "base skills are"),
        (Step("Perception", "x", {}), "needs 'object'"),
        (Step("Gripper", "x", {"suction": "yes"}), "needs 'suction': true or false"),
        (Step("Cartesian", "x", {"target": {"frame": "moon"}}), "'frame' must be one of"),
        (
            Step("Cartesian", "x", {"target": {"frame": "tip", "translation": [0, 0]}}),
            "'translation' must be 3",
        ),
        (Step("Cartesian", "x", {"target": {"frame": "tip"}, "speed": -1}), "'speed' must be a positive"),
        (
            Step("Cartesian", "x", {"target": {"frame": "object", "object": "a", "style": "sideways"}}),
            "'style'",
        ),
        (Step("Gripper", "x", {"suction": True}, (Condition("levitating"),)), "known checks"),
    ],
)
def test_invalid_steps_are_refused_with_what_is_allowed(step: Step, message: str):
    with pytest.raises(ValidationError, match=message):
        validate_step(step)


def test_a_tree_of_only_conditions_is_refused():
    with pytest.raises(ValidationError, match="nothing to do"):
        flatten((SkillNode("condition", "Holding?", data={"check": "holding"}),))
