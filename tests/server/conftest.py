"""The services the server tests share: started once per test session."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from instructo.api.session import Session

from ..fakes import FakeRobot
from .running import ThreadService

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
    robot = fake_session.robot
    assert isinstance(robot, FakeRobot)
    robot.ticks = 2
    return robot


def data_dir_of(service: ThreadService) -> Path:
    return service.session.data_dir
