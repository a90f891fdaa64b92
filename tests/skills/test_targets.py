from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.math import RollPitchYaw, RotationMatrix

from instructo.errors import SkillError
from instructo.geometry import Pose
from instructo.robot.interface import PerceivedObject
from instructo.skills.targets import normal_orientation, target_pose

DOWN = Pose((0.4, 0.0, 0.3))  # identity: suction straight down


def perceived(key=(0.5, 0.1, 0.05), yaw=0.0) -> dict[str, PerceivedObject]:
    q = RotationMatrix.MakeZRotation(yaw).ToQuaternion()
    pose = Pose((key[0], key[1], key[2] - 0.025), (q.x(), q.y(), q.z(), q.w()))
    return {"target": PerceivedObject("red", pose, (key,), key, False)}


def test_tip_frame_moves_along_world_axes_and_rotates_about_the_tip():
    target = target_pose(
        {"frame": "tip", "translation": [0, 0.2, 0], "rotation": [0, 0, math.pi / 2]}, tip=DOWN, perceived={}
    )
    assert np.allclose(target.translation, (0.4, 0.2, 0.3))
    assert target.angle_to(DOWN) == pytest.approx(math.pi / 2)


def test_object_frame_goes_to_key_point_plus_offset_keeping_orientation():
    target = target_pose(
        {"frame": "object", "object": "target", "offset": [0, -0.1, 0.08]}, tip=DOWN, perceived=perceived()
    )
    assert np.allclose(target.translation, (0.5, 0.0, 0.13)) and target.angle_to(DOWN) < 1e-9


def test_clear_frame_rises_straight_up_above_a_low_target_and_stays_put_otherwise():
    low = Pose((0.4, 0.0, 0.06))
    clear = {"frame": "clear", "object": "target", "offset": [0, 0, 0.01], "clearance": 0.03}
    up = target_pose(clear, tip=low, perceived=perceived())
    assert np.allclose(up.translation, (0.4, 0.0, 0.09)) and up.angle_to(low) < 1e-9  # 0.05 + 0.01 + 0.03
    assert target_pose(clear, tip=DOWN, perceived=perceived()) == DOWN  # high enough already
    above = Pose((0.5, 0.1, 0.07))  # straight above the target: a vertical move sweeps nothing
    assert target_pose(clear, tip=above, perceived=perceived()) == above
    with pytest.raises(SkillError, match="no perception of 'target'"):
        target_pose(clear, tip=low, perceived={})


def test_object_target_without_perception_says_so():
    with pytest.raises(SkillError, match="no perception of 'target'"):
        target_pose({"frame": "object", "object": "target"}, tip=DOWN, perceived={})


def test_normal_style_aligns_yaw_with_the_brick_choosing_the_nearest_face_axis():
    target = target_pose(
        {"frame": "object", "object": "target", "style": "normal"},
        tip=DOWN,
        perceived=perceived(yaw=math.radians(100)),
    )
    # a square top face repeats every 90 degrees: 100 degrees is reached by turning 10
    assert math.degrees(target.angle_to(DOWN)) == pytest.approx(10.0, abs=1e-6)


@given(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
def test_normal_orientation_is_a_rotation_with_z_along_the_up_face(roll, pitch, yaw):
    R_WO = RotationMatrix(RollPitchYaw(roll, pitch, yaw))
    q = R_WO.ToQuaternion()
    R = normal_orientation(Pose((0, 0, 0), (q.x(), q.y(), q.z(), q.w())), RotationMatrix()).matrix()
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) == pytest.approx(1.0)
    up_axis = max((s * R_WO.matrix()[:, i] for i in range(3) for s in (1, -1)), key=lambda a: a[2])
    assert np.allclose(R[:, 2], up_axis)
