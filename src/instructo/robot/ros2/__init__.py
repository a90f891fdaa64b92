"""The robot action interface over ROS 2: any Robot served as a node, and any node used as a Robot.

    instructo ros2-twin --namespace /panda                 # terminal 1: the twin as a ROS 2 node
    Session(robot="ros2:/panda")                            # terminal 2: drive it over ROS 2

    instructo perception-node --namespace /panda --scene CELL.yaml   # a real cell: locate from a RealSense

Modules: ``env`` (is ROS 2 here, localhost-only discovery, ``ros2:NS`` specs), ``convert``
(dataclasses <-> messages), ``assembly`` (one observation from four topics), ``node``
(``RobotNode``: a Robot served as a node), ``client`` (``Ros2Robot``: a node as a Robot), its
parts ``topics`` (the state topics and results waiting for them), ``liveness`` (is the node
heard), ``image`` (the latest camera image) and ``channel`` (one action's client);
``perception_node`` (``PerceptionNode``: NS/locate and NS/objects from a camera's topics) and its
parts ``rgbd`` (color, depth and camera_info paired into frames) and ``perceiver`` (the answers,
from frames and the grasp), ``camera_publisher`` (RGB-D frames on RealSense topic names); and
``serve`` (run a node until SIGINT/SIGTERM). rclpy is imported only inside this package, and only by
``convert``, ``node``, ``client``, ``channel``, ``perception_node``, ``camera_publisher`` and
``serve``: importing this package needs no ROS 2; using it without ROS 2 raises RobotError naming
``make ros2``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from instructo.robot.ros2.env import namespace_from_spec, prepare_environment, require_ros2

if TYPE_CHECKING:
    from instructo.robot.ros2.client import Ros2Robot, Ros2Snapshot
    from instructo.robot.ros2.node import RobotNode
    from instructo.robot.ros2.serve import serve_robot, serve_twin

__all__ = [
    "RobotNode",
    "Ros2Robot",
    "Ros2Snapshot",
    "is_ros2_spec",
    "namespace_from_spec",
    "prepare_environment",
    "require_ros2",
    "robot_from_spec",
    "serve_robot",
    "serve_twin",
]

_LAZY = {
    "Ros2Robot": "instructo.robot.ros2.client",
    "Ros2Snapshot": "instructo.robot.ros2.client",
    "RobotNode": "instructo.robot.ros2.node",
    "serve_robot": "instructo.robot.ros2.serve",
    "serve_twin": "instructo.robot.ros2.serve",
}


def is_ros2_spec(spec: object) -> bool:
    """True for a robot written ``ros2:NAMESPACE`` (e.g. ``ros2:/panda``)."""
    return isinstance(spec, str) and spec.startswith("ros2:")


def robot_from_spec(spec: str, **options: Any) -> Ros2Robot:
    """The robot a ``ros2:NAMESPACE`` string names, connected (``options`` go to ``Ros2Robot``)."""
    namespace = namespace_from_spec(spec)
    require_ros2()
    from instructo.robot.ros2.client import Ros2Robot

    return Ros2Robot(namespace, **options)


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    require_ros2()
    import importlib

    return getattr(importlib.import_module(module), name)
