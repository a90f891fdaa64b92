"""pause() and resume() over ROS 2: the goal cancelled through the action interface (the node's twin
holds still) and sent again, so the move ends at its target."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

pytest.importorskip("instructo_interfaces", reason="ROS 2 is not installed here: run `make ros2`")

from instructo.api.session import Session
from instructo.kg import TaskStatus
from tests.robot.ros2.nodes import TwinNode


def test_pause_holds_a_move_over_ros2_and_resume_ends_it_at_its_target(twin_node: TwinNode, tmp_path: Path) -> None:
    with Session(data_dir=tmp_path, robot=f"ros2:{twin_node.namespace}", echo=False) as session:
        robot = session.local.robot
        assert robot is not None
        start = robot.observe().tip
        move = session.move_hand(translation=[0, -20, 0], wait=False)
        deadline = time.monotonic() + 30
        while abs(robot.observe().tip.translation[1] - start.translation[1]) < 0.03:
            assert time.monotonic() < deadline, "the move never got 3 cm on its way"
            time.sleep(0.01)
        paused = session.pause()
        assert paused.ok and session.result(move).status is TaskStatus.PAUSED, paused
        held = robot.observe().tip
        time.sleep(0.5)
        assert robot.observe().tip.distance_to(held) < 0.001  # held still
        assert start.translation[1] - held.translation[1] < 0.19  # short of the target
        assert session.resume().ok
        assert session.result(move).status is TaskStatus.SUCCEEDED
        end = robot.observe().tip
        assert end.translation[1] == pytest.approx(start.translation[1] - 0.20, abs=0.0025)
        assert session.undo().ok
