"""The state a task's run shares between the controller and its skills (no global blackboard).

``Execution`` is one task's run: its steps, Algorithm 1's step counter, the
roles perception has located, and how it ends. ``SkillSlot`` is where the
controller sets up the step a base skill runs next; its ``enabled`` flag is
the chooser's flag for that base skill. ``RobotView`` holds the robot, the world
model (``skills.world``) and the robot's record taken at the start of each tick,
so every condition in one tick sees the same state and none of them waits for
the robot. Targets are set up from the world model: where the object's latest
sighting puts it, with the affordances of its Object node.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from instructo.errors import SkillError
from instructo.geometry import Pose
from instructo.kg.records import ObjectRecord, ObservationRecord, reference_parts
from instructo.robot.interface import (
    CartesianGoal,
    GripperGoal,
    Observation,
    PerceivedObject,
    PerceptionGoal,
    Robot,
)
from instructo.skills import clearance, targets
from instructo.skills.steps import CARTESIAN, GRIPPER, PERCEPTION, Step
from instructo.skills.world import WorldModel, perceived_at


@dataclass(frozen=True)
class StepResult:
    index: int
    base_skill: str
    name: str
    status: str  # "succeeded" | "failed"
    reason: str
    duration: float  # s, wall clock
    value: Mapping[str, Any] | None = None  # what a Perception step saw (``perceived_value``)
    reported: bool = False  # the step's data says ``report``: its value is the task's value
    clearance: Mapping[str, Any] | None = None  # a Cartesian step's path check (Checked.summary)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "index": self.index,
            "base_skill": self.base_skill,
            "name": self.name,
            "status": self.status,
            "reason": self.reason,
            "duration": round(self.duration, 4),
        }
        if self.value is not None:
            out["value"] = dict(self.value)
        if self.clearance is not None:
            out["clearance"] = dict(self.clearance)
        return out


def perceived_value(seen: PerceivedObject) -> dict[str, Any]:
    """What perception saw, as plain data in metres, world frame: the object's pose as ``state()``
    gives it (``centroid``, ``orientation`` x y z w, ``held``) plus its ``key_point`` and ``affordances``."""
    return {
        "name": seen.name,
        "centroid": [float(v) for v in seen.pose.translation],
        "orientation": [float(v) for v in seen.pose.orientation],
        "held": bool(seen.held),
        "key_point": [float(v) for v in seen.key_point],
        "affordances": [[float(v) for v in point] for point in seen.affordances],
        "source": seen.source,
        **({"residual": float(seen.residual)} if seen.residual is not None else {}),
    }


@dataclass
class Execution:
    """One task's run through its steps (Algorithm 1's Task and Data, and its counter)."""

    task_id: int
    signature: str
    steps: Sequence[Step]
    roles: Mapping[str, str]  # role -> object name
    params: Mapping[str, Any] = field(default_factory=dict)
    step: int = 0  # Algorithm 1's counter: the next step to set up
    completed: int = 0
    failure: str | None = None
    # role -> what a Perception step of this task returned; targets use the world model's sighting
    # of it (the same record, read back) when the role's Object node is known (``objects``)
    perceived: dict[str, PerceivedObject] = field(default_factory=dict)
    objects: Mapping[str, ObjectRecord] = field(default_factory=dict)  # role -> its Object node
    results: list[StepResult] = field(default_factory=list)

    @property
    def remaining(self) -> int:
        """The paper's n: base skills still to run; the Custom Skill subtree runs while n > 0."""
        return 0 if self.failure else len(self.steps) - self.completed

    @property
    def succeeded(self) -> bool:
        return self.failure is None and self.completed == len(self.steps)

    def fail(self, reason: str) -> None:
        if self.failure is None:
            self.failure = reason


