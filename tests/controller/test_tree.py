"""The main tree's interface to the loop: begin a task, tick, read its outcome, end it."""

from __future__ import annotations

import pytest

from instructo.controller.tree import MainTree, Outcome, Progress
from instructo.skills.execution import Execution
from instructo.skills.steps import Step

from ..fakes import FakeRobot

SUCK = Step("Gripper", "Suction on", {"suction": True})
UP = Step("Cartesian", "Up", {"target": {"frame": "tip", "translation": [0, 0, 0.05]}})


def test_a_task_runs_to_its_outcome_and_progress_follows_the_step_counter():
    tree = MainTree(FakeRobot(ticks=1))
    tree.begin(Execution(4, "x()", [SUCK, UP], {}))
    assert tree.progress() == Progress(4, "x()", 0, 2) and tree.outcome() is None
    for _ in range(10):
        tree.tick()
        if tree.outcome() is not None:
            break
    assert tree.outcome() == Outcome(True) and tree.progress() == Progress(4, "x()", 2, 2)
    steps = tree.end()
    assert steps is not None and [s.name for s in steps] == ["Suction on", "Up"]
    assert tree.progress() is None and tree.outcome() is None and tree.end() is None


def test_a_failed_step_is_the_outcome_with_its_reason():
    robot = FakeRobot(ticks=1)
    robot.fail_next["gripper"] = "no air"
    tree = MainTree(robot)
    tree.begin(Execution(1, "x()", [SUCK], {}))
    for _ in range(5):
        tree.tick()
    assert tree.outcome() == Outcome(False, "step 1/1 'Suction on' failed: Gripper goal aborted: no air")


def test_end_interrupts_the_running_goal_and_lowers_every_flag():
    robot = FakeRobot(ticks=10**9)
    tree = MainTree(robot)
    tree.begin(Execution(1, "x()", [UP], {}))
    tree.tick()
    tree.tick()
    goal = robot.cartesian.active
    assert goal is not None and not goal.done()
    assert tree.end() == []  # nothing finished
    assert goal.cancel_requested and not any(slot.enabled for slot in tree.slots.values())


def test_one_task_at_a_time():
    tree = MainTree(FakeRobot())
    tree.begin(Execution(1, "x()", [SUCK], {}))
    with pytest.raises(RuntimeError, match="task 1 is still running"):
        tree.begin(Execution(2, "y()", [SUCK], {}))
