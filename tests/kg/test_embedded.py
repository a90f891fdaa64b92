"""The embedded server, for real: shared by two processes, and durable through SIGKILL."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from instructo.errors import GraphUnavailableError, ValidationError
from instructo.kg import EmbeddedServer, GraphStore, TaskStatus, open_store
from instructo.kg.embedded import socket_path_for
from instructo.kg.falkordb_backend import FalkorDBBackend

from ..leftovers import runs

WRITER = Path(__file__).with_name("writer_process.py")
USER = Path(__file__).with_name("user_process.py")


def start_writer(
    data_dir: Path, graph: str, count: int, delay: float = 0.0, fsync: str = "everysec"
) -> subprocess.Popen[str]:
    writer = subprocess.Popen(
        [sys.executable, str(WRITER), str(data_dir), graph, str(count), str(delay), fsync],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert writer.stdout is not None
    line = writer.stdout.readline().strip()
    assert line == "ready", f"writer did not start: {line!r} {writer.stderr.read() if writer.stderr else ''}"
    return writer


def test_second_start_reuses_the_running_server(graph_server: EmbeddedServer):
    again = EmbeddedServer(graph_server.data_dir).start()
    assert not again.owned and again.pid() == graph_server.pid()
    again.stop()  # not ours: must leave it running
    assert FalkorDBBackend("probe", unix_socket=str(graph_server.socket_path)).location


def test_stale_socket_file_is_replaced(tmp_path: Path):
    socket_path_for(tmp_path).write_text("left over by a crash")
    server = EmbeddedServer(tmp_path).start()
    try:
        assert server.owned and server.pid() is not None
    finally:
        server.stop()
    assert not socket_path_for(tmp_path).exists()  # a clean shutdown removes its socket


def test_long_data_dir_gets_a_short_socket_path(tmp_path: Path):
    deep = tmp_path / ("x" * 120)
    assert len(str(socket_path_for(deep))) <= 100


def test_one_process_polls_while_another_writes(graph_server: EmbeddedServer):
    writer = start_writer(graph_server.data_dir, "two-process", 40, delay=0.005)
    store = GraphStore(FalkorDBBackend("two-process", unix_socket=str(graph_server.socket_path)))
    seen: list[int] = []
    cursor, deadline = 0, time.monotonic() + 30
    while len(seen) < 40 and time.monotonic() < deadline:
        for task in store.poll_tasks(cursor):
            seen.append(task.element_id)
            cursor = task.element_id
        time.sleep(0.002)
    output, errors = writer.communicate(timeout=30)
    acknowledged = [int(line) for line in output.split() if line.isdigit()]
    assert writer.returncode == 0, errors
    assert seen == sorted(seen) and len(set(seen)) == 40  # in order, none twice
    assert set(seen) >= set(acknowledged)
    assert all(t.status is TaskStatus.QUEUED for t in store.poll_tasks(0, limit=100))
    store._backend.drop_graph()
    store.close()


@pytest.mark.parametrize("fsync", ["everysec", "always"])
def test_acknowledged_writes_survive_sigkill_of_client_and_server(tmp_path: Path, fsync: str):
    writer = start_writer(tmp_path, "crash", 100_000, fsync=fsync)  # starts a server in tmp_path
    assert writer.stdout is not None
    acknowledged = [int(writer.stdout.readline()) for _ in range(200)]
    server_pid = EmbeddedServer(tmp_path).pid()
    assert server_pid is not None
    writer.send_signal(signal.SIGKILL)
    os.kill(server_pid, signal.SIGKILL)
    output, _ = writer.communicate()
    # anything the writer printed before it died was acknowledged too
    acknowledged += [int(line) for line in output.split() if line.isdigit()]
    _wait_until_gone(server_pid)

    server = EmbeddedServer(tmp_path).start()  # replays the append-only file
    try:
        assert server.owned
        store = GraphStore(FalkorDBBackend("crash", unix_socket=str(server.socket_path)))
        stored = {t.element_id for t in store.poll_tasks(0, limit=1_000_000)}
        assert set(acknowledged) <= stored
        store.close()
    finally:
        server.stop()


def _wait_until_gone(pid: int, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.01)
    raise AssertionError(f"process {pid} did not exit")


def test_open_store_starts_and_stops_its_own_server(tmp_path: Path):
    store = open_store(data_dir=tmp_path)
    assert store.location.startswith("falkordb+unix://") and store.count_tasks() == 0
    assert EmbeddedServer(tmp_path)._answers()
    store.close()
    assert not EmbeddedServer(tmp_path)._answers()


def test_unreachable_server_says_where_it_looked():
    with pytest.raises(GraphUnavailableError, match=r"no graph server answers at falkordb://127\.0\.0\.1:1/g"):
        open_store("falkordb://127.0.0.1:1/g")
    with pytest.raises(GraphUnavailableError, match="/nonexistent/dir/sock"):
        open_store("falkordb+unix:///nonexistent/dir/sock?graph=g")


def test_environment_variable_selects_the_graph(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("INSTRUCTO_GRAPH", "falkordb://127.0.0.1:1/from-env")
    with pytest.raises(GraphUnavailableError, match="from-env"):
        open_store()


@pytest.mark.parametrize("url", ["neo4j://localhost", "falkordb+unix://", "redis://x:1"])
def test_unknown_graph_urls_list_the_forms_allowed(url: str):
    with pytest.raises(ValidationError, match=r"falkordb://host:port/graph"):
        open_store(url)


def test_server_that_cannot_start_reports_its_log(tmp_path: Path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    with pytest.raises((GraphUnavailableError, OSError)):
        EmbeddedServer(blocker).start()


def test_stop_with_wait_returns_once_the_server_process_has_exited(tmp_path: Path):
    server = EmbeddedServer(tmp_path).start()
    process = server._process
    assert process is not None and process.poll() is None
    server.stop(wait=True)
    assert process.returncode is not None and not server.socket_path.exists()


class User:
    """A process that uses the embedded server of ``data_dir`` (tests/kg/user_process.py)."""

    def __init__(self, data_dir: Path) -> None:
        self.process = subprocess.Popen(
            [sys.executable, str(USER), str(data_dir)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.process.stdout is not None
        line = self.process.stdout.readline().split()
        assert line[:1] == ["ready"], f"{line} {self.process.stderr.read() if self.process.stderr else ''}"
        self.owned = line[1] == "owned"

    def stop(self) -> None:
        assert self.process.stdin is not None and self.process.stdout is not None
        self.process.stdin.write("stop\n")
        self.process.stdin.flush()
        assert self.process.stdout.readline().strip() == "stopped"
        self.process.wait(30)

    def kill(self) -> None:
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(30)

    def close(self) -> None:
        if self.process.poll() is None:
            self.kill()
        for stream in (self.process.stdin, self.process.stdout, self.process.stderr):
            if stream is not None:
                stream.close()


def _wait_until_exited(pid: int, timeout: float) -> float:
    """Seconds until ``pid`` exited (a zombie has: reaping it is its new parent's business)."""
    start = time.monotonic()
    while runs(pid):
        assert time.monotonic() - start < timeout, f"process {pid} still runs after {timeout} s"
        time.sleep(0.01)
    return time.monotonic() - start


def test_a_server_whose_last_user_is_sigkilled_exits_within_5_s_and_the_next_user_starts_it_again(tmp_path: Path):
    first = User(tmp_path)
    second = None
    try:
        assert first.owned
        server_pid = EmbeddedServer(tmp_path).pid()
        assert server_pid is not None and runs(server_pid)
        first.kill()  # no clean-up of any kind: the watchdog stops the server
        print(f"the server exited {_wait_until_exited(server_pid, 5.0):.2f} s after its last user's SIGKILL")
        assert not socket_path_for(tmp_path).exists()  # a clean shutdown: it removed its socket
        second = User(tmp_path)
        assert second.owned and EmbeddedServer(tmp_path).pid() != server_pid
        second.stop()
    finally:
        first.close()
        if second is not None:
            second.close()
        EmbeddedServer(tmp_path).start().stop()  # whatever happened, leave no server behind


def test_a_sigkilled_starter_leaves_the_server_to_the_users_still_holding_it(tmp_path: Path):
    starter = User(tmp_path)
    other = User(tmp_path)
    try:
        assert starter.owned and not other.owned
        server_pid = EmbeddedServer(tmp_path).pid()
        assert server_pid is not None
        starter.kill()
        time.sleep(1.0)  # the watchdog has woken by now, if it were to
        assert runs(server_pid) and EmbeddedServer(tmp_path).in_use()
        other.kill()
        _wait_until_exited(server_pid, 5.0)
    finally:
        starter.close()
        other.close()
        EmbeddedServer(tmp_path).start().stop()


def test_a_server_in_use_outlives_the_process_that_started_it(tmp_path: Path):
    starter = User(tmp_path)
    other = User(tmp_path)
    try:
        assert starter.owned and not other.owned
        server_pid = EmbeddedServer(tmp_path).pid()
        assert server_pid is not None
        starter.stop()  # another process still uses it: it keeps running
        store = GraphStore(FalkorDBBackend("still-there", unix_socket=str(socket_path_for(tmp_path))))
        assert store.count_tasks() == 0
        store.close()
        assert runs(server_pid)
        other.stop()
        _wait_until_gone(server_pid)
    finally:
        starter.close()
        other.close()
        EmbeddedServer(tmp_path).start().stop()
