"""A cell split as a real one is: the robot's node without a locate of its own (``instructo ros2-twin
--no-locate``), ``instructo perception-node`` beside it serving NS/locate from the robot's camera
topics, and Ros2Robot (and a Session) in this process, unchanged."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("instructo_interfaces", reason="ROS 2 is not installed here: run `make ros2`")

from instructo.api.session import Session
from instructo.demo import run_align_brick
from instructo.geometry import Pose
from instructo.robot.interface import CartesianGoal, GoalStatus, GripperGoal, PerceivedObject, PerceptionGoal
from instructo.robot.ros2 import Ros2Robot
from tests.robot.ros2.nodes import InstructoNode, TwinNode

POSITION_BOUND = 0.003  # m
ANGLE_BOUND = 0.035  # rad, 2 deg


@pytest.fixture(scope="module")
def cell(namespace: str) -> Iterator[TwinNode]:
    twin = TwinNode(namespace, "--no-locate")
    try:
        # the twin's node publishes its depth as 32FC1 on camera/depth/image_raw, registered to color
        perception = InstructoNode(
            "perception-node", "Serving locate", namespace, "--no-objects", "--depth-topic", "camera/depth/image_raw"
        )
        try:
            yield twin
        finally:
            assert perception.stop() == 0, perception.output
    finally:
        assert twin.stop() == 0, twin.output


def locate(robot: Ros2Robot, name: str) -> PerceivedObject:
    result = robot.perception.send_goal(PerceptionGoal(name)).result(20)
    assert result is not None and result.status is GoalStatus.SUCCEEDED, result
    assert isinstance(result.value, PerceivedObject)
    return result.value


def test_locate_is_served_by_the_perception_node(cell: TwinNode) -> None:
    with Ros2Robot(cell.namespace) as robot:
        start = robot.snapshot()
        truth = {o.name: o.pose for o in robot.observe().objects}
        for name in ("red", "yellow", "purple"):
            seen = locate(robot, name)
            assert seen.source == "camera" and seen.residual is not None
            assert seen.pose.distance_to(truth[name]) < POSITION_BOUND, name
        # the held brick: its pose from the grasp, which the node follows on the twin's vacuum and tip_pose
        red = locate(robot, "red")
        x, y, z = red.key_point
        down = Pose((x, y, z + 0.05), (0.0, 0.0, 0.0, 1.0))
        touch = Pose((x, y, z - 0.002), (0.0, 0.0, 0.0, 1.0))
        assert robot.cartesian.send_goal(CartesianGoal(down, speed=0.2)).result(30).succeeded  # type: ignore[union-attr]
        suction = robot.gripper.send_goal(GripperGoal(True, wait_for_grasp=True, timeout=5.0))
        pressed = robot.cartesian.send_goal(CartesianGoal(touch, speed=0.05, stop_on_grasp=True)).result(30)
        assert pressed is not None and pressed.succeeded, pressed
        assert (held := suction.result(10)) is not None and held.succeeded, held
        lifted = robot.cartesian.send_goal(CartesianGoal(down, speed=0.1)).result(30)
        assert lifted is not None and lifted.succeeded, lifted
        seen = locate(robot, "red")
        true_red = next(o.pose for o in robot.observe().objects if o.name == "red")
        assert seen.source == "grasp" and seen.held
        assert seen.pose.distance_to(true_red) < POSITION_BOUND and seen.pose.angle_to(true_red) < ANGLE_BOUND
        # another brick is still seen by the camera, the held one's outline cut out of the images
        assert locate(robot, "green").source == "camera"
        assert robot.gripper.send_goal(GripperGoal(False)).result(10).succeeded  # type: ignore[union-attr]
        robot.restore(start)


@pytest.mark.slow
def test_align_brick_with_the_perception_node(cell: TwinNode, tmp_path: Path) -> None:
    with Session(data_dir=tmp_path, robot=f"ros2:{cell.namespace}", echo=False) as session:
        run = run_align_brick(session, progress=lambda _line: None)
    assert [step.status for step in run.steps] == ["succeeded"] * len(run.steps), [
        (step.instruction, step.reason) for step in run.steps
    ]
    assert run.ok, [(brick.name, brick.error, brick.tilt) for brick in run.bricks]
