"""A tiny kinematic stand-in for a robot, for fast unit tests of one piece (never for integration).

Goals finish after ``ticks`` result polls; Cartesian goals put the tip on target; the gripper
"grasps" the object named in ``graspable`` nearest its tip when suction is on.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from typing import Any

from instructo.geometry import Pose
from instructo.robot.actions import ThreadedGoalHandle
from instructo.robot.interface import (
    AgentSpec,
    CameraFrame,
    CartesianGoal,
    GripperGoal,
    ObjectSpec,
    ObjectState,
    Observation,
    PerceivedObject,
    PerceptionGoal,
)


class FakeServer:
    def __init__(self, robot: FakeRobot, name: str) -> None:
        self.robot, self.name = robot, name
        self.goals: list[Any] = []
        self.active: ThreadedGoalHandle | None = None

    def send_goal(self, goal: Any) -> ThreadedGoalHandle:
        handle: ThreadedGoalHandle = FakeHandle(goal, self.name, self.robot)
        self.goals.append(goal)
        handle.start()
        self.active = handle
        return handle


class FakeHandle(ThreadedGoalHandle):
    def __init__(self, goal: Any, server: str, robot: FakeRobot) -> None:
        super().__init__(goal, server)
        self.robot, self.polls = robot, 0

    def result(self, timeout: float | None = None):
        if not self.done():
            self.polls += 1
            if self.cancel_requested:
                self.preempt()
            elif self.polls >= self.robot.ticks:
                self.robot.complete(self)
        return super().result(timeout=0)


class FakeRobot:
    def __init__(self, objects: dict[str, tuple[float, float, float]] | None = None, ticks: int = 2) -> None:
        self.ticks = ticks
        self.tip = Pose((0.45, 0.0, 0.30))
        self.suction = False
        self.held: str | None = None
        self.positions = dict(objects or {"red": (0.55, 0.20, 0.025)})
        self.graspable = set(self.positions)
        self.fail_next: dict[str, str] = {}
        self.cartesian = FakeServer(self, "cartesian")
        self.gripper = FakeServer(self, "gripper")
        self.perception = FakeServer(self, "perception")
        self.stops = 0
        self.agent = AgentSpec("panda", tuple(f"panda_joint{i}" for i in range(1, 8)))

    def complete(self, handle: FakeHandle) -> None:
        if handle.server in self.fail_next:
            handle.abort(self.fail_next.pop(handle.server))
            return
        goal = handle.goal
        if isinstance(goal, CartesianGoal):
            if self.held is not None:  # a held brick goes where the tip goes
                shift = [b - a for a, b in zip(self.tip.translation, goal.target.translation, strict=True)]
                moved = tuple(p + d for p, d in zip(self.positions[self.held], shift, strict=True))
                self.positions[self.held] = (moved[0], moved[1], moved[2])
            self.tip = goal.target
            handle.succeed(goal.target)
        elif isinstance(goal, GripperGoal):
            self.suction = goal.suction
            if not goal.suction:
                self.held = None
            elif goal.wait_for_grasp:
                near = [n for n in self.graspable if n in self.positions]
                if not near:
                    handle.abort("nothing to grasp")
                    return
                tip = self.tip.translation  # the object nearest the tip

                def gap(name: str) -> float:
                    return sum((a - b) ** 2 for a, b in zip(self.positions[name], tip, strict=True))

                self.held = min(near, key=gap)
            handle.succeed(self.held)
        elif isinstance(goal, PerceptionGoal):
            if goal.object_name not in self.positions:
                handle.reject(f"unknown object {goal.object_name!r}")
                return
            x, y, z = self.positions[goal.object_name]
            top = (x, y, z + 0.025)
            handle.succeed(PerceivedObject(goal.object_name, Pose((x, y, z)), (top,), top, False))

    def objects(self) -> tuple[ObjectSpec, ...]:
        return tuple(
            ObjectSpec(n, n, (0.04, 0.04, 0.05), (0.0, 0.0, 0.0), ((0.0, 0.0, 0.025),), ((0.02, 0.02, 0.025),))
            for n in self.positions
        )

    def observe(self) -> Observation:
        return Observation(
            time=0.0,
            wall_time=time.time(),
            tip=self.tip,
            joint_positions=(0.0,) * 7,
            suction=self.suction,
            held_object=self.held,
            objects=tuple(ObjectState(n, Pose(p), n == self.held) for n, p in self.positions.items()),
        )

    def subscribe(self, callback: Callable[[Observation], None]) -> Callable[[], None]:
        return lambda: None

    def stop(self) -> None:
        self.stops += 1

    def snapshot(self) -> Any:
        return (self.tip, self.suction, self.held)

    def restore(self, snapshot: Any) -> None:
        self.tip, self.suction, self.held = snapshot

    def encode_snapshot(self, snapshot: Any) -> bytes:
        tip, suction, held = snapshot
        return json.dumps([list(tip.translation), list(tip.orientation), suction, held]).encode()

    def decode_snapshot(self, data: bytes) -> Any:
        translation, orientation, suction, held = json.loads(data)
        return (Pose(tuple(translation), tuple(orientation)), suction, held)

    def camera_frame(self) -> CameraFrame:
        import numpy as np

        return CameraFrame(0.0, np.zeros((4, 4, 3), dtype=np.uint8))

    def close(self) -> None:
        pass
