"""The relation check: kept when the moved brick ends where the teaching put it, missed when it does not."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from instructo.evaluate.relation import RoleOffset, TaughtRelation
from instructo.evaluate.runner import _judge
from instructo.geometry import Pose

# AlignBrick as taught: yellow (10 cm tall) 10 cm to the right (-y) of red (5 cm tall), both upright.
TAUGHT = TaughtRelation("AlignBrick", (RoleOffset("yellow", "red", (0.0, -0.10, 0.025), (0.0, 0.0, 1.0), 0.0),))
FILL = {"yellow": "orange", "red": "green"}


def pose(x: float, y: float, z: float, roll: float = 0.0, yaw: float = 0.0) -> Pose:
    q = RotationMatrix(RollPitchYaw(roll, 0.0, yaw)).ToQuaternion()
    return Pose((x, y, z), (q.x(), q.y(), q.z(), q.w()))


def scene(orange: Pose, green: Pose | None = None) -> dict[str, Pose]:
    return {"green": green or pose(0.55, 0.0, 0.025, yaw=math.radians(7)), "orange": orange}


def test_the_relation_holds_wherever_the_reference_stands_and_however_the_brick_is_turned():
    green = pose(0.56, 0.013, 0.025, yaw=math.radians(-8))
    (check,) = TAUGHT.check(FILL, scene(pose(0.563, -0.085, 0.05, yaw=math.radians(9)), green))
    assert check.ok and check.moved == "orange" and check.reference == "green"
    assert check.position_error == pytest.approx(math.hypot(0.003, 0.002), abs=1e-9)
    assert check.yaw_change == pytest.approx(math.radians(17))  # reported, not judged


def test_a_brick_two_centimetres_off_misses_the_relation():
    (check,) = TAUGHT.check(FILL, scene(pose(0.57, -0.10, 0.05)))
    assert not check.ok and check.position_error == pytest.approx(0.02)


def test_a_tilted_brick_misses_the_relation():
    (check,) = TAUGHT.check(FILL, scene(pose(0.55, -0.10, 0.05, roll=math.radians(8))))
    assert not check.ok and math.degrees(check.angle_error) == pytest.approx(8.0)


@dataclass
class Result:
    ok: bool = True
    status: object = None
    reason: str = ""
    seq: int = 1

    def __post_init__(self) -> None:
        from instructo.kg.records import TaskStatus

        self.status = TaskStatus.SUCCEEDED if self.ok else TaskStatus.FAILED


def test_a_scene_fails_for_a_failed_step_a_moved_bystander_or_a_missed_relation():
    before = {**scene(pose(0.38, 0.0, 0.05)), "blue": pose(0.55, -0.2, 0.025)}
    good = {**scene(pose(0.55, -0.10, 0.05)), "blue": before["blue"]}
    assert _judge(TAUGHT, FILL, before, good, Result())["status"] == "succeeded"

    failed = _judge(TAUGHT, FILL, before, good, Result(ok=False, reason="step 5/6 'Grasp' failed"))
    assert (failed["status"], failed["category"]) == ("failed", "task failed")

    pushed = {**good, "blue": pose(0.55, -0.206, 0.025)}
    verdict = _judge(TAUGHT, FILL, before, pushed, Result())
    assert (verdict["category"], verdict["errors"]["bystander"]) == ("bystander moved", "blue")
    assert verdict["errors"]["bystander_mm"] == pytest.approx(6.0)

    missed = {**good, "orange": pose(0.55, -0.115, 0.05)}
    verdict = _judge(TAUGHT, FILL, before, missed, Result())
    assert verdict["category"] == "relation missed: position" and "1.50 cm" in verdict["reason"]
    assert np.isclose(verdict["errors"]["position_cm"], 1.5)
