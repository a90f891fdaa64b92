"""The twin's node and Ros2Robot over ROS 2, in two processes: goals, feedback, bad goals rejected
with reasons over the wire, stop() and cancel, observations, snapshot and restore, the camera."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

pytest.importorskip("instructo_interfaces", reason="ROS 2 is not installed here: run `make ros2`")

from instructo.geometry import Pose
from instructo.robot.interface import CartesianGoal, GoalStatus, GripperGoal, PerceptionGoal
from instructo.robot.ros2 import Ros2Robot
from tests.robot.ros2.nodes import TwinNode

CONTROL_PERIOD = 0.01  # s of robot time: the twin's control tick


@pytest.fixture(scope="module")
def connected(twin_node: TwinNode) -> Iterator[tuple[Ros2Robot, object]]:
    with Ros2Robot(twin_node.namespace) as robot:
        yield robot, robot.snapshot()


@pytest.fixture
def robot(connected: tuple[Ros2Robot, object]) -> Ros2Robot:
    """The module's connection, its robot back at the start."""
    robot, start = connected
    robot.stop()
    robot.restore(start)  # type: ignore[arg-type]
    return robot


def above(pose: Pose, dz: float) -> Pose:
    x, y, z = pose.translation
    return Pose((x, y, z + dz), pose.orientation)


def test_describe_and_observe(robot: Ros2Robot) -> None:
    assert robot.agent.name == "panda" and len(robot.agent.joint_names) == 7
    assert {o.name for o in robot.objects()} == {"red", "green", "blue", "yellow", "orange", "purple"}
    assert robot.scene.targets  # the demo's goals came over the wire
    observation = robot.observe()
    assert len(observation.joint_positions) == 7 and not observation.suction
    assert {o.name for o in observation.objects} == {o.name for o in robot.objects()}
    assert robot.alive()


def test_move_with_feedback_and_fresh_observation(robot: Ros2Robot) -> None:
    target = above(robot.observe().tip, 0.05)
    handle = robot.cartesian.send_goal(CartesianGoal(target, speed=0.1))
    result = handle.result(30)
    assert result is not None and result.status is GoalStatus.SUCCEEDED, result
    assert handle.feedback is not None and handle.feedback.progress > 0.9
    assert result.value is not None and result.value.distance_to(target) < 0.002
    # the handle completed only once the topics had caught up: the post-condition reads the arrival
    assert robot.observe().tip.distance_to(target) < 0.0025


def test_locate(robot: Ros2Robot) -> None:
    result = robot.perception.send_goal(PerceptionGoal("red")).result(10)
    assert result is not None and result.succeeded
    assert result.value is not None and result.value.name == "red" and len(result.value.affordances) > 0
    assert result.value.pose.distance_to(robot.observe().object("red").pose) < 1e-6


@pytest.mark.parametrize(
    ("goal", "reason"),
    [
        (PerceptionGoal("pink"), "unknown object 'pink'; known: red"),
        (CartesianGoal(Pose((math.nan, 0.0, 0.3))), "non-finite"),
        (CartesianGoal(Pose((0.45, 0.0, 0.3)), speed=5.0), "speed"),
        (CartesianGoal(Pose((3.0, 0.0, 0.3))), "outside the workspace"),
        (CartesianGoal(Pose((0.45, 0.0, -0.05))), "inside the table"),
        (GripperGoal(True, wait_for_grasp=True, timeout=math.inf), "timeout must be a finite number"),
    ],
)
def test_bad_goals_are_rejected_with_reasons(robot: Ros2Robot, goal: object, reason: str) -> None:
    channel = {PerceptionGoal: robot.perception, CartesianGoal: robot.cartesian, GripperGoal: robot.gripper}[type(goal)]
    result = channel.send_goal(goal).result(10)  # type: ignore[attr-defined]
    assert result is not None and result.status is GoalStatus.REJECTED
    assert reason in result.reason


def test_a_busy_server_rejects_a_second_goal(robot: Ros2Robot) -> None:
    tip = robot.observe().tip
    first = robot.cartesian.send_goal(CartesianGoal(above(tip, 0.10), speed=0.05))
    _wait_for(lambda: first.status is GoalStatus.ACTIVE and first.feedback is not None)
    second = robot.cartesian.send_goal(CartesianGoal(above(tip, 0.05))).result(10)
    assert second is not None and second.status is GoalStatus.REJECTED and "busy" in second.reason
    robot.stop()
    assert first.result(5) is not None and first.status is GoalStatus.PREEMPTED


