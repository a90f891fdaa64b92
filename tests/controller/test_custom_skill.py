"""Algorithm 1, step by step, in the main tree (Fig. 4)."""

from __future__ import annotations

from py_trees.common import Status

from instructo.controller.tree import MainTree
from instructo.skills.execution import Execution
from instructo.skills.steps import Condition, Step

from ..fakes import FakeRobot

LOOK = Step("Perception", "Locate", {"object": "target"})
ABOVE = Step("Cartesian", "Above", {"target": {"frame": "object", "object": "target", "offset": [0, 0, 0.03]}})
SUCK = Step("Gripper", "Suction on", {"suction": True})


def test_each_tick_sets_up_the_next_step_then_the_chooser_runs_it():
    robot = FakeRobot(ticks=1)
    tree = MainTree(robot)
    execution = Execution(7, "x()", [LOOK, ABOVE, SUCK], {"target": "red"})
    tree.begin(execution)
    custom = tree.root.children[1].children[1]
    flags = []
    for _ in range(20):
        tree.tick()
        flags.append(tuple(name for name, slot in tree.slots.items() if slot.enabled))
        if execution.succeeded:
            break
    # Algorithm 1 raised one flag per step, in order, each run by the chooser on the next tick
    raised = [f for f in flags if f]
    assert [f[0] for f in dict.fromkeys(raised)] == ["Perception", "Cartesian", "Gripper"]
    assert execution.succeeded and execution.step == 3 and execution.remaining == 0
    assert [r.name for r in execution.results] == ["Locate", "Above", "Suction on"]
    # the move went 3 cm above the perceived key point
    assert robot.cartesian.goals[0].target.translation == (0.55, 0.20, 0.08)
    assert custom.status in (Status.SUCCESS, Status.INVALID)


def test_step_counter_stops_at_the_end_and_guard_turns_false():
    tree = MainTree(FakeRobot(ticks=1))
    execution = Execution(1, "x()", [SUCK], {})
    tree.begin(execution)
    tree.tick()  # set up
    assert tree.slots["Gripper"].enabled and execution.step == 1
    tree.tick()  # run
    tree.tick()
    assert execution.succeeded
    assert tree.tick() == Status.FAILURE  # n = 0: neither subtree has anything to do


def test_unknown_step_type_returns_false():
    tree = MainTree(FakeRobot())
    execution = Execution(1, "x()", [Step("Teleport", "beam me", {})], {})
    tree.begin(execution)
    tree.tick()
    custom = tree.root.children[1].children[1]
    assert custom.status == Status.FAILURE
    assert "uses 'Teleport', which is not a base skill" in execution.failure


def test_a_failing_step_fails_the_task_with_its_reason_and_runs_nothing_after():
    robot = FakeRobot(ticks=1)
    robot.fail_next["cartesian"] = "pose out of reach"
    tree = MainTree(robot)
    execution = Execution(1, "x()", [LOOK, ABOVE, SUCK], {"target": "red"})
    tree.begin(execution)
    for _ in range(10):
        tree.tick()
    assert execution.failure == "step 2/3 'Above' failed: Cartesian goal aborted: pose out of reach"
    assert robot.gripper.goals == []


def test_precondition_failure_names_the_missing_condition():
    tree = MainTree(FakeRobot(ticks=1))
    move = {"target": {"frame": "tip", "translation": [0, 0, 0.03]}}
    up = Step("Cartesian", "Move up", move, (Condition("holding"),))
    execution = Execution(1, "x()", [up], {})
    tree.begin(execution)
    for _ in range(4):
        tree.tick()
    assert execution.failure == "step 1/1 'Move up' failed: pre-condition not met: the gripper holds nothing"
