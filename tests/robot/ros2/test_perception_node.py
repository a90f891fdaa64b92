"""``instructo perception-node`` in a process of its own, locating from RealSense topic names.

One process (``instructo camera-publisher``) renders the twin's workspace camera over a scene whose
bricks are moved and turned (and a grey box carries a marker), degrades each frame as a RealSense
D415 would take it (``--camera-noise d415``), and publishes its frames as realsense2_camera does
(rgb8 color, 16UC1 mm depth aligned to it, camera_info); the perception node runs in another; this
test sends ``locate`` goals through the ROS 2 action and compares the poses with the twin's true ones.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from instructo.geometry import Pose
from instructo.robot.ros2.env import prepare_environment
from instructo.robot.twin.scene import default_scene_path
from tests.robot.ros2.nodes import InstructoNode

# moved (cm) and turned (deg) from the paper's scene: every brick off its grid and off square
MOVES = {
    "red": (1.5, -1.0, 17.0),
    "green": (-1.0, 2.0, -23.0),
    "blue": (2.0, 1.0, 31.0),
    "yellow": (-1.5, -2.0, 8.0),
    "orange": (1.0, 1.5, -38.0),
    "purple": (-2.0, 1.0, 12.0),
}
# a grey part the camera finds by its marker, not its colour
GREY_BOX = {
    "name": "grey_box",
    "shape": "box",
    "size": [0.08, 0.08, 0.04],
    "rgba": [0.5, 0.5, 0.52, 1.0],
    "position_xy": [0.70, 0.12],
    "yaw_deg": 25.0,
    "marker": {"dictionary": "DICT_4X4_50", "id": 3, "size": 0.06, "face": "top"},
}
TURNS = {**{name: yaw for name, (_, _, yaw) in MOVES.items()}, "grey_box": 25.0}
POSITION_BOUND = 0.003  # m
YAW_BOUND = 2.0  # deg


def moved_scene(folder: Path) -> Path:
    data = yaml.safe_load(default_scene_path().read_text())
    for brick in data["bricks"]:
        dx, dy, yaw = MOVES[brick["name"]]
        x, y = brick["position_xy"]
        brick["position_xy"] = [x + dx / 100.0, y + dy / 100.0]
        brick["yaw_deg"] = yaw
    data["objects"] = [GREY_BOX]
    data["name"] = "moved"
    path = folder / "moved.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


class Publisher(InstructoNode):
    """``instructo camera-publisher``: the true poses come first, as one JSON line."""

    def truth(self) -> dict[str, Pose]:
        for line in self.lines:
            if line.startswith("{"):
                poses = json.loads(line)["ground_truth"]
                return {name: Pose(tuple(p["translation"]), tuple(p["orientation"])) for name, p in poses.items()}
        raise AssertionError(f"no ground truth printed: {self.output}")


@pytest.fixture(scope="module")
def cell(namespace: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Pose]]:
    scene = moved_scene(tmp_path_factory.mktemp("scene"))
    args = ("--scene", str(scene))
    noisy = ("--camera-noise", "d415", "--rate", "10")  # a D415's depth noise, holes, colour gain and noise
    camera = Publisher("camera-publisher", "Publishing the twin's camera", namespace, *args, *noisy)
    try:
        # the D415's depth model for the tolerances; 10 frames averaged (the default with it), which the
        # publisher renders at 3-10 Hz on a loaded machine
        averaged = ("--depth-noise", "d415", "--frame-timeout", "15")
        perception = InstructoNode("perception-node", "Serving locate", namespace, *args, *averaged)
        try:
            yield camera.truth()
        finally:
            assert perception.stop() == 0, perception.output
    finally:
        assert camera.stop() == 0, camera.output


class LocateClient:
    """A bare rclpy action client on NS/locate (what Ros2Robot sends, without the rest of the contract)."""

    def __init__(self, namespace: str) -> None:
        prepare_environment()
        import rclpy
        from instructo_interfaces.action import Locate
        from rclpy.action import ActionClient
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.Locate = Locate
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f"locate_test_{os.getpid()}", context=self.context)
        self.client = ActionClient(self.node, Locate, f"{namespace}/locate")
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.objects: list[Any] = []
        from instructo_interfaces.msg import ObjectStates

        self.node.create_subscription(ObjectStates, f"{namespace}/objects", self.objects.append, 10)
        assert self.client.wait_for_server(timeout_sec=30.0), "no locate server"

    def locate(self, name: str, timeout: float = 20.0) -> Any:
        goal = self.client.send_goal_async(self.Locate.Goal(object_name=name))
        self.executor.spin_until_future_complete(goal, timeout_sec=timeout)
        handle = goal.result()
        assert handle is not None and handle.accepted
        result = handle.get_result_async()
        self.executor.spin_until_future_complete(result, timeout_sec=timeout)
        assert result.done(), f"no result for {name} in {timeout} s"
        return result.result().result

    def spin(self, seconds: float) -> None:
        import time

        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        self.client.destroy()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture(scope="module")
def client(namespace: str, cell: dict[str, Pose]) -> Iterator[LocateClient]:
    made = LocateClient(namespace)
    try:
        yield made
    finally:
        made.close()


def yaw(orientation: tuple[float, ...]) -> float:
    x, y, z, w = orientation
    return math.degrees(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def square_yaw_error(a: float, b: float) -> float:
    """deg between two yaws of a box with a square footprint (the same every 90 deg)."""
    return abs((a - b + 45.0) % 90.0 - 45.0)


def test_every_brick_is_located_within_bounds_of_its_true_pose(client: LocateClient, cell: dict[str, Pose]) -> None:
    errors = {}
    for name, true_pose in cell.items():
        result = client.locate(name)
        assert result.success, f"{name}: {result.reason} ({result.code})"
        assert result.source == "camera" and result.residual > 0.0
        assert ("marker 3" in result.reason) == (name == "grey_box"), result.reason
        p = result.pose.position
        position_error = math.dist((p.x, p.y, p.z), true_pose.translation)
        q = result.pose.orientation
        yaw_error = square_yaw_error(yaw((q.x, q.y, q.z, q.w)), yaw(true_pose.orientation))
        errors[name] = (position_error * 1000.0, yaw_error)
        assert position_error < POSITION_BOUND, f"{name}: {position_error * 1000:.2f} mm off"
        assert yaw_error < YAW_BOUND, f"{name}: yaw {yaw_error:.2f} deg off"
        assert abs(yaw(true_pose.orientation) - TURNS[name]) < 1.0  # the twin's object is turned as asked
    print("position (mm), yaw (deg) errors:", json.dumps({n: [round(e, 3) for e in v] for n, v in errors.items()}))


def test_an_unknown_object_is_rejected_with_the_known_ones(client: LocateClient) -> None:
    result = client.locate("teapot")
    assert not result.success and result.status == 4  # REJECTED
    assert "teapot" in result.reason and "red" in result.reason


def test_the_located_objects_are_published(client: LocateClient, cell: dict[str, Pose]) -> None:
    client.locate("red")
    client.spin(1.0)
    assert client.objects, "nothing on NS/objects"
    latest = {o.name: o for o in client.objects[-1].objects}
    assert "red" in latest and not latest["red"].held
    p = latest["red"].pose.position
    assert math.dist((p.x, p.y, p.z), cell["red"].translation) < POSITION_BOUND
    assert client.objects[-1].header.stamp.sec > 0  # the camera's clock (the host's, as a RealSense's)
