import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from instructo.geometry import Pose, normalized_quaternion

finite = st.floats(-10, 10, allow_nan=False)
quaternions = st.tuples(finite, finite, finite, finite).filter(lambda q: np.linalg.norm(q) > 1e-3)


@given(st.tuples(finite, finite, finite), quaternions)
def test_pose_round_trips_through_drake(translation, quaternion):
    pose = Pose(translation, quaternion)
    back = Pose.from_rigid_transform(pose.to_rigid_transform())
    assert np.allclose(back.translation, pose.translation)
    assert pose.angle_to(back) < 1e-6


def test_quaternion_sign_is_canonical():
    assert normalized_quaternion((0, 0, 0, -2)) == (0.0, 0.0, 0.0, 1.0)


def test_transform_point_rotates_then_translates():
    quarter_turn_about_z = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    pose = Pose((1.0, 0.0, 0.0), quarter_turn_about_z)
    assert np.allclose(pose.transform_point((1.0, 0.0, 0.0)), (1.0, 1.0, 0.0))
