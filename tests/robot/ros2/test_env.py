"""The ROS 2 environment helper (no ROS needed)."""

from __future__ import annotations

import builtins
from typing import Any

import pytest

from instructo.errors import RobotError, ValidationError
from instructo.robot.ros2 import env, is_ros2_spec


def test_discovery_stays_on_this_machine_unless_the_user_chose(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(env.DISCOVERY_RANGE, raising=False)
    env.prepare_environment()
    assert env.os.environ[env.DISCOVERY_RANGE] == "LOCALHOST"
    monkeypatch.setenv(env.DISCOVERY_RANGE, "SUBNET")
    env.prepare_environment()
    assert env.os.environ[env.DISCOVERY_RANGE] == "SUBNET"


@pytest.mark.parametrize(
    ("spec", "namespace"),
    [("ros2:/panda", "/panda"), ("ros2:panda/", "/panda"), ("ros2:", ""), ("ros2:/a/b_2", "/a/b_2")],
)
def test_specs(spec: str, namespace: str) -> None:
    assert is_ros2_spec(spec)
    assert env.namespace_from_spec(spec) == namespace


@pytest.mark.parametrize("spec", ["twin", "ros:/panda", "ros2:/9lives", "ros2:/pan-da"])
def test_bad_specs(spec: str) -> None:
    with pytest.raises(ValidationError):
        env.namespace_from_spec(spec)


def test_without_ros2_the_error_names_the_fix(monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def no_rclpy(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "rclpy" or name.startswith("rclpy."):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.delitem(env.sys.modules, "rclpy", raising=False)
    monkeypatch.setattr(builtins, "__import__", no_rclpy)
    with pytest.raises(RobotError, match="make ros2"):
        env.require_ros2()


def test_the_cli_has_ros2_twin_and_serve_robot() -> None:
    from instructo.cli import build_parser

    args = build_parser().parse_args(["ros2-twin", "--namespace", "/arm", "--meshcat", "--camera-rate", "2"])
    assert (args.namespace, args.meshcat, args.camera_rate, args.scene) == ("/arm", True, 2.0, None)
    assert build_parser().parse_args(["serve", "--robot", "ros2:/arm"]).robot == "ros2:/arm"
    assert build_parser().parse_args(["serve"]).robot == "twin"


def test_a_session_names_the_robot_spec_it_cannot_use(tmp_path: Any) -> None:
    from instructo.api.session import Session

    with pytest.raises(ValidationError, match="ros2:NAMESPACE"):
        Session(data_dir=tmp_path, robot="ros3:/arm")
