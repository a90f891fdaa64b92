"""Session-wide real servers: one embedded FalkorDB for the whole test run."""

from __future__ import annotations

import uuid
from collections.abc import Iterator

import pytest

from instructo.kg import EmbeddedServer, GraphStore
from instructo.kg.falkordb_backend import FalkorDBBackend


@pytest.fixture(scope="session")
def graph_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[EmbeddedServer]:
    server = EmbeddedServer(tmp_path_factory.mktemp("graph")).start()
    yield server
    server.stop()


@pytest.fixture
def store(graph_server: EmbeddedServer) -> Iterator[GraphStore]:
    """A store on a graph of its own, in the session's server."""
    backend = FalkorDBBackend(f"test-{uuid.uuid4().hex[:12]}", unix_socket=str(graph_server.socket_path))
    graph_store = GraphStore(backend)
    yield graph_store
    backend.drop_graph()
    graph_store.close()


@pytest.fixture(scope="session")
def session_twin():
    """One real Drake twin per test run, with a snapshot of its start."""
    from instructo.robot.twin import DrakeTwin, TwinConfig

    twin = DrakeTwin(TwinConfig())
    try:
        yield twin, twin.snapshot()
    finally:
        twin.close()


@pytest.fixture
def twin(session_twin):
    """The session's twin, back at the start: arm at home, bricks where the scene puts them."""
    twin, start = session_twin
    twin.stop()
    twin.restore(start)
    return twin
