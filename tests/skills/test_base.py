"""The base skills' conditions never wait for the robot: they read the tick's observation."""

from __future__ import annotations

from py_trees.common import Status

from instructo.controller.tree import MainTree
from instructo.robot.interface import Observation
from instructo.skills.base import PostCondition
from instructo.skills.execution import Execution, RobotView, SkillSlot
from instructo.skills.steps import Step

from ..fakes import FakeRobot

SUCK = Step("Gripper", "Suction on", {"suction": True})


class CountingRobot(FakeRobot):
    def __init__(self) -> None:
        super().__init__(ticks=1)
        self.observed = 0

    def observe(self) -> Observation:
        self.observed += 1
        return super().observe()


def set_up(robot: FakeRobot) -> tuple[SkillSlot, RobotView]:
    slot, view = SkillSlot("Gripper"), RobotView(robot)
    slot.set_up(SUCK, Execution(1, "x()", [SUCK], {}, step=1))
    return slot, view


def test_verifying_on_a_reading_older_than_the_result_waits_for_a_fresh_one_without_reading():
    robot = CountingRobot()
    slot, view = set_up(robot)
    robot.suction = True  # the action ended: suction is on, but the tick's reading predates that
    slot.result_stamp = view.stamp
    verify = PostCondition("verified?", slot, view, verify=True)
    observed = robot.observed
    verify.tick_once()
    assert verify.status == Status.RUNNING and view.fresh_wanted
    assert robot.observed == observed  # update() did not ask the robot
    view.refresh()
    verify.tick_once()
    assert verify.status == Status.SUCCESS and robot.observed == observed + 1


def test_verifying_reads_the_ticks_observation_and_fails_on_what_it_shows():
    robot = CountingRobot()
    slot, view = set_up(robot)
    slot.result_stamp = view.stamp
    view.refresh()  # a reading after the result, with suction still off
    verify = PostCondition("verified?", slot, view, verify=True)
    verify.tick_once()
    assert verify.status == Status.FAILURE and slot.failure_reason == "post-condition not met: suction is off"


def test_a_step_whose_action_ends_is_verified_in_the_same_control_cycle():
    robot = CountingRobot()
    tree = MainTree(robot)
    execution = Execution(1, "x()", [SUCK], {})
    tree.begin(execution)
    tree.tick()  # Algorithm 1 sets the step up
    before = robot.observed
    tree.tick()  # the goal is sent, its result arrives, and the tree ticks again on a fresh reading
    assert execution.succeeded and execution.results[0].status == "succeeded"
    assert robot.observed == before + 2


def test_conditions_about_a_role_are_about_the_object_playing_it():
    from instructo.skills.base import check_condition
    from instructo.skills.steps import Condition

    robot = FakeRobot({"red": (0.5, 0.2, 0.025), "blue": (0.5, -0.2, 0.025)})
    robot.held = "blue"
    view = RobotView(robot)
    roles = {"target": "red"}
    assert check_condition(Condition("holding"), view, roles) is None  # holding any object
    assert check_condition(Condition("holding", "target"), view, roles) == "the gripper holds blue, not red"
    assert check_condition(Condition("not_holding"), view, roles) == "the gripper already holds blue"
    assert check_condition(Condition("not_holding", "target"), view, roles) is None
    robot.held = None
    view.refresh()
    assert check_condition(Condition("holding", "target"), view, roles) == "the gripper holds nothing, not red"
    assert "needs an object for role 'target'" in str(check_condition(Condition("holding", "target"), view, {}))
