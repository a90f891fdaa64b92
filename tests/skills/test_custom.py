from __future__ import annotations

import pytest

from instructo.api.commands import BUILT_IN_SKILLS
from instructo.errors import ValidationError
from instructo.kg.records import SkillKind, TaskRecord, TaskStatus
from instructo.skills.custom import skill_from_tasks
from instructo.skills.steps import flatten

LIBRARY = {s.name: s for s in BUILT_IN_SKILLS}


def task(seq: int, skill: str, signature: str, params: dict, objects=(), status=TaskStatus.SUCCEEDED) -> TaskRecord:
    return TaskRecord(
        element_id=100 + seq,
        seq=seq,
        skill=skill,
        signature=signature,
        agent="panda",
        params=params,
        objects=tuple(objects),
        status=status,
        reason="",
        timestamp=0.0,
        time_iso="",
    )


ALIGN_HISTORY = [
    task(1, "pickup_brick", "pickup_brick('yellow', offset=3)", {"offset": 0.03}, [("target", "yellow")]),
    task(
        2,
        "move_by_object",
        "move_by_object('red', translation=[0, -10, 8])",
        {"translation": [0.0, -0.1, 0.08]},
        [("reference", "red")],
    ),
    task(3, "drop_brick", "drop_brick(offset=3)", {"offset": 0.03, "orientation": [0.0, 0.0, 0.0]}),
]


def test_history_becomes_an_object_centric_skill_with_roles():
    skill = skill_from_tasks("AlignBrick", ALIGN_HISTORY, LIBRARY, colors={"yellow": "yellow", "red": "red"})
    assert skill.kind is SkillKind.CUSTOM and skill.roles == ("yellow", "red")
    assert skill.learned_from == (101, 102, 103)
    assert [c.name for c in skill.children] == [t.signature for t in ALIGN_HISTORY]
    steps = flatten(skill.children)
    assert [s.base_skill for s in steps] == [
        "Perception",
        "Cartesian",
        "Gripper",
        "Cartesian",
        "Gripper",
        "Cartesian",  # pickup
        "Perception",
        "Cartesian",  # move_by_object: clear (rise if the tip is low), then move
        "Cartesian",
        "Cartesian",
        "Gripper",
        "Cartesian",  # drop
    ]
    assert steps[7].data["target"] == {
        "frame": "clear", "object": "red", "offset": [0.0, -0.1, 0.08], "clearance": 0.03, "travel": "clear"
    }
    move = steps[8].data["target"]
    # an object-relative target, not the absolute pose of the day it was recorded
    assert move == {"frame": "object", "object": "red", "offset": [0.0, -0.1, 0.08], "style": "keep"}
    assert steps[0].data == {"object": "yellow"}
    assert skill.signature == "do_skill_from_library('AlignBrick', {'yellow': ..., 'red': ...})"


def test_a_saved_custom_skill_can_itself_be_saved_with_its_roles_mapped():
    align = skill_from_tasks("AlignBrick", ALIGN_HISTORY, LIBRARY)
    again = task(
        4,
        "AlignBrick",
        "do_skill_from_library('AlignBrick', {...})",
        {},
        [("yellow", "orange"), ("red", "green")],
    )
    twice = skill_from_tasks("AlignTwice", [again], {**LIBRARY, "AlignBrick": align})
    assert twice.roles == ("orange", "green")
    assert flatten(twice.children)[0].data == {"object": "orange"}


@pytest.mark.parametrize("status", [TaskStatus.FAILED, TaskStatus.STOPPED, TaskStatus.QUEUED])
def test_only_succeeded_tasks_can_be_saved(status: TaskStatus):
    history = [*ALIGN_HISTORY[:2], task(3, "drop_brick", "drop_brick(offset=3)", {}, status=status)]
    with pytest.raises(ValidationError, match=rf"#3 drop_brick\(offset=3\) is {status.value}"):
        skill_from_tasks("AlignBrick", history, LIBRARY)


def test_meta_tasks_have_nothing_to_save():
    with pytest.raises(ValidationError, match="has no robot steps"):
        skill_from_tasks("X", [task(1, "show_last_n_tasks", "show_last_n_tasks(3)", {"n": 3})], LIBRARY)
    with pytest.raises(ValidationError, match="no tasks to save"):
        skill_from_tasks("X", [], LIBRARY)


def test_a_saved_step_keeps_the_travel_it_was_taught_with():
    history = [
        task(
            1,
            "move_hand",
            "move_hand(translation=[0, 0, 5], travel='direct')",
            {"translation": [0, 0, 0.05], "orientation": [0, 0, 0], "travel": "direct"},
        ),
        task(2, "move_by_object", "move_by_object('red')", {"translation": [0, 0, 0.08]}, [("reference", "red")]),
    ]
    skill = skill_from_tasks("Moves", history, LIBRARY)
    # (move_by_object's "Clear" rise, straight up first when the tip is low, is not a taught move)
    moves = [s for s in flatten(skill.children) if s.base_skill == "Cartesian" and s.name != "Clear"]
    assert [s.data["travel"] for s in moves] == ["direct", "clear"]  # the second: the library's default
