"""The three base skills (Table IV) as behaviour trees (Fig. 5).

    <Skill> (Selector, with memory)
     ├─ <Skill> done?          post-condition: SUCCESS at once if it already holds
     └─ <Skill> run (Sequence, with memory)
         ├─ <Skill> ready?     pre-condition: the step's checks hold and its goal can be set up
         ├─ <Skill> controller sends the goal to the robot's action server; RUNNING until the result
         └─ <Skill> verified?  post-condition again: the step succeeds only if it now holds

Every leaf's ``update()`` returns at once: robot work runs as an action, polled each tick,
and the conditions read the robot's record taken for the tick from the world model (``RobotView``). A leaf that fails
writes why on the slot; the task's failure reason is that sentence.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import py_trees
from py_trees.common import Status

from instructo.errors import SkillError
from instructo.geometry import Pose
from instructo.robot.interface import (
    ActionClient,
    CartesianGoal,
    GoalHandle,
    GoalStatus,
    GripperGoal,
    PerceivedObject,
)
from instructo.skills.execution import RobotView, SkillSlot
from instructo.skills.steps import CARTESIAN, CONDITIONS, GRIPPER, PERCEPTION, Condition

# A move has arrived within these; a little looser than a robot's own goal tolerance (2 mm), so that
# a goal the robot reports reached is verified as reached after it settles.
POSITION_TOLERANCE = 0.0025  # m
ANGLE_TOLERANCE = math.radians(1.5)

# Why the camera may not see an object that is still there: something in front of it.
HIDDEN = ("occluded", "not_visible")

# The action server of one base skill; the slot's set-up step decides which goal it is sent.
BaseSkillClient = ActionClient[Any, object, object]


def check_condition(condition: Condition, view: RobotView, roles: Mapping[str, str]) -> str | None:
    """None if ``condition`` holds now, else why not, in words (naming what is held).

    A condition about a role (Holding? the target) is about the object the task gives that role."""
    held = view.held_object
    wanted = None
    if condition.role is not None:
        wanted = roles.get(condition.role)
        if wanted is None:
            return f"{condition} needs an object for role {condition.role!r}; the task gives {dict(roles)}"
    if condition.check == "holding":
        if held is None:
            return "the gripper holds nothing" + ("" if wanted is None else f", not {wanted}")
        if wanted is not None and held != wanted:
            return f"the gripper holds {held}, not {wanted}"
        return None
    if condition.check == "not_holding":
        if held is None or (wanted is not None and held != wanted):
            return None
        return f"the gripper already holds {held}"
    return f"unknown check {condition.check!r} (known: {sorted(CONDITIONS)})"


def post_condition_gap(slot: SkillSlot, view: RobotView) -> str | None:
    """None if the set-up step's post-condition holds, else what is missing."""
    step = slot.step
    assert step is not None and slot.execution is not None
    goal = slot.goal(view)
    if slot.base_skill == CARTESIAN:
        assert isinstance(goal, CartesianGoal)
        grasped_early = goal.stop_on_grasp and view.holding
        if not grasped_early:
            gap = _pose_gap(view.tip, goal.target)
            if gap:
                return gap
    elif slot.base_skill == GRIPPER:
        assert isinstance(goal, GripperGoal)
        if view.suction != goal.suction:
            return f"suction is {'on' if view.suction else 'off'}"
        if goal.suction and goal.wait_for_grasp and not view.holding:
            return "nothing is grasped"
        if not goal.suction and view.holding:
            return f"{view.held_object} is still held"
    elif slot.base_skill == PERCEPTION:
        role = step.data["object"]
        if not isinstance(slot.result_value, PerceivedObject) or role not in slot.execution.perceived:
            return f"{role!r} not located yet"
    for condition in step.postconditions:
        gap = check_condition(condition, view, slot.execution.roles)
        if gap:
            return gap
    return None


def _pose_gap(tip: Pose, target: Pose) -> str | None:
    distance, angle = tip.distance_to(target), tip.angle_to(target)
    if distance > POSITION_TOLERANCE or angle > ANGLE_TOLERANCE:
        return f"the tip is {distance * 1000:.1f} mm and {math.degrees(angle):.1f} deg from its target"
    return None


class PostCondition(py_trees.behaviour.Behaviour):
    """SUCCESS when the step's post-condition holds; in ``verify`` mode a failure is the step's failure.

    It reads the tick's record of the robot (in the world model) and never the robot. Verifying
    needs a reading taken after the action's result: when the tick's reading is older, it stays
    RUNNING and asks the view for a fresh one, which the tree's owner takes before ticking again.
    """

    def __init__(self, name: str, slot: SkillSlot, view: RobotView, *, verify: bool = False) -> None:
        super().__init__(name)
        self.slot, self.view, self.verify = slot, view, verify

    def update(self) -> Status:
        if self.verify and self._reading_predates_result():
            self.view.want_fresh()
            self.feedback_message = "waiting for a reading taken after the result"
            return Status.RUNNING
        try:
            gap = post_condition_gap(self.slot, self.view)
        except SkillError as exc:
            gap = str(exc)
        if gap is None:
            self.feedback_message = "holds"
            return Status.SUCCESS
        self.feedback_message = gap
        if self.verify:
            self.slot.failure_reason = f"post-condition not met: {gap}"
        return Status.FAILURE

    def _reading_predates_result(self) -> bool:
        """The tick's observation was taken before the action's result arrived (in this same tick)."""
        return self.slot.result_stamp is not None and self.view.stamp <= self.slot.result_stamp


