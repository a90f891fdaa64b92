"""A demo experiment: instructions typed once, saved as a skill, applied to other objects, judged.

An ``Experiment`` is its instructions as a user types them (one call each, run with
``Session.execute``), the skill they save, and where the scene file's ``targets`` say each object
should end; ``run_experiment`` runs it on a session's twin and measures every object against its
goal. The paper's AlignBrick (``align_brick.py``) and the tray cell's PlacePuck (``place_puck.py``)
are two of them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from instructo.api.commands import COMMANDS
from instructo.api.results import TaskResult
from instructo.api.session import Session
from instructo.api.spec import Trait
from instructo.api.text import parse
from instructo.errors import RobotError
from instructo.geometry import Pose

TILT_TOLERANCE = math.radians(5.0)


@dataclass(frozen=True)
class Experiment:
    """``script``: the instructions in order; ``tolerance``: how far (m, horizontally) from its goal an
    object may end; ``goal_caption``: what the report's table of objects is headed."""

    name: str
    title: str
    skill: str
    script: tuple[str, ...]
    goal_caption: str
    tolerance: float = 0.01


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
    """An object against its goal (a brick in the paper's experiment, a puck in the tray cell's)."""

    name: str
    goal: tuple[float, float]
    position: tuple[float, float, float]
    error: float  # m, horizontal distance to the goal
    tilt: float  # rad from upright
    tolerance: float = 0.01  # m

    @property
    def ok(self) -> bool:
        return self.error <= self.tolerance and self.tilt <= TILT_TOLERANCE


@dataclass(frozen=True)
class DemoRun:
    experiment: Experiment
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


def run_experiment(session: Session, experiment: Experiment, progress: Callable[[str], None] = print) -> DemoRun:
    """Run ``experiment`` on the session's robot and measure the result against the scene's goals."""
    robot = session.local.robot
    goals = dict(getattr(getattr(robot, "scene", None), "targets", {}) or {})
    if robot is None or not goals:
        raise RobotError(f"the {experiment.skill} demo needs the Drake twin with a scene that has targets")

    def clock() -> float:  # the robot's own clock, where it has one (the twin's simulated time)
        robot_clock = getattr(robot, "time", None)
        return float(robot_clock()) if callable(robot_clock) else 0.0

    start_image = robot.camera_frame().image
    started, robot_started = time.perf_counter(), clock()
    steps: list[StepRecord] = []
    script = list(experiment.script)
    skill_note = ""
    existing = session.local.store.skill(experiment.skill)
    if experiment.skill in session.local.library or existing is not None:
        taught = session.local.store.tasks_by_id(existing.learned_from) if existing is not None else []
        learned_from = ", ".join(f"#{t.seq}" for t in sorted(taught, key=lambda t: t.seq)) or "earlier tasks"
        skill_note = (
            f"{experiment.skill} was already in the library (learned from tasks {learned_from}); "
            "this run teaches the first object again and reuses the saved skill for the others."
        )
        script = [instruction for instruction in script if not _defines_a_skill(instruction)]
        progress(skill_note)
    for index, instruction in enumerate(script, start=1):
        progress(f"[{index}/{len(script)}] {instruction} ...")
        begun = time.perf_counter()
        (result,) = session.execute(instruction)
        assert isinstance(result, TaskResult)
        duration = time.perf_counter() - begun
        image = result.image() if result.frame is not None else robot.camera_frame().image
        # a step that moved an object it was not about (a bystander) does not pass the demo
        status = f"{result.status} with warnings" if result.warnings else str(result.status)
        reason = "; ".join(part for part in (result.reason, *result.warnings) if part)
        steps.append(StepRecord(index, instruction, status, reason, duration, result.seq, image))
        progress(f"      {status}{': ' + reason if reason else ''} ({duration:.1f} s)")
        if not result.ok or result.warnings:
            break
    wall = time.perf_counter() - started
    robot_time = clock() - robot_started
    observation = robot.observe()
    outcomes = [
        _outcome(name, goal, observation.object(name).pose, experiment.tolerance) for name, goal in goals.items()
    ]
    return DemoRun(experiment, tuple(steps), tuple(outcomes), start_image, wall, robot_time, skill_note)


def _outcome(name: str, goal: tuple[float, float], pose: Pose, tolerance: float) -> BrickOutcome:
    x, y, z = pose.translation
    return BrickOutcome(name, goal, (x, y, z), math.hypot(x - goal[0], y - goal[1]), tilt_of(pose), tolerance)


def tilt_of(pose: Pose) -> float:
    """Angle between the object's own z axis (its height) and the world's vertical, rad."""
    z_axis = pose.to_rigid_transform().rotation().matrix()[:, 2]
    return math.acos(min(1.0, abs(float(z_axis[2]))))


def _defines_a_skill(instruction: str) -> bool:
    """Whether ``instruction`` saves a skill (the step a rerun leaves out)."""
    return any(call.command.has(Trait.DEFINES_SKILL) for call in parse(instruction, COMMANDS))
