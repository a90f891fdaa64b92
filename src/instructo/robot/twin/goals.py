"""The low-level controllers' goals as they run in the twin: check, start, tick, finish.

Each run wraps one ``ThreadedGoalHandle``. ``start`` checks the goal against the
scene and the current state and either rejects it (with a reason in words)
or starts it; ``tick`` runs after every control period of robot time and
ends the goal when it is done, blocked, out of time or cancelled. Nothing
here raises for a bad goal: every way a goal can fail is a result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from instructo.errors import PerceptionError
from instructo.geometry import Pose
from instructo.perception import ObjectModel, average_frames, locate
from instructo.perception.markers import locate_marker, marker_summary
from instructo.robot.actions import ThreadedGoalHandle
from instructo.robot.interface import (
    CartesianFeedback,
    CartesianGoal,
    GripperFeedback,
    GripperGoal,
    PerceivedObject,
    PerceptionGoal,
)
from instructo.robot.sighting import from_camera
from instructo.robot.twin.engine import Engine
from instructo.robot.twin.perception import perceive
from instructo.robot.twin.trajectory import MinimumJerkPath, MinimumJerkPose, PosePath, move_duration

__all__ = ["CartesianRun", "GripperRun", "run_perception"]

_TABLE_MARGIN = 0.001  # m: a held brick may end this far into the (compliant) contact, no more


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _mm(metres: float) -> str:
    return f"{metres * 1000:.1f} mm"


@dataclass
class CartesianRun:
    handle: ThreadedGoalHandle[CartesianFeedback, Pose]
    path: PosePath | None = None
    touched_at: float | None = None  # robot time a guarded move stopped at contact
    abort_at: float | None = None  # robot time an injected fault aborts the move (TwinConfig.faults)
    server: str = field(default="cartesian", init=False)

    def start(self, engine: Engine) -> None:
        """Reject the goal with a reason, or start the arm along its path."""
        goal = self.handle.goal
        planned = self._check(engine, goal) or self._plan(engine, goal)
        if isinstance(planned, str):
            self.handle.reject(planned)
            return
        self.path = planned
        if engine.faults is not None:
            self.abort_at = engine.faults.abort_time(engine.time, planned.t_end - engine.time)
        engine.start_path(planned)
        self.handle.start()

    def _plan(self, engine: Engine, goal: CartesianGoal) -> PosePath | str:
        """The path from the commanded pose (through the goal's waypoints), if differential IK can
        follow it to the end."""
        start = engine.desired_tip()
        path: PosePath
        if goal.waypoints:
            poses = (start, *goal.waypoints, goal.target)
            path = MinimumJerkPath.through(poses, engine.time, goal.speed, goal.angular_speed)
        else:
            duration = move_duration(start, goal.target, goal.speed, goal.angular_speed)
            path = MinimumJerkPose(start, goal.target, engine.time, duration)
        dry = engine.station.kinematics.dry_run(engine.commanded_positions(), path)
        config = engine.config
        if dry.position_error > config.position_tolerance or dry.angle_error > config.angle_tolerance:
            return (
                f"unreachable: following a straight path from the current pose, the Panda stops "
                f"{_mm(dry.position_error)} and {math.degrees(dry.angle_error):.1f} deg short of "
                f"{_fmt(goal.target)} (joint limits or reach)"
            )
        return path

    def _check(self, engine: Engine, goal: object) -> str | None:
        if not isinstance(goal, CartesianGoal):
            return f"the cartesian server takes a CartesianGoal, not {type(goal).__name__}"
        config = engine.config
        if not _finite(goal.speed, goal.angular_speed):
            return f"the goal has a non-finite number: {goal}"
        if not 0 < goal.speed <= config.max_speed:
            return f"speed must be in (0, {config.max_speed}] m/s, got {goal.speed}"
        if not 0 < goal.angular_speed <= config.max_angular_speed:
            return f"angular_speed must be in (0, {config.max_angular_speed}] rad/s, got {goal.angular_speed}"
        for target in (*goal.waypoints, goal.target):
            refused = self._check_pose(engine, goal, target)
            if refused:
                return refused
        return None

    def _check_pose(self, engine: Engine, goal: CartesianGoal, target: Pose) -> str | None:
        """Why the tip cannot go to ``target`` (the goal's target or one of its waypoints), or None."""
        if not _finite(*target.translation, *target.orientation):
            return f"the goal has a non-finite number: {goal}"
        z = target.translation[2]
        if z < 0:
            return f"the target puts the suction tip {-z * 1000:.2f} mm inside the table (z = {z:.5f} m < 0)"
        workspace = engine.station.scene.workspace
        if not workspace.contains(target.translation):
            return f"the target {_fmt(target)} is outside the workspace {workspace.min} .. {workspace.max} m"
        held = engine.held()
        if held is not None:
            lowest = _lowest_corner_at(engine, held, target)
            if lowest < -_TABLE_MARGIN:
                name = engine.station.scene.bricks[held].name
                return f"the held brick {name!r} would be pushed {_mm(-lowest)} into the table"
        return None

    def tick(self, engine: Engine) -> None:
        handle, path = self.handle, self.path
        assert path is not None
        tip = engine.tip_pose()
        now = engine.time
        handle.publish_feedback(CartesianFeedback(path.progress(now), tip, now))
        if handle.cancel_requested:
            engine.hold_here()
            handle.preempt("cancelled", tip)
            return
        if engine.faults is not None and self._injected_failure(engine, now, tip):
            return
        held = engine.held()
        if handle.goal.stop_on_grasp and held is not None:
            engine.hold_here()
            handle.succeed(tip, f"stopped on grasping {engine.station.scene.bricks[held].name!r}")
            return
        config = engine.config
        on_tool, on_brick = engine.contact_forces()
        if handle.goal.stop_on_grasp:  # a guarded move stops at contact and lets the vacuum work
            if self.touched_at is None and max(on_tool, on_brick) > config.touch_force:
                engine.hold_here()
                self.touched_at = now
            if self.touched_at is not None:
                waited = now - self.touched_at
                if waited > engine.station.scene.grasp.lock_time + config.grasp_wait:
                    handle.abort(
                        f"touched something at {path.progress(self.touched_at):.0%} of the move "
                        f"but grasped nothing within {waited:.2f} s (suction off?)",
                        tip,
                    )
                return
        elif on_tool > config.contact_force_limit or on_brick > config.placing_force_limit:
            engine.hold_here()
            what, force, limit = (
                ("the tool", on_tool, config.contact_force_limit)
                if on_tool > config.contact_force_limit
                else ("the held brick", on_brick, config.placing_force_limit)
            )
            handle.abort(
                f"blocked by contact at {path.progress(now):.0%} of the move: {force:.0f} N on {what} "
                f"(limit {limit:g} N); holding here",
                tip,
            )
            return
        lag = math.dist(tip.translation, path.position(now).tolist())
        if lag > config.blocked_error:
            engine.hold_here()
            handle.abort(
                f"blocked: the tool is {_mm(lag)} off its path at {path.progress(now):.0%} of the move "
                "(pushing against something?)",
                tip,
            )
            return
        if now < path.t_end - 1e-9:
            return
        error, angle = tip.distance_to(path.goal), tip.angle_to(path.goal)
        if error <= config.position_tolerance and angle <= config.angle_tolerance:
            handle.succeed(tip)
        elif now >= path.t_end + config.converge_time - 1e-9:
            engine.hold_here()
            handle.abort(
                f"blocked: the tool stopped {_mm(error)} and {math.degrees(angle):.1f} deg from the target "
                "(pushing against something?)",
                tip,
            )

    def _injected_failure(self, engine: Engine, now: float, tip: Pose) -> bool:
        """End the move with an injected fault's reason (the vacuum let go of its brick during this move, or
        before it and no gripper goal came since; or it was drawn to abort here); False when none ends it now."""
        faults, path = engine.faults, self.path
        assert faults is not None and path is not None
        reason = faults.take_drop()
        if reason is None and self.abort_at is not None and now >= self.abort_at - 1e-9:
            reason = faults.aborted(now, path.progress(now))
        if reason is None:
            return False
        engine.hold_here()
        self.handle.abort(reason, tip, code="injected")
        return True

    def preempt(self, engine: Engine, reason: str) -> None:
        engine.hold_here()
        self.handle.preempt(reason, engine.tip_pose())


@dataclass
class GripperRun:
    handle: ThreadedGoalHandle[GripperFeedback, str]
    t0: float = 0.0
    server: str = field(default="gripper", init=False)

    def start(self, engine: Engine) -> None:
        goal = self.handle.goal
        if not isinstance(goal, GripperGoal):
            self.handle.reject(f"the gripper server takes a GripperGoal, not {type(goal).__name__}")
            return
        if not (_finite(goal.timeout) and goal.timeout > 0):
            self.handle.reject(f"timeout must be a positive number of seconds, got {goal.timeout}")
            return
        self.t0 = engine.time
        if engine.faults is not None:
            engine.faults.take_drop()  # the program sets the vacuum anew: an earlier drop is no move's failure
        engine.set_suction(goal.suction)
        self.handle.start()
        self._publish(engine)
        if goal.suction and not goal.wait_for_grasp:
            self.handle.succeed(self._held_name(engine), "suction on")
        elif not goal.suction and engine.held() is None:
            self.handle.succeed(None, "suction off")

    def tick(self, engine: Engine) -> None:
        goal, handle = self.handle.goal, self.handle
        self._publish(engine)
        if handle.cancel_requested:
            handle.preempt("cancelled", self._held_name(engine))
            return
        held = self._held_name(engine)
        if goal.suction:
            if held is not None:
                handle.succeed(held, f"holding {held!r}")
            elif engine.time - self.t0 >= goal.timeout - 1e-9:
                distances = engine.distances()
                nearest = int(np.argmin(distances))
                name = engine.station.scene.bricks[nearest].name
                handle.abort(
                    f"nothing to grasp within {goal.timeout:g} s: the nearest object, {name!r}, is "
                    f"{_mm(max(float(distances[nearest]), 0.0))} from the suction tip"
                )
        elif held is None:
            handle.succeed(None, "released")

    def preempt(self, engine: Engine, reason: str) -> None:
        self.handle.preempt(reason, self._held_name(engine))

    def _publish(self, engine: Engine) -> None:
        candidate = engine.candidate()
        names = engine.station.scene.brick_names
        self.handle.publish_feedback(
            GripperFeedback(engine.suction(), self._held_name(engine), None if candidate is None else names[candidate])
        )

    @staticmethod
    def _held_name(engine: Engine) -> str | None:
        held = engine.held()
        return None if held is None else engine.station.scene.bricks[held].name


def run_perception(engine: Engine, handle: ThreadedGoalHandle[None, PerceivedObject]) -> None:
    """Perception answers at once: succeeded with a PerceivedObject, rejected (a bad goal) or, from the
    camera, aborted with the estimator's reason (not visible, partly hidden, ambiguous).

    With ``perception="camera"`` the pose comes from the workspace camera's color and depth images, except
    for the brick the vacuum holds: its pose is known from the grasp (the tool's pose and the lock), and
    its outline is cut out of the images when another brick is located. Objects of the brick's colour and
    shape are told apart by the goal's ``last_seen`` (where the world model last had them)."""
    goal = handle.goal
    if not isinstance(goal, PerceptionGoal):
        handle.reject(f"the perception server takes a PerceptionGoal, not {type(goal).__name__}")
        return
    scene = engine.station.scene
    names = scene.brick_names
    if goal.object_name in (f.name for f in scene.fixtures):  # calibrated, not seen: where the scene welds it
        fixture = scene.object(goal.object_name)
        handle.start()
        spec = fixture.object_spec
        handle.succeed(perceive(spec, fixture.initial_pose, False, "scene"), "a fixture: pose from the scene")
        return
    if goal.object_name not in names:
        handle.reject(f"unknown object {goal.object_name!r}; known: {', '.join(scene.object_names)}")
        return
    index = names.index(goal.object_name)
    handle.start()
    bricks = engine.station.scene.bricks
    spec = bricks[index].object_spec
    held = engine.held()
    if engine.faults is not None and held != index:
        missed = engine.faults.locate_misses(engine.time, goal.object_name)
        if missed is not None:
            handle.abort(missed, code="not_visible")
            return
    if engine.config.perception == "simulator":
        handle.succeed(perceive(spec, engine.brick_pose(index), held == index), "simulator: ground truth")
        return
    if held == index:  # the vacuum holds it: its pose follows from the tool's and the grasp's, not the camera
        handle.succeed(perceive(spec, engine.brick_pose(index), True, "grasp"), "held: pose from the grasp")
        return
    exclude = []
    if held is not None:
        exclude.append((ObjectModel.from_attributes(bricks[held].object_spec), engine.brick_pose(held)))
    # objects seen by their marker, not their colour, are nobody's look-alike (a grey part has no hue)
    others = [
        ObjectModel.from_attributes(b.object_spec)
        for i, b in enumerate(bricks)
        if i not in (index, held) and b.marker is None
    ]
    marker = bricks[index].marker
    try:
        # a static scene: the frames a locate takes, averaged (one on exact frames)
        frame = average_frames([engine.rgbd() for _ in range(engine.locate_frames)])
        if marker is not None:  # a fiducial on one of its faces: the pose from its corners and the face's depth
            estimate = locate_marker(frame, ObjectModel.from_attributes(spec), marker)
        else:
            estimate = locate(
                frame,
                ObjectModel.from_attributes(spec),
                exclude=exclude,
                lookalikes=others,
                last_seen=dict(goal.last_seen),
            )
    except PerceptionError as exc:
        handle.abort(str(exc), code=exc.kind)
        return
    handle.succeed(from_camera(estimate), estimate.summary() if marker is None else marker_summary(estimate, marker))


def _lowest_corner_at(engine: Engine, held: int, target: Pose) -> float:
    """Lowest z in W of the held brick's corners if the tool were at ``target``."""
    X_WT = engine.tip_pose().to_rigid_transform()
    X_WB = engine.brick_pose(held).to_rigid_transform()
    X_TB = X_WT.InvertAndCompose(X_WB)
    X_WB_target = target.to_rigid_transform() @ X_TB
    corners = np.array(engine.station.scene.bricks[held].object_spec.mesh).T
    return float(np.min((X_WB_target.rotation().matrix() @ corners)[2] + X_WB_target.translation()[2]))


def _fmt(pose: Pose) -> str:
    x, y, z = pose.translation
    return f"({x:.3f}, {y:.3f}, {z:.3f}) m"