class RobotView:
    """The robot, the world model, and one record of the robot per tick that every condition of
    that tick reads.

    Only the tree's owner calls ``refresh`` (between ticks), so no behaviour's ``update()``
    waits for the robot. The reading goes into the world model, and the conditions read the
    robot's record back from it (``reading``: tip, suction, what is held). ``stamp`` counts the
    readings: a condition that needs a reading taken after some event (an action's result)
    compares stamps and, when the reading is older, asks with ``want_fresh()`` for the tree to be
    ticked again on a new one.
    """

    def __init__(
        self,
        robot: Robot,
        surroundings: Callable[[], clearance.Surroundings] | None = None,
        world: WorldModel | None = None,
    ) -> None:
        """``world`` None: a world model of this process only (a tree driven without a graph)."""
        self.robot = robot
        self.surroundings = surroundings  # the scene as last known, for checking paths (None: unchecked)
        self.world = world if world is not None else WorldModel(None, robot.agent.name)
        self.stamp = 0
        self.fresh_wanted = False
        self.refresh()
        self.stamp = 0

    def refresh(self) -> Observation:
        """Read the robot (this waits for it: call it between ticks, never from a behaviour)."""
        self.observation = self.robot.observe()
        self.world.note(self.observation)
        reading = self.world.robot
        assert reading is not None  # just noted
        self.reading: ObservationRecord = reading
        self.stamp += 1
        self.fresh_wanted = False
        return self.observation

    def want_fresh(self) -> None:
        """Ask for another tick, on a reading taken after this one."""
        self.fresh_wanted = True

    @property
    def tip(self) -> Pose:
        """X_WT, as the robot's record of this tick has it."""
        return Pose(self.reading.translation, self.reading.orientation)

    @property
    def suction(self) -> bool:
        return bool(self.reading.suction)

    @property
    def held_object(self) -> str | None:
        return self.reading.held_object

    @property
    def holding(self) -> bool:
        return self.held_object is not None

    def recall(self, execution: Execution, role: str) -> tuple[PerceivedObject, str] | None:
        """The role's object as the camera last saw it, when the camera cannot see it now because
        something is in front of it (the arm, a held brick): only if that sighting came from the
        camera and the robot has not held the object since. With a sentence saying so."""
        reference, model = execution.roles.get(role), execution.objects.get(role)
        if reference is None or model is None or not model.affordances:
            return None
        name = reference_parts(reference)[0]
        sighting = self.world.sighting(name)
        if sighting is None or sighting.source != "camera" or self.world.held_since(name, sighting.timestamp):
            return None
        age = max(0.0, self.observation.wall_time - sighting.timestamp)
        why = f"hidden from the camera now; where the camera saw it {age:.1f} s ago, untouched since"
        return perceived_at(sighting, model), why

    def located(self, execution: Execution) -> dict[str, PerceivedObject]:
        """Each role this task has located, where the world model's latest sighting of its object
        puts it (with its Object node's affordances); what perception returned when the role's
        Object node is not known or lists no affordances (a tree driven without a graph). A role
        played by a place has the place's point, in W, as its key point."""
        located = {}
        for role, seen in execution.perceived.items():
            name, place = reference_parts(execution.roles.get(role, seen.name))
            model, from_world = execution.objects.get(role), None
            if model is not None and model.affordances:
                from_world = self.world.located(name, model)
            found = from_world if from_world is not None else seen
            located[role] = found if place is None else targets.at_place(found, model, place)
        return located


def goal_origin(
    step: Step,
    execution: Execution,
    goal: CartesianGoal | GripperGoal | PerceptionGoal,
    tip: Pose,
    located: Mapping[str, PerceivedObject],
) -> dict[str, Any]:
    """What a step's goal was set up from, as plain data in metres (world frame): for a move, ``from``
    "key_point" (an object's, from its sighting: ``object``, ``key_point``, ``sighting``), "tip" (the
    tip then) or "target" (absolute), and the ``target`` pose [x, y, z, qx, qy, qz, qw]; for the
    gripper, the step's data; for perception, the object and where it was last seen."""
    if isinstance(goal, CartesianGoal):
        target = step.data.get("target", {})
        frame = target.get("frame") if isinstance(target, Mapping) else None
        source = {"object": "key_point", "clear": "key_point", "tip": "tip"}.get(str(frame), "target")
        origin: dict[str, Any] = {"from": source}
        role = target.get("object") if isinstance(target, Mapping) else None
        seen = located.get(role) if isinstance(role, str) else None
        if seen is not None:
            origin |= {
                "role": role,
                "object": execution.roles.get(str(role), seen.name),
                "key_point": [float(v) for v in seen.key_point],
                "sighting": {"source": seen.source, "centroid": [float(v) for v in seen.pose.translation]},
            }
        if frame == "tip":
            origin["tip"] = [float(v) for v in tip.translation]
        origin["target"] = [float(v) for v in (*goal.target.translation, *goal.target.orientation)]
        if goal.waypoints:
            origin["waypoints"] = [[float(v) for v in w.translation] for w in goal.waypoints]
        return origin
    if isinstance(goal, PerceptionGoal):
        last = dict(goal.last_seen).get(goal.object_name)
        return {
            "from": "sighting" if last is not None else "camera",
            "object": goal.object_name,
            **({"last_seen": [float(v) for v in last.translation]} if last is not None else {}),
        }
    return {"from": "step", "suction": goal.suction, "wait_for_grasp": goal.wait_for_grasp}


