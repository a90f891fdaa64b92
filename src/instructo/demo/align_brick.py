"""The paper's experiment: move the row of tall bricks 10 cm to the right (-y) of the short ones.

One tall brick is moved with object-centric instructions plus explicit grasp
and release; those instructions become the skill ``AlignBrick``, which is then
applied to the other two tall bricks with the objects substituted.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from instructo.api.results import TaskResult
from instructo.api.session import Session
from instructo.api.spec import Trait
from instructo.api.text import parse
from instructo.errors import RobotError
from instructo.geometry import Pose

SKILL = "AlignBrick"
# (instruction as the user types it, the call), in order. Offsets and translations in cm.
ALIGN_BRICK_SCRIPT: tuple[tuple[str, Callable[[Session], Any]], ...] = (
    ("pickup_brick('yellow', offset=3)", lambda s: s.pickup_brick("yellow", offset=3)),
    ("move_by_object('red', translation=[0, -10, 8])", lambda s: s.move_by_object("red", translation=[0, -10, 8])),
    ("drop_brick(offset=3)", lambda s: s.drop_brick(offset=3)),
    (f"save_last_n_tasks('{SKILL}', 3)", lambda s: s.save_last_n_tasks(SKILL, 3)),
    (
        f"do_skill_from_library('{SKILL}', {{'yellow': 'orange', 'red': 'green'}})",
        lambda s: s.do_skill_from_library(SKILL, {"yellow": "orange", "red": "green"}),
    ),
    (
        f"do_skill_from_library('{SKILL}', {{'yellow': 'purple', 'red': 'blue'}})",
        lambda s: s.do_skill_from_library(SKILL, {"yellow": "purple", "red": "blue"}),
    ),
)
GOAL_TOLERANCE = 0.01  # m, horizontal
TILT_TOLERANCE = math.radians(5.0)


@dataclass(frozen=True)
class StepRecord:
    index: int
    instruction: str
    status: str
    reason: str
    duration: float  # s, wall clock of the call
    seq: int | None
    image: Any = None  # H x W x 3 uint8 camera frame after the step


@dataclass(frozen=True)
class BrickOutcome:
    name: str
    goal: tuple[float, float]
    position: tuple[float, float, float]
    error: float  # m, horizontal distance to the goal
    tilt: float  # rad from upright

    @property
    def ok(self) -> bool:
        return self.error <= GOAL_TOLERANCE and self.tilt <= TILT_TOLERANCE


@dataclass(frozen=True)
class DemoRun:
    steps: tuple[StepRecord, ...]
    bricks: tuple[BrickOutcome, ...]
    start_image: Any
    wall_time: float  # s
    robot_time: float  # s of simulated time the run took
    skill_note: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        return all(s.status == "succeeded" for s in self.steps) and all(b.ok for b in self.bricks)

    @property
    def real_time_factor(self) -> float:
        return self.robot_time / self.wall_time if self.wall_time > 0 else 0.0


def run_align_brick(session: Session, progress: Callable[[str], None] = print) -> DemoRun:
    """Run the experiment on the session's robot and measure the result against the scene's goals."""
    robot = session.local.robot
    goals = dict(getattr(getattr(robot, "scene", None), "targets", {}) or {})
    if robot is None or not goals:
        raise RobotError("the AlignBrick demo needs the Drake twin with a scene that has targets")

    def clock() -> float:  # the robot's own clock, where it has one (the twin's simulated time)
        robot_clock = getattr(robot, "time", None)
        return float(robot_clock()) if callable(robot_clock) else 0.0

    start_image = robot.camera_frame().image
    started, robot_started = time.perf_counter(), clock()
    steps: list[StepRecord] = []
    script = list(ALIGN_BRICK_SCRIPT)
    skill_note = ""
    existing = session.local.store.skill(SKILL)
    if SKILL in session.local.library or existing is not None:
        taught = session.local.store.tasks_by_id(existing.learned_from) if existing is not None else []
        learned_from = ", ".join(f"#{t.seq}" for t in sorted(taught, key=lambda t: t.seq)) or "earlier tasks"
        skill_note = (
            f"{SKILL} was already in the library (learned from tasks {learned_from}); "
            "this run teaches the first brick again and reuses the saved skill for the others."
        )
        script = [item for item in script if not _defines_a_skill(item[0])]
        progress(skill_note)
    for index, (instruction, call) in enumerate(script, start=1):
        progress(f"[{index}/{len(script)}] {instruction} ...")
        begun = time.perf_counter()
        result: TaskResult = call(session)
        duration = time.perf_counter() - begun
        image = result.image() if result.frame is not None else robot.camera_frame().image
        # a step that moved a brick it was not about (a bystander) does not pass the demo
        status = f"{result.status} with warnings" if result.warnings else str(result.status)
        reason = "; ".join(part for part in (result.reason, *result.warnings) if part)
        steps.append(StepRecord(index, instruction, status, reason, duration, result.seq, image))
        progress(f"      {status}{': ' + reason if reason else ''} ({duration:.1f} s)")
        if not result.ok or result.warnings:
            break
    wall = time.perf_counter() - started
    robot_time = clock() - robot_started
    observation = robot.observe()
    bricks = []
    for name, goal in goals.items():
        pose = observation.object(name).pose
        bricks.append(_outcome(name, goal, pose))
    return DemoRun(tuple(steps), tuple(bricks), start_image, wall, robot_time, skill_note)


def _outcome(name: str, goal: tuple[float, float], pose: Pose) -> BrickOutcome:
    x, y, z = pose.translation
    return BrickOutcome(name, goal, (x, y, z), math.hypot(x - goal[0], y - goal[1]), tilt_of(pose))


def tilt_of(pose: Pose) -> float:
    """Angle between the brick's own z axis (its height) and the world's vertical, rad."""
    z_axis = pose.to_rigid_transform().rotation().matrix()[:, 2]
    return math.acos(min(1.0, abs(float(z_axis[2]))))


def _defines_a_skill(instruction: str) -> bool:
    """Whether the script's ``instruction`` saves a skill (the step a rerun leaves out)."""
    return any(call.command.has(Trait.DEFINES_SKILL) for call in parse(instruction))
