"""Session-wide real servers: one embedded FalkorDB for the whole test run; nothing left running after it.

At the end of the run, every process the run started (found by the mark in its environment, see
``tests/leftovers.py``) must have exited: one still running fails the run, is named, and is killed.
"""

from __future__ import annotations

import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from instructo.kg import EmbeddedServer, GraphStore
from instructo.kg.falkordb_backend import FalkorDBBackend

from . import leftovers

#: Seconds a process the run stopped may take to exit after the last test (a FalkorDB server
#: fsyncs its append-only file and exits within about a second of SIGTERM).
LEFTOVER_GRACE_S = 10.0
_RUN = pytest.StashKey[str]()
_FOLDER = pytest.StashKey[Path]()


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_RUN] = leftovers.mark_this_run()


@pytest.fixture(scope="session", autouse=True)
def _run_folder(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> None:
    """The run's temporary folder: a process still working in it at the end is the run's."""
    request.config.stash[_FOLDER] = tmp_path_factory.getbasetemp()


@pytest.fixture(scope="session", autouse=True)
def _planner_translator() -> Iterator[None]:
    """The planner's translator process lives as long as the process that planned (atexit stops it, after
    the check below): stop it with the session, as a user's program would at its exit."""
    yield
    if "instructo.plan.fast_downward" in sys.modules:
        sys.modules["instructo.plan.fast_downward"].stop_translator()


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Fail the run if a process it started is still running once every fixture is torn down."""
    run = session.config.stash.get(_RUN, None)
    if run is None:
        return
    alive = leftovers.wait_for_leftovers(run, session.config.stash.get(_FOLDER, None), LEFTOVER_GRACE_S)
    if not alive:
        return
    leftovers.kill(alive)
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    lines = [f"{len(alive)} process(es) the test run started were still running at its end (now killed):"]
    lines += [f"  {p}" for p in alive]
    if reporter is not None:
        reporter.write_line("")
        reporter.write_sep("=", "processes left behind", red=True)
        for line in lines:
            reporter.write_line(line)
    else:
        print("\n".join(lines))
    session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(scope="session")
def graph_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[EmbeddedServer]:
    server = EmbeddedServer(tmp_path_factory.mktemp("graph")).start()
    yield server
    server.stop(wait=True)  # gone before the run's end check, not just no longer serving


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
