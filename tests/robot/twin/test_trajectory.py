import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from instructo.geometry import Pose
from instructo.robot.twin.trajectory import MinimumJerkPose, min_jerk_scale, move_duration, slerp

coordinate = st.floats(-0.8, 0.8, allow_nan=False)
positions = st.tuples(coordinate, coordinate, coordinate)
quaternions = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1)
poses = st.builds(Pose, positions, quaternions)


def test_min_jerk_scale_has_zero_velocity_and_acceleration_at_both_ends():
    for tau in (0.0, 1.0):
        _, ds, dds = min_jerk_scale(tau)
        assert ds == 0.0 and dds == 0.0
    assert min_jerk_scale(0.0)[0] == 0.0 and min_jerk_scale(1.0)[0] == 1.0
    assert min_jerk_scale(0.5) == pytest.approx((0.5, 1.875, 0.0))  # peak speed 1.875 x the average


@given(st.floats(0.01, 0.99))
def test_min_jerk_derivatives_match_finite_differences(tau):
    h = 1e-6
    s_minus, s, s_plus = (min_jerk_scale(t)[0] for t in (tau - h, tau, tau + h))
    _, ds, dds = min_jerk_scale(tau)
    assert (s_plus - s_minus) / (2 * h) == pytest.approx(ds, abs=1e-6)
    assert (s_plus - 2 * s + s_minus) / h**2 == pytest.approx(dds, abs=1e-2)


@settings(max_examples=50, deadline=None)
@given(poses, poses, st.floats(0.2, 5.0))
def test_paths_start_and_end_where_asked_and_stand_still_there(start, goal, duration):
    path = MinimumJerkPose(start, goal, 1.0, duration)
    for t in (0.0, 1.0):  # before and at the start
        assert path.pose(t).distance_to(start) < 1e-12 and path.pose(t).angle_to(start) < 1e-6
    for t in (1.0 + duration, 9.0):
        assert path.pose(t).distance_to(goal) < 1e-12 and path.pose(t).angle_to(goal) < 1e-6
    for t in (1.0 + duration / 3, 1.0 + duration / 2):  # the controller's fast path agrees with pose()
        X = path.rigid_transform(t)
        assert Pose.from_rigid_transform(X).distance_to(path.pose(t)) < 1e-12
        assert Pose.from_rigid_transform(X).angle_to(path.pose(t)) < 1e-6
    h = 1e-5  # velocity (position and rotation) vanishes at both ends: < 0.1% of the average there
    average_speed = start.distance_to(goal) / duration
    average_turn = start.angle_to(goal) / duration
    for t in (1.0 + h, 1.0 + duration):
        near = path.pose(t - h)
        assert path.pose(t).distance_to(near) / h <= 1e-3 * average_speed + 1e-9
        turn = 2 * np.linalg.norm(path.orientation(t) - path.orientation(t - h)) / h  # rad/s, small angles
        assert turn <= 1e-3 * average_turn + 1e-9


@given(quaternions, quaternions, st.floats(0, 1))
@example((0.85985474, 0.0, 0.51053875, 0.0), (0.85942487, 0.0, 0.51028352, 0.03161693), 0.8125)  # 1e-6 rad off once
def test_slerp_stays_on_the_great_arc(q0, q1, s):
    q0 = np.asarray(q0) / np.linalg.norm(q0)
    q1 = np.asarray(q1) / np.linalg.norm(q1)
    q = slerp(q0, q1, s)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    total = Pose(orientation=tuple(q0)).angle_to(Pose(orientation=tuple(q1)))
    part = Pose(orientation=tuple(q0)).angle_to(Pose(orientation=tuple(q)))
    assert part == pytest.approx(s * total, abs=1e-6)


def test_duration_is_set_by_the_slower_of_translation_and_rotation():
    start = Pose((0.4, 0.0, 0.3))
    far = Pose((0.6, 0.0, 0.3))
    turned = Pose((0.4, 0.0, 0.3), (0.0, 0.0, math.sin(0.5), math.cos(0.5)))  # 1 rad about z
    assert move_duration(start, far, speed=0.1, angular_speed=1.0) == pytest.approx(2.0)
    assert move_duration(start, turned, speed=0.1, angular_speed=0.5) == pytest.approx(2.0)
    assert move_duration(start, start, speed=0.1, angular_speed=0.5) == pytest.approx(0.1)  # the minimum


def test_a_path_through_waypoints_stops_at_each_and_ends_at_the_goal():
    from instructo.robot.twin.trajectory import MinimumJerkPath

    poses = (Pose((0.5, 0.2, 0.08)), Pose((0.5, 0.2, 0.17)), Pose((0.5, -0.2, 0.17)), Pose((0.5, -0.2, 0.13)))
    path = MinimumJerkPath.through(poses, 1.0, 0.1, 0.8)
    assert len(path.legs) == 3 and path.t0 == 1.0
    assert path.duration == pytest.approx((0.09 + 0.40 + 0.04) / 0.1)
    t = path.t0
    for leg, pose in zip(path.legs, poses[1:], strict=True):
        t += leg.duration
        assert path.pose(t - 1e-9).distance_to(pose) < 1e-6  # at rest on each waypoint
    assert path.pose(path.t_end + 1.0).distance_to(poses[-1]) == 0.0 and path.progress(path.t_end) == 1.0
    assert max(path.position(path.t0 + k * 0.05)[2] for k in range(120)) == pytest.approx(0.17)
