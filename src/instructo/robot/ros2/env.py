"""The ROS 2 environment: is ROS installed here, keep traffic on this machine, parse ``ros2:NS``.

Nothing here imports rclpy at module level: instructo imports without ROS 2.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import time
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


def clean_shared_memory(timeout: float = 20.0, shm: Path = Path("/dev/shm")) -> list[str]:
    """Remove the Fast DDS shared memory that no live process uses; the names removed.

    A process that dies without shutting down (SIGKILL) leaves about 0.5 MB in /dev/shm. Fast DDS's
    own ``fastdds shm clean`` removes dead segments and ports that still have a listener lock file;
    a port left with no lock file at all (no listener) is removed here, when it is more than 10 s old
    and no process maps it."""
    tool = Path(sys.prefix) / "tools" / "fastdds" / "fastdds.py"
    if tool.is_file():
        subprocess.run([sys.executable, str(tool), "shm", "clean"], capture_output=True, timeout=timeout, check=False)
    removed: list[str] = []
    if not shm.is_dir():
        return removed
    names = {entry.name for entry in shm.iterdir()}
    ports = [n for n in names if n.startswith("fastdds_port") and n[len("fastdds_port") :].isdigit()]
    orphans = [p for p in ports if f"{p}_el" not in names and f"{p}_sl" not in names]
    if not orphans:
        return removed
    mapped = _mapped_shm_names()
    now = time.time()
    for port in orphans:
        files = [shm / port, shm / f"sem.{port}_mutex"]
        if any(f.name in mapped for f in files):
            continue
        try:
            if now - (shm / port).stat().st_mtime < 10.0:
                continue
            for file in files:
                file.unlink(missing_ok=True)
                removed.append(file.name)
        except OSError:
            continue
    return removed


def _mapped_shm_names() -> set[str]:
    """Names of /dev/shm files any process maps now."""
    names: set[str] = set()
    for maps in Path("/proc").glob("[0-9]*/maps"):
        try:
            text = maps.read_text()
        except OSError:
            continue
        for line in text.splitlines():
            path = line.rsplit(" ", 1)[-1]
            if path.startswith("/dev/shm/"):
                names.add(path[len("/dev/shm/") :])
    return names