class PreCondition(py_trees.behaviour.Behaviour):
    """SUCCESS when the step's checks hold and its goal can be set up from what is known."""

    def __init__(self, name: str, slot: SkillSlot, view: RobotView) -> None:
        super().__init__(name)
        self.slot, self.view = slot, view

    def update(self) -> Status:
        step = self.slot.step
        assert step is not None and self.slot.execution is not None
        for condition in step.preconditions:
            gap = check_condition(condition, self.view, self.slot.execution.roles)
            if gap:
                self.slot.failure_reason = f"pre-condition not met: {gap}"
                self.feedback_message = gap
                return Status.FAILURE
        try:
            self.slot.goal(self.view)
        except SkillError as exc:
            self.slot.failure_reason = str(exc)
            self.feedback_message = str(exc)
            return Status.FAILURE
        self.feedback_message = "ready"
        return Status.SUCCESS


class ActionController(py_trees.behaviour.Behaviour):
    """Sends the step's goal to the robot's action server and follows it to its result.

    ``hold`` (a pause) cancels the goal, so the robot stops where it is, and keeps the step as it was
    set up; ``go_on`` sends the same goal again once the cancelled one has ended (a move: to the same
    target, from where the tip stopped). The tree is not ticked in between."""

    def __init__(self, name: str, slot: SkillSlot, view: RobotView, client: BaseSkillClient) -> None:
        super().__init__(name)
        self.slot, self.view, self.client = slot, view, client
        self.handle: GoalHandle[object, object] | None = None
        self._held: GoalHandle[object, object] | None = None  # the goal a pause cancelled
        self._refused: str | None = None  # why the goal could not be sent again after a pause

    def initialise(self) -> None:
        self._held, self._refused = None, None
        self.handle = self.client.send_goal(self.slot.goal(self.view))

    def hold(self) -> GoalHandle[object, object] | None:
        """Cancel the running goal (the robot holds still where it is); the handle cancelled, or None
        if no goal of this controller is running."""
        if self.status != Status.RUNNING or self.handle is None or self.handle.done() or self._held is not None:
            return None
        self._held = self.handle
        self.handle.cancel()
        return self._held

    def go_on(self) -> bool:
        """After ``hold``: send the goal again (unless it ended on its own first: that result stands);
        False while the cancelled goal has not ended yet (the server takes one goal at a time)."""
        held = self._held
        if held is None:
            return True
        result = held.result(timeout=0)
        if result is None:
            return False
        self._held = None
        if result.status is GoalStatus.PREEMPTED:
            try:
                self.handle = self.client.send_goal(self.slot.resumed_goal(self.view))
            except SkillError as exc:
                self._refused = f"after the pause: {exc}"
        return True

    def update(self) -> Status:
        assert self.handle is not None
        if self._refused is not None:
            self.slot.failure_reason = self.feedback_message = self._refused
            return Status.FAILURE
        result = self.handle.result(timeout=0)
        if result is None:
            feedback = self.handle.feedback
            progress = getattr(feedback, "progress", None)
            self.feedback_message = f"{progress:.0%}" if progress is not None else self.handle.status.value
            return Status.RUNNING
        if result.succeeded:
            self.slot.result_value, self.slot.result_stamp = result.value, self.view.stamp
            if isinstance(result.value, PerceivedObject) and self.slot.step is not None:
                assert self.slot.execution is not None  # what it saw: the object's latest sighting
                self.view.world.sighted(result.value, self.view.observation)
                self.slot.execution.perceived[self.slot.step.data["object"]] = result.value
            self.feedback_message = "succeeded"
            return Status.SUCCESS
        recalled = self._recall(result.code)
        if recalled is not None:
            self.slot.result_value, self.slot.result_stamp = recalled[0], self.view.stamp
            self.slot.note = self.feedback_message = f"{result.reason.rstrip('.')}: {recalled[1]}"
            return Status.SUCCESS
        self.slot.failure_reason = f"{self.slot.base_skill} goal {result.status.value}: {result.reason}"
        self.feedback_message = self.slot.failure_reason
        return Status.FAILURE

    def _recall(self, code: str) -> tuple[PerceivedObject, str] | None:
        """A Perception goal that could not see its object because something is in front of it
        takes the object's last camera sighting from the world model (``RobotView.recall``)."""
        if self.slot.base_skill != PERCEPTION or code not in HIDDEN or self.slot.step is None:
            return None
        assert self.slot.execution is not None
        role = self.slot.step.data["object"]
        recalled = self.view.recall(self.slot.execution, role)
        if recalled is not None:
            self.slot.execution.perceived[role] = recalled[0]
        return recalled

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.handle is not None and not self.handle.done():
            self.handle.cancel()  # interrupted (stop, or a higher priority took over)
        if new_status == Status.INVALID:
            self.handle = None


def base_skill_tree(slot: SkillSlot, view: RobotView, client: BaseSkillClient) -> py_trees.behaviour.Behaviour:
    """Fig. 5 for one base skill."""
    name = slot.base_skill
    run = py_trees.composites.Sequence(
        f"{name} run",
        memory=True,
        children=[
            PreCondition(f"{name} ready?", slot, view),
            ActionController(f"{name} controller", slot, view, client),
            PostCondition(f"{name} verified?", slot, view, verify=True),
        ],
    )
    return py_trees.composites.Selector(name, memory=True, children=[PostCondition(f"{name} done?", slot, view), run])