def test_stop_cancels_a_running_goal_within_a_tick_plus_transport(robot: Ros2Robot) -> None:
    handle = robot.cartesian.send_goal(CartesianGoal(above(robot.observe().tip, 0.15), speed=0.05))
    _wait_for(lambda: handle.feedback is not None and handle.feedback.progress > 0.05)
    before = handle.feedback
    started = time.perf_counter()
    robot.stop()
    latency = time.perf_counter() - started
    result = handle.result(0)
    assert result is not None and result.status is GoalStatus.PREEMPTED, result
    print(f"stop() -> PREEMPTED in {latency * 1000:.1f} ms")
    assert latency < 0.5  # one control tick (10 ms of robot time) plus transport, on a loaded machine
    # the arm held where it was: it went on for no more than a few ticks after the last feedback
    assert before is not None and result.value is not None
    assert result.value.distance_to(before.tip) < 0.05 * 10 * CONTROL_PERIOD + 0.002


def test_cancel_one_goal(robot: Ros2Robot) -> None:
    handle = robot.cartesian.send_goal(CartesianGoal(above(robot.observe().tip, 0.15), speed=0.05))
    _wait_for(lambda: handle.status is GoalStatus.ACTIVE)
    handle.cancel()
    result = handle.result(5)
    assert result is not None and result.status is GoalStatus.PREEMPTED


def test_suction_grasps_over_the_wire(robot: Ros2Robot) -> None:
    red = robot.perception.send_goal(PerceptionGoal("red")).result(10)
    assert red is not None and red.value is not None
    key = red.value.key_point
    touch = Pose(key, robot.observe().tip.orientation)
    on = robot.gripper.send_goal(GripperGoal(True))
    assert (on.result(10) or on).status is GoalStatus.SUCCEEDED  # type: ignore[union-attr]
    move = robot.cartesian.send_goal(CartesianGoal(Pose((key[0], key[1], key[2] - 0.01)), stop_on_grasp=True))
    result = move.result(30)
    assert result is not None and result.succeeded, result
    observation = robot.observe()
    assert observation.suction and observation.held_object == "red"
    assert touch.distance_to(observation.tip) < 0.02


def test_snapshot_and_restore(robot: Ros2Robot) -> None:
    start = robot.observe()
    snapshot = robot.snapshot()
    moved = robot.cartesian.send_goal(CartesianGoal(above(start.tip, 0.05))).result(30)
    assert moved is not None and moved.succeeded
    robot.restore(snapshot)
    back = robot.observe()
    assert back.time == pytest.approx(snapshot.time)
    assert back.tip.distance_to(start.tip) < 1e-6


def test_observations_are_delivered_once_each(robot: Ros2Robot) -> None:
    seen: list[float] = []
    lock = threading.Lock()

    def collect(observation: object) -> None:
        with lock:
            seen.append(observation.time)  # type: ignore[attr-defined]

    unsubscribe = robot.subscribe(collect)
    try:
        result = robot.cartesian.send_goal(CartesianGoal(above(robot.observe().tip, 0.03))).result(30)
        assert result is not None and result.succeeded
        time.sleep(1.0)  # heartbeats repeat the last observation: none is delivered again
    finally:
        unsubscribe()
    assert len(seen) >= 3
    assert len(seen) == len(set(seen))


def test_camera_frames_and_depth(robot: Ros2Robot) -> None:
    frame = robot.camera_frame()
    assert frame.image.shape == (480, 640, 3) and frame.image.dtype == np.uint8
    assert frame.time >= robot.observe().time - 1e-9
    depth, info = _depth_image(robot.namespace)
    assert depth.shape == (480, 640) and np.isfinite(depth).mean() > 0.5
    assert 0.5 < float(np.nanmin(depth[np.isfinite(depth)])) < 3.0  # the table and bricks, a metre or two away
    assert info.k[0] == pytest.approx(240 / math.tan(0.7854 / 2), rel=1e-3)


def _depth_image(namespace: str) -> tuple[np.ndarray, object]:
    """The depth image and its camera info, with a plain rclpy node of the test's own."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from sensor_msgs.msg import CameraInfo, Image

    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node("depth_probe", context=context)
    got: dict[str, object] = {}
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(Image, f"{namespace}/camera/depth/image_raw", lambda m: got.setdefault("image", m), 1)
    node.create_subscription(
        CameraInfo, f"{namespace}/camera/depth/camera_info", lambda m: got.setdefault("info", m), latched
    )
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + 10
        while len(got) < 2 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.shutdown(timeout_sec=2)
        node.destroy_node()
        context.try_shutdown()
    assert len(got) == 2, f"no depth image from {namespace}: got {sorted(got)}"
    image = got["image"]
    assert image.encoding == "32FC1"  # type: ignore[attr-defined]
    depth = np.frombuffer(bytes(image.data), dtype=np.float32).reshape(image.height, image.width)  # type: ignore[attr-defined]
    return depth, got["info"]


def _wait_for(condition: object, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():  # type: ignore[operator]
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.005)
