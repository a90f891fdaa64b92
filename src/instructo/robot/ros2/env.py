"""The ROS 2 environment: is ROS installed here, keep traffic on this machine, parse ``ros2:NS``.

Nothing here imports rclpy at module level: instructo imports without ROS 2.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

from instructo.errors import RobotError, ValidationError

__all__ = [
    "DISCOVERY_RANGE",
    "INSTALL_HINT",
    "clean_shared_memory",
    "namespace_from_spec",
    "normalize_namespace",
    "prepare_environment",
    "require_ros2",
]

DISCOVERY_RANGE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
INSTALL_HINT = (
    "run `make ros2` in instructo's checkout (it installs the extra `pip install -e '.[ros2]'`, the ROS 2 "
    "Kilted wheels, and builds ros2/instructo_interfaces into the venv)"
)


def prepare_environment() -> None:
    """Keep DDS discovery on this machine unless the user chose otherwise: sets
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` when it is unset. Call before ``rclpy.init``."""
    if not os.environ.get(DISCOVERY_RANGE):
        os.environ[DISCOVERY_RANGE] = "LOCALHOST"


def require_ros2() -> None:
    """Raise RobotError naming the fix when rclpy or instructo's interface package is missing."""
    for module, what in (
        ("rclpy", "rclpy (the ROS 2 Python client library)"),
        ("instructo_interfaces.action", "the instructo_interfaces package"),
        ("sensor_msgs.msg", "sensor_msgs"),
        ("std_srvs.srv", "std_srvs"),
    ):
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise RobotError(
                f"ROS 2 is not usable from this Python ({what} is missing: {exc}); {INSTALL_HINT}"
            ) from exc


def normalize_namespace(namespace: str) -> str:
    """``panda``, ``/panda/`` -> ``/panda``; ``""`` and ``/`` -> ``""`` (the root namespace)."""
    parts = [part for part in namespace.strip().split("/") if part]
    for part in parts:
        if not (part[0].isalpha() or part[0] == "_") or not all(c.isalnum() or c == "_" for c in part):
            raise ValidationError(
                f"bad ROS 2 namespace {namespace!r}: each part starts with a letter or _ and holds only "
                "letters, digits and _"
            )
    return "".join(f"/{part}" for part in parts)


def namespace_from_spec(spec: str) -> str:
    """The namespace in a robot spec ``ros2:NS`` (``ros2:/panda``; ``ros2:`` alone: the root)."""
    scheme, sep, namespace = spec.partition(":")
    if not sep or scheme != "ros2":
        raise ValidationError(f"a ROS 2 robot is written 'ros2:NAMESPACE' (e.g. 'ros2:/panda'), not {spec!r}")
    return normalize_namespace(namespace)


def clean_shared_memory(timeout: float = 20.0) -> bool:
    """Remove Fast DDS shared-memory segments no live process uses (``fastdds shm clean``); a process
    killed without shutdown leaves about 0.5 MB in /dev/shm. False if the tool is not installed."""
    tool = Path(sys.prefix) / "tools" / "fastdds" / "fastdds.py"
    if not tool.is_file():
        return False
    completed = subprocess.run(
        [sys.executable, str(tool), "shm", "clean"], capture_output=True, timeout=timeout, check=False
    )
    return completed.returncode == 0
