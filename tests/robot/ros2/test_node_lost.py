"""The robot's node killed with SIGKILL mid-goal: the goal fails with a reason within seconds (no hang,
no crash), and the session goes on once a node is back under the same namespace."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest

pytest.importorskip("instructo_interfaces", reason="ROS 2 is not installed here: run `make ros2`")

from instructo.api.session import Session
from instructo.errors import RobotError
from instructo.robot.interface import GoalStatus
from instructo.robot.ros2 import Ros2Robot
from instructo.robot.ros2.env import clean_shared_memory
from tests.robot.ros2.nodes import TwinNode


@pytest.mark.slow
def test_node_killed_mid_goal_then_back(namespace: str, tmp_path: Path) -> None:
    node = TwinNode(namespace)
    try:
        with Session(data_dir=tmp_path, robot=f"ros2:{namespace}", echo=False) as session:
            robot = session.local.robot
            assert isinstance(robot, Ros2Robot)
            task = session.move_by_object("red", translation=[0, 0, 20], wait=False)
            deadline = time.monotonic() + 30
            while not any(h.status is GoalStatus.ACTIVE for h in robot.cartesian.handles()):
                assert time.monotonic() < deadline, "the task never moved the arm"
                time.sleep(0.01)
            handle = robot.cartesian.handles()[0]
            assert node.kill() == -signal.SIGKILL
            killed = time.monotonic()
            result = handle.result(10)
            lost_after = time.monotonic() - killed
            assert result is not None and result.status is GoalStatus.ABORTED
            assert "lost the robot" in result.reason, result.reason
            assert lost_after < 5.0
            failed = session.wait(task, timeout=20)
            assert failed.status == "failed" and "lost the robot" in failed.reason, failed

            # meanwhile: goals are refused with a reason, nothing hangs
            refused = session.move_by_object("red", translation=[0, 0, 5])
            assert refused.status == "failed" and refused.reason
            with pytest.raises(RobotError):
                robot.snapshot()

            node = TwinNode(namespace)  # back, under the same namespace
            deadline = time.monotonic() + 30
            while not robot.alive():
                assert time.monotonic() < deadline, "the new node was never heard from"
                time.sleep(0.05)
            again = session.pickup_brick("red", offset=3)
            assert again.status == "succeeded", again.reason
            print(f"goal lost {lost_after:.2f} s after SIGKILL")
    finally:
        node.stop()
        clean_shared_memory()  # the killed node's segments