class SkillSlot:
    """The set-up of one base skill: the step it runs next and the task it belongs to.

    ``set_up`` is the paper's SetUpTask: it raises this base skill's chooser flag. ``on_finish``
    is told each step's result as it ends (on the tree's thread; it must not block).
    """

    def __init__(self, base_skill: str, on_finish: Callable[[StepResult], None] | None = None) -> None:
        self.base_skill = base_skill
        self.on_finish = on_finish
        self.step: Step | None = None
        self.execution: Execution | None = None
        self.failure_reason: str | None = None
        self.note = ""  # what a succeeded step wants said (a brick recalled from its last sighting)
        self.result_value: Any = None
        self.result_stamp: int | None = None  # RobotView.stamp of the tick that saw the goal's result
        self._goal: CartesianGoal | GripperGoal | PerceptionGoal | None = None
        self.checked: clearance.Checked | None = None  # the set-up Cartesian goal's path check
        # what the goal was set up from, as plain data (``goal_origin``); None until it is
        self.origin: dict[str, Any] | None = None
        self._started = 0.0

    @property
    def enabled(self) -> bool:
        return self.step is not None

    def set_up(self, step: Step, execution: Execution) -> None:
        self.step, self.execution = step, execution
        self.failure_reason, self.result_value, self.result_stamp, self._goal = None, None, None, None
        self.checked, self.note, self.origin = None, "", None
        self._started = time.monotonic()

    def clear(self) -> None:
        self.step = self.execution = None
        self._goal = None
        self.origin = None

    def goal(self, view: RobotView) -> CartesianGoal | GripperGoal | PerceptionGoal:
        """The goal for the set-up step, resolved once per set-up from perception and the tip now."""
        if self._goal is None:
            step, execution = self._require()
            if self.base_skill == PERCEPTION:
                self._goal = targets.perception_goal(step.data, execution.roles, view.world.last_seen())
            elif self.base_skill == GRIPPER:
                self._goal = targets.gripper_goal(step.data)
            elif self.base_skill == CARTESIAN:
                speed = float(execution.params.get("velocity", targets.DEFAULT_SPEED))
                located = view.located(execution)
                goal = targets.cartesian_goal(step.data, tip=view.tip, perceived=located, speed=speed)
                self._goal = self._checked(goal, step, execution, view)
                self.origin = goal_origin(step, execution, self._goal, view.tip, located)
            else:
                raise SkillError(f"no base skill {self.base_skill!r}")
            if self.origin is None:
                self.origin = goal_origin(step, execution, self._goal, view.tip, {})
        return self._goal

    def resumed_goal(self, view: RobotView) -> CartesianGoal | GripperGoal | PerceptionGoal:
        """The set-up step's goal again, to send after a pause cancelled it: the same target, a move's
        path checked anew from where the tip stopped (its waypoints from there, if it must clear)."""
        goal = self.goal(view)
        if isinstance(goal, CartesianGoal):
            step, execution = self._require()
            self._goal = goal = self._checked(dataclasses.replace(goal, waypoints=()), step, execution, view)
        return goal

    def _checked(self, goal: CartesianGoal, step: Step, execution: Execution, view: RobotView) -> CartesianGoal:
        """The goal after the path check (through waypoints if it must clear obstacles); raises
        ``PathBlockedError`` if its path would hit something. A step keeps the travel it was taught
        with; else the task's ``travel`` parameter; else "clear"."""
        if view.surroundings is None:
            return goal
        travel = str(step.data.get("travel", execution.params.get("travel", "clear")))
        surroundings = view.surroundings()
        held = clearance.held_box(view.observation, surroundings)
        exclude = {held.name} if held is not None else set()
        self.checked = clearance.check_goal(
            goal,
            tip=view.tip,
            tool=view.robot.agent.tool,
            held=held,
            obstacles=surroundings.obstacles(exclude),
            travel=travel,
            arm=view.robot.agent.arm,
            joint_positions=view.observation.joint_positions,
        )
        return self.checked.goal

    def finish(self, succeeded: bool) -> None:
        """Record the step's end on its execution and lower the flag."""
        step, execution = self._require()
        reason = self.note if succeeded else (self.failure_reason or f"{step.name} failed")
        seen = self.result_value if succeeded and isinstance(self.result_value, PerceivedObject) else None
        result = StepResult(
            execution.step - 1,
            self.base_skill,
            step.name,
            "succeeded" if succeeded else "failed",
            reason,
            time.monotonic() - self._started,
            perceived_value(seen) if seen is not None else None,
            bool(step.data.get("report", False)),
            self.checked.summary() if self.checked is not None else None,
        )
        execution.results.append(result)
        if self.on_finish is not None:
            self.on_finish(result)
        if succeeded:
            execution.completed += 1
        else:
            execution.fail(f"step {execution.step}/{len(execution.steps)} '{step.name}' failed: {reason}")
        self.clear()

    def _require(self) -> tuple[Step, Execution]:
        if self.step is None or self.execution is None:
            raise SkillError(f"the {self.base_skill} skill was ticked without being set up")
        return self.step, self.execution
