"""The paper's AlignBrick experiment end to end over ROS 2: the twin's node in one process, the
session (graph, controller) in this one, as a user runs it from two terminals."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("instructo_interfaces", reason="ROS 2 is not installed here: run `make ros2`")

from instructo.api.session import Session
from instructo.demo import run_align_brick
from tests.robot.ros2.nodes import TwinNode


@pytest.mark.slow
def test_align_brick_over_ros2(twin_node: TwinNode, tmp_path: Path) -> None:
    with Session(data_dir=tmp_path, robot=f"ros2:{twin_node.namespace}", echo=False) as session:
        assert type(session.local.robot).__name__ == "Ros2Robot"
        run = run_align_brick(session, progress=lambda _line: None)
        undone = session.undo()
    assert [step.status for step in run.steps] == ["succeeded"] * len(run.steps), [
        (step.instruction, step.reason) for step in run.steps
    ]
    assert run.ok, [(brick.name, brick.error, brick.tilt) for brick in run.bricks]
    assert undone.status == "succeeded", undone.reason  # undo works over ROS: snapshot and restore services
    # its speed is bench/ros2.py's to measure: on a loaded 2-core machine it varies tenfold
    print(f"AlignBrick over ROS 2: {run.wall_time:.1f} s wall, real-time factor {run.real_time_factor:.2f}")
