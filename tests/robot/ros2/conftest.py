"""ROS 2 tests: each module's robot node is a real ``instructo ros2-twin`` subprocess, in a ROS domain
and a namespace of this test run's own; everything is stopped (and /dev/shm cleaned) at the end."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from instructo.robot.ros2.env import clean_shared_memory
from tests.robot.ros2.nodes import TwinNode


@pytest.fixture(scope="session", autouse=True)
def ros_domain() -> Iterator[int]:
    """A ROS_DOMAIN_ID of this run's own (and localhost-only discovery) for this process and its nodes."""
    saved = {key: os.environ.get(key) for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    domain = 101 + os.getpid() % 100
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    try:
        yield domain
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        clean_shared_memory()


@pytest.fixture(scope="module")
def namespace(request: pytest.FixtureRequest) -> str:
    module = request.module.__name__.rsplit(".", 1)[-1]
    return f"/t{os.getpid()}_{module}"


@pytest.fixture(scope="module")
def twin_node(namespace: str) -> Iterator[TwinNode]:
    node = TwinNode(namespace)
    try:
        yield node
    finally:
        node.stop()
