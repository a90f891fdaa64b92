"""The one-hot chooser with 0, 1, 2 and 3 flags raised."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from instructo.controller.tree import MainTree
from instructo.skills.execution import Execution
from instructo.skills.steps import BASE_SKILLS, Step

from ..fakes import FakeRobot

STEPS = {
    "Cartesian": Step("Cartesian", "move", {"target": {"frame": "tip", "translation": [0, 0, 0.05]}}),
    "Gripper": Step("Gripper", "suction", {"suction": True}),
    "Perception": Step("Perception", "look", {"object": "target"}),
}


def raise_flags(tree: MainTree, names: list[str]) -> Execution:
    execution = Execution(1, "test()", [STEPS[n] for n in names], {"target": "red"}, step=len(names))
    tree.begin(execution)
    for name in names:
        tree.slots[name].set_up(STEPS[name], execution)
    return execution


def chooser(tree: MainTree) -> py_trees.behaviour.Behaviour:
    return tree.root.children[0]


def test_no_flag_fails_quietly_and_lets_the_custom_skill_run():
    tree = MainTree(FakeRobot())
    tree.tick()
    assert chooser(tree).status == Status.FAILURE
    assert chooser(tree).children[0].feedback_message == "no skill enabled"


@pytest.mark.parametrize("name", BASE_SKILLS)
def test_one_flag_runs_exactly_that_skill(name: str):
    robot = FakeRobot(ticks=3)
    tree = MainTree(robot)
    execution = raise_flags(tree, [name])
    tree.tick()
    assert chooser(tree).status == Status.RUNNING
    sent = {server: len(getattr(robot, server.lower()).goals) for server in ("Cartesian", "Gripper", "Perception")}
    assert sent == {n: int(n == name) for n in sent}
    while chooser(tree).status == Status.RUNNING:
        tree.tick()
    assert chooser(tree).status == Status.SUCCESS and execution.completed == 1
    assert not tree.slots[name].enabled  # the flag is lowered once the step ends


@pytest.mark.parametrize("names", [["Cartesian", "Gripper"], ["Gripper", "Perception"], list(BASE_SKILLS)])
def test_two_or_three_flags_are_refused_loudly(names: list[str]):
    robot = FakeRobot()
    tree = MainTree(robot)
    execution = raise_flags(tree, names)
    tree.tick()
    xor = chooser(tree).children[0]
    assert chooser(tree).status == Status.FAILURE
    assert xor.feedback_message == f"chooser refused: flags {', '.join(names)} are all raised; exactly one may be"
    assert execution.failure == xor.feedback_message
    assert not any(slot.enabled for slot in tree.slots.values())
    assert robot.cartesian.goals == robot.gripper.goals == robot.perception.goals == []
