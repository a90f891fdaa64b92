"""Dataclasses to messages and back (needs the message packages, no ROS process)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("instructo_interfaces", reason="ROS 2 is not installed here: run `make ros2`")

from instructo.geometry import Pose
from instructo.perception import CameraIntrinsics
from instructo.robot.interface import (
    ActionResult,
    AgentSpec,
    CameraFrame,
    CartesianFeedback,
    CartesianGoal,
    GoalStatus,
    GripperFeedback,
    GripperGoal,
    ObjectSpec,
    ObjectState,
    Observation,
    PerceivedObject,
    PerceptionGoal,
)
from instructo.robot.ros2 import convert

POSE = Pose((0.5, -0.2, 0.1), (0.0, 0.0, math.sin(0.3), math.cos(0.3)))
AGENT = AgentSpec("panda", tuple(f"panda_joint{i}" for i in range(1, 8)))


def test_goals_round_trip() -> None:
    cartesian = CartesianGoal(POSE, speed=0.2, angular_speed=1.0, stop_on_grasp=True)
    assert convert.cartesian_goal_from_msg(convert.cartesian_goal_to_msg(cartesian)) == cartesian
    gripper = GripperGoal(True, wait_for_grasp=True, timeout=1.5)
    assert convert.gripper_goal_from_msg(convert.gripper_goal_to_msg(gripper)) == gripper
    assert convert.perception_goal_from_msg(convert.perception_goal_to_msg(PerceptionGoal("red"))) == PerceptionGoal(
        "red"
    )


def test_bad_goal_messages_raise_with_reasons() -> None:
    message = convert.cartesian_goal_to_msg(CartesianGoal(POSE))
    message.target.orientation.w = 0.0
    message.target.orientation.z = 0.0
    with pytest.raises(ValueError, match="bad target pose"):
        convert.cartesian_goal_from_msg(message)
    with pytest.raises(ValueError, match="object_name is empty"):
        convert.perception_goal_from_msg(convert.perception_goal_to_msg(PerceptionGoal("")))
    with pytest.raises(ValueError, match="unknown goal status code 0"):
        convert.status_from_code(0)


def test_feedback_and_results_round_trip() -> None:
    feedback = CartesianFeedback(0.5, POSE, 1.25)
    assert convert.cartesian_feedback_from_msg(convert.cartesian_feedback_to_msg(feedback)) == feedback
    gripper = GripperFeedback(True, None, "red")
    assert convert.gripper_feedback_from_msg(convert.gripper_feedback_to_msg(gripper)) == gripper
    moved = ActionResult(GoalStatus.SUCCEEDED, "", POSE)
    message = convert.cartesian_result_to_msg(moved, Pose(), 2.0)
    assert message.success and convert.seconds(message.stamp) == 2.0
    assert convert.cartesian_result_from_msg(message) == moved
    rejected = ActionResult(GoalStatus.REJECTED, "busy")
    assert convert.cartesian_result_from_msg(convert.cartesian_result_to_msg(rejected, POSE, 0.0)) == rejected
    held = ActionResult(GoalStatus.SUCCEEDED, "", "red")
    message = convert.gripper_result_to_msg(held, None, 1.0)
    assert message.holding and convert.gripper_result_from_msg(message) == held
    perceived = PerceivedObject("red", POSE, ((0.5, -0.2, 0.15),), (0.5, -0.2, 0.15), False)
    located = ActionResult(GoalStatus.SUCCEEDED, "", perceived)
    assert convert.perception_result_from_msg(convert.perception_result_to_msg(located, 1.0), "red") == located
    seen = ActionResult(GoalStatus.SUCCEEDED, "", dataclasses.replace(perceived, source="camera", residual=3e-4))
    assert convert.perception_result_from_msg(convert.perception_result_to_msg(seen, 1.0), "red") == seen
    hidden = ActionResult(GoalStatus.ABORTED, "'red' is partly hidden", None, "occluded")
    assert convert.perception_result_from_msg(convert.perception_result_to_msg(hidden, 1.0), "red") == hidden


def test_an_observation_round_trips_through_four_messages() -> None:
    observation = Observation(
        time=3.5,
        wall_time=10.0,
        tip=POSE,
        joint_positions=(0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8),
        suction=True,
        held_object="red",
        objects=(ObjectState("red", POSE, True), ObjectState("blue", Pose((0.4, 0.1, 0.025)), False)),
    )
    messages = convert.observation_to_msgs(observation, AGENT)
    assert {convert.nanoseconds(m.header.stamp) for m in messages} == {3_500_000_000}
    assert convert.observation_from_msgs(*messages, AGENT, wall_time=10.0) == observation
    joints = messages[0]
    joints.name, joints.position = list(reversed(joints.name)), list(reversed(joints.position))
    assert convert.observation_from_msgs(*messages, AGENT, 10.0).joint_positions == observation.joint_positions


def test_specs_and_images() -> None:
    spec = ObjectSpec("red", "red", (0.05, 0.05, 0.1), (0.0, 0.0, 0.0), ((0.0, 0.0, 0.05),), ((0.025, 0.025, 0.05),))
    assert convert.object_spec_from_msg(convert.object_spec_to_msg(spec)) == spec
    described = convert.describe_response(AGENT, (spec,), "default", {"red": (0.5, 0.1)})
    assert convert.agent_from_describe(described) == AGENT
    assert convert.objects_from_describe(described) == (spec,)
    image = np.random.default_rng(1).integers(0, 255, (4, 6, 3), dtype=np.uint8)
    frame = convert.frame_from_image_msg(convert.image_msg(CameraFrame(1.0, image), "camera"))
    assert frame.time == 1.0 and np.array_equal(frame.image, image)
    depth = convert.depth_image_msg(1.0, np.full((4, 6), 1.5, dtype=np.float32), "camera")
    assert depth.encoding == "32FC1" and depth.step == 24
    info = convert.camera_info_msg(1.0, 640, 480, math.pi / 2, "camera")
    assert info.k[0] == pytest.approx(240.0) and info.k[2] == pytest.approx(319.5)


def test_realsense_depth_and_camera_info() -> None:
    metres = np.array([[0.0, 1.2344, np.inf], [np.nan, 0.5, 70.0]], dtype=np.float32)
    msg = convert.depth_mm_image_msg(2.0, metres, "camera_color_optical_frame")
    assert msg.encoding == "16UC1" and msg.step == 6
    assert convert.depth_from_image_msg(msg) == pytest.approx(np.array([[0.0, 1.234, 0.0], [0.0, 0.5, 0.0]]))
    wide = convert.depth_image_msg(2.0, metres, "camera")
    back = convert.depth_from_image_msg(wide)
    assert back.dtype == np.float32 and back[0, 1] == pytest.approx(1.2344) and back[0, 2] == 0.0
    msg.encoding = "rgb8"
    with pytest.raises(ValueError, match="16UC1, mono16, 32FC1"):
        convert.depth_from_image_msg(msg)
    intrinsics = CameraIntrinsics(640, 480, 615.2, 615.9, 322.1, 238.7)  # a D415's color stream
    info = convert.intrinsics_to_camera_info(2.0, intrinsics, "camera_color_optical_frame")
    assert convert.intrinsics_from_camera_info(info) == intrinsics
    info.d = [0.1, 0.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="distortion"):
        convert.intrinsics_from_camera_info(info)
