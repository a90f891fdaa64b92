"""A second, short-lived twin with the non-default options: paced to real time, Meshcat on."""

import time
import urllib.request

import pytest

from instructo.errors import RobotError, ValidationError
from instructo.geometry import Pose
from instructo.robot.interface import CartesianGoal, GoalStatus, PerceptionGoal
from instructo.robot.twin import DrakeTwin, TwinConfig


def test_paced_twin_with_meshcat_on_localhost_then_closed_cleanly():
    twin = DrakeTwin(TwinConfig(realtime_rate=1.0, meshcat=True, observation_rate=20.0))
    try:
        url = twin.meshcat_url
        assert url is not None and url.startswith("http://localhost:")
        with urllib.request.urlopen(url, timeout=5) as page:  # the 3-D view is served
            assert page.status == 200
        start = twin.time()
        wall = time.monotonic()
        result = twin.cartesian.send_goal(CartesianGoal(Pose((0.45, 0.05, 0.30)), speed=0.1)).result(30)
        assert result is not None and result.succeeded
        robot_seconds, wall_seconds = twin.time() - start, time.monotonic() - wall
        assert robot_seconds >= 0.5
        assert wall_seconds >= 0.9 * robot_seconds  # paced: not faster than real time
    finally:
        twin.close()
    assert twin.meshcat_url is None
    late = twin.perception.send_goal(PerceptionGoal("red")).result(5)
    assert late is not None and late.status is GoalStatus.REJECTED and "closed" in late.reason
    with pytest.raises(RobotError, match="closed"):
        twin.observe()
    twin.close()  # idempotent


def test_config_is_validated_with_clear_messages():
    with pytest.raises(ValidationError, match="time_step"):
        TwinConfig(time_step=0.0)
    with pytest.raises(ValidationError, match="whole multiple"):
        TwinConfig(time_step=0.003, control_period=0.01)
    with pytest.raises(ValidationError, match="known: sap, similar, lagged"):
        TwinConfig(contact_approximation="tamsi")
