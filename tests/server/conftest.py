"""The services the server tests share: started once per test session."""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from instructo.api.session import Session

from ..fakes import FakeRobot
from .running import TOKEN, ProcessService, ThreadService, serve_command, stop_graph_server

OBJECTS = {"red": (0.55, 0.2, 0.025), "blue": (0.55, -0.2, 0.025), "yellow": (0.38, 0.2, 0.05)}


@pytest.fixture(scope="session")
def fake_session(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Session]:
    """A session on the kinematic fake robot: for the fast tests of one piece of the service."""
    with Session(data_dir=tmp_path_factory.mktemp("fake"), robot=FakeRobot(OBJECTS, ticks=2), echo=False) as session:
        yield session


@pytest.fixture(scope="session")
def fake_service(fake_session: Session) -> Iterator[ThreadService]:
    with ThreadService(fake_session) as service:
        yield service


@pytest.fixture
def api(fake_service: ThreadService):
    with fake_service.client() as client:
        yield client


@pytest.fixture
def fake_robot(fake_session: Session) -> FakeRobot:
    robot = fake_session.local.robot
    assert isinstance(robot, FakeRobot)
    robot.ticks = 2
    return robot


def twin_available() -> bool:
    """Whether the twin's code is on this branch (looked up, not imported: a twin that is there but
    fails to import must fail these tests, not skip them)."""
    return importlib.util.find_spec("instructo.robot.twin.twin") is not None


def need_twin() -> None:
    if not twin_available():
        pytest.skip("needs the Drake twin (src/instructo/robot/twin), not merged on this branch yet")


def twin_env() -> dict[str, str]:
    """The converted Panda model is shared with the twin's own tests (default cache), not redone per data folder."""
    return {"INSTRUCTO_CACHE": os.environ.get("INSTRUCTO_CACHE") or str(Path.home() / ".cache" / "instructo")}


@pytest.fixture(scope="session")
def twin_service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ProcessService]:
    """``instructo serve`` on the Drake twin, in a process of its own, for the whole test session."""
    need_twin()
    data = tmp_path_factory.mktemp("service")
    service = ProcessService(serve_command(data, "--token", TOKEN), data, env=twin_env()).start()
    try:
        yield service
    finally:
        service.stop()
        stop_graph_server(data)


@pytest.fixture
def twin_api(twin_service: ProcessService) -> Iterator[httpx.Client]:
    with twin_service.client() as client:
        yield client
