"""One Session suite for both backends: each test runs on a local session and on one connected to a
real service (HTTP, graph) around a local session. The kinematic fake robot keeps them fast; the
same commands on the Drake twin: test_on_twin.py."""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

import instructo
from instructo import Session
from instructo.api.local import LocalBackend
from instructo.kg import EmbeddedServer

from ..fakes import FakeRobot
from ..server.running import ThreadService

OBJECTS = {"red": (0.55, 0.2, 0.025), "blue": (0.55, -0.2, 0.025), "yellow": (0.38, 0.2, 0.05)}
_WORLDS: dict[int, LocalBackend] = {}


@pytest.fixture(params=["local", "remote"])
def session(request: pytest.FixtureRequest, tmp_path: Path, graph_server: EmbeddedServer) -> Iterator[Session]:
    """A session on a fake robot: here, or through ``instructo.connect`` to a service serving it.

    Its graph is a fresh one in the test run's graph server."""
    graph = f"falkordb+unix://{graph_server.socket_path}?graph=api-{uuid.uuid4().hex[:12]}"
    with Session(data_dir=tmp_path / "data", graph=graph, robot=FakeRobot(OBJECTS, ticks=1)) as local:
        if request.param == "local":
            _WORLDS[id(local)] = local.local
            yield local
            return
        with (
            ThreadService(local) as service,
            instructo.connect(service.url, service.token, cache_dir=tmp_path / "frame-cache") as remote,
        ):
            _WORLDS[id(remote)] = local.local
            yield remote


@pytest.fixture
def world(session: Session) -> LocalBackend:
    """The graph and robot behind ``session``, wherever the session runs."""
    return _WORLDS[id(session)]
