"""Symbolic models: the built-in planning actions, binding, and a model learned from before/after facts."""

from __future__ import annotations

import pytest

from instructo.errors import ValidationError
from instructo.kg.records import ObjectRecord, SkillKind, SkillRecord
from instructo.skills.facts import Fact
from instructo.skills.models import PlanningAction, SkillModel, built_in_actions, learn_model

OBJECTS = [ObjectRecord("red", "red", (0.04, 0.04, 0.05)), ObjectRecord("yellow", "yellow", (0.04, 0.04, 0.10))]


def facts(*texts: str) -> frozenset[Fact]:
    return frozenset(Fact.parse(t) for t in texts)


def actions() -> dict[str, PlanningAction]:
    return {a.name: a for a in built_in_actions(OBJECTS)}


def test_the_four_blocks_world_actions_and_their_instructions():
    found = actions()
    assert set(found) == {"pick_from_table", "unstack", "stack", "put_on_table"}
    assert found["stack"].calls({"x": "red", "y": "yellow"}) == [
        "move_by_object('yellow', translation=[0, 0, 8])",
        "drop_brick(offset=3)",
    ]
    assert found["pick_from_table"].calls({"x": "red"}) == ["pickup_brick('red', offset=3)"]
    assert found["unstack"].calls({"x": "red", "y": "yellow"}) == ["pickup_brick('red', offset=3)"]
    assert found["put_on_table"].calls({"x": "yellow", "beside": "red"}) == [
        "move_by_object('red', translation=[0, -10, 8])",
        "drop_brick(offset=3)",
    ]
    with pytest.raises(ValidationError, match="beside"):
        found["put_on_table"].calls({"x": "red"})


def test_a_bound_action_chain_builds_a_tower():
    found = actions()
    world = facts("on_table(red)", "on_table(yellow)", "clear(red)", "clear(yellow)", "hand_empty")
    for name, mapping in (("pick_from_table", {"x": "red"}), ("stack", {"x": "red", "y": "yellow"})):
        model = found[name].model.bind(mapping)
        assert model.applicable(world), (name, model.pre - world)
        world = model.apply(world)
    assert world == facts("on(red, yellow)", "on_table(yellow)", "clear(red)", "hand_empty")
    unstack = found["unstack"].model.bind({"x": "red", "y": "yellow"})
    assert unstack.applicable(world) and Fact.parse("clear(yellow)") in unstack.apply(world)


def test_a_model_learned_from_teaching_is_over_roles_and_binds():
    skill = SkillRecord("PileBrickOnBrick", SkillKind.CUSTOM, "PileBrickOnBrick()", roles=("red", "blue"))
    before = facts("on_table(red)", "on_table(blue)", "clear(red)", "clear(blue)", "hand_empty", "clear(green)")
    after = facts("on(red, blue)", "on_table(blue)", "clear(red)", "hand_empty", "clear(green)")
    model = learn_model(skill, before, after)
    assert model.params == ("red", "blue")
    assert model.pre == before - facts("clear(green)")  # green plays no role
    assert model.add == facts("on(red, blue)") and model.delete == facts("on_table(red)", "clear(blue)")
    assert model.describe() == (
        "needs clear(blue), clear(red), hand_empty, on_table(blue), on_table(red); gives on(red, blue); "
        "takes away clear(blue), on_table(red)"
    )
    bound = model.bind({"red": "green", "blue": "yellow"})
    assert bound.add == facts("on(green, yellow)") and bound.params == ("green", "yellow")
    assert SkillModel.from_dict(model.as_dict()) == model
    with pytest.raises(ValidationError, match="skill model"):
        SkillModel.from_dict({"skill": "x"})
