"""``instructo serve`` on the Drake twin, as a process of its own: many clients at once, the OpenAPI
document, and a SIGKILL in the middle of a task."""

from __future__ import annotations

import importlib.util
import stat
import time
from pathlib import Path

import httpx
import pytest

import instructo
from instructo.kg.embedded import EmbeddedServer, socket_path_for
from instructo.server.auth import TOKEN_FILE

from ..leftovers import runs
from .conftest import need_twin, twin_env
from .running import ProcessService, serve_command, stop_graph_server

BENCH = Path(__file__).resolve().parents[2] / "bench" / "service.py"


def load_bench():
    spec = importlib.util.spec_from_file_location("bench_service", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def wait_for(client: httpx.Client, seq: int, statuses: tuple[str, ...], timeout: float = 60) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        task = client.get(f"/api/tasks/{seq}").json()
        if task["status"] in statuses:
            return task
        time.sleep(0.02)
    raise AssertionError(f"task #{seq} did not become {statuses} in {timeout} s: {task}")


def test_twenty_clients_lose_nothing_duplicate_nothing_and_keep_their_order(twin_service: ProcessService):
    figures = load_bench().run_clients(twin_service.url, twin_service.token, clients=20, each=10)
    assert figures["errors"] == []
    assert figures["acknowledged"] == 200 and figures["in_graph"] == 200
    assert figures["lost"] == 0 and figures["duplicated"] == 0 and figures["unexpected"] == 0
    assert figures["order_kept_per_client"] is True
    assert figures["statuses"] == {"succeeded": 200}
    assert figures["history_latency_ms"]["n"] >= 10  # its p95 is a figure of bench/service.py, not a test


def test_the_served_openapi_document_and_a_task_context_on_the_twin(twin_api: httpx.Client):
    document = twin_api.get("/openapi.json").json()
    assert "/api/commands/pickup_brick" in document["paths"] and "/api/execute" in document["paths"]
    info = twin_api.get("/api/info").json()
    assert info["robot"] == "DrakeTwin" and info["agent"] == "panda"
    done = twin_api.post(
        "/api/commands/move_by_object", params={"wait": 60}, json={"obj": "red", "translation": [0, 0, 10]}
    )
    task = done.json()
    assert task["status"] == "succeeded", task
    context = twin_api.get(f"/api/tasks/{task['seq']}/context").json()
    assert context["agent_latest"]["entity"] == "panda" and context["objects"][0]["name"] == "red"
    assert context["objects"][0]["latest"]["translation"][2] > 0  # the brick's latest observed pose
    frame = twin_api.get(task["frame_url"])
    assert frame.status_code == 200 and frame.content.startswith(b"\x89PNG") and len(frame.content) > 10_000
    tree = twin_api.get("/api/tree").json()
    assert tree["nodes"]["name"] == "Task controller" and tree["alive"]


def test_a_killed_service_keeps_every_acknowledged_task_and_fails_the_interrupted_one(tmp_path: Path):
    need_twin()
    service = ProcessService(serve_command(tmp_path), tmp_path, env=twin_env())
    try:
        service.start()
        token_file = tmp_path / TOKEN_FILE
        assert stat.S_IMODE(token_file.stat().st_mode) == 0o600 and token_file.read_text().strip() == service.token
        assert any("token:   new, kept in" in line for line in service.output)
        with service.client() as client:
            running = client.post("/api/commands/pickup_brick", json={"obj": "green"}).json()
            queued = [client.post("/api/commands/move_hand", json={"translation": [0, 0, d]}).json() for d in (1, 2)]
            wait_for(client, running["seq"], ("running",))
        graph_server = EmbeddedServer(tmp_path)
        server_pid = graph_server.pid()
        assert server_pid is not None and graph_server._answers()  # the service's own
        service.kill()  # SIGKILL in the middle of the pick-up: no clean-up of any kind
        deadline = time.monotonic() + 5  # its watchdog stops the graph server it leaves behind
        while runs(server_pid) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert not runs(server_pid), "the embedded graph server outlived the killed service by 5 s"

        service.start()  # the same data folder: the same graph (from its append-only file), the same token
        with service.client() as client:
            interrupted = client.get(f"/api/tasks/{running['seq']}").json()
            assert interrupted["status"] == "failed"
            assert interrupted["reason"] == "interrupted: the controller stopped while this task was running"
            for task in queued:  # acknowledged before the kill, run after the restart
                assert wait_for(client, task["seq"], ("succeeded", "failed", "stopped"))["status"] == "succeeded"
            history = [t["seq"] for t in client.get("/api/tasks", params={"n": 10}).json()]
            assert history == [running["seq"], *(t["seq"] for t in queued)]
        with instructo.connect(service.url, service.token, cache_dir=tmp_path / "frames") as robot:
            assert robot.move_hand(translation=[0, 0, 1]).ok  # and it goes on serving
        server_pid = graph_server.pid()
        assert server_pid is not None and graph_server._answers()  # the one the restarted service started
        service.stop()  # a clean shutdown: the last user stops it
        assert not graph_server._answers() and not socket_path_for(tmp_path).exists()
        deadline = time.monotonic() + 10
        while Path(f"/proc/{server_pid}").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not Path(f"/proc/{server_pid}").exists(), "the embedded graph server outlived the service"
    finally:
        service.stop()
        stop_graph_server(tmp_path)


@pytest.mark.parametrize("host", ["127.0.0.1"])
def test_the_service_binds_loopback_by_default(twin_service: ProcessService, host: str):
    assert twin_service.url.startswith(f"http://{host}:")


def test_stop_answers_fast_while_a_hundred_clients_replay_the_history(twin_service: ProcessService):
    figures = load_bench().stop_while_replaying(twin_service.url, twin_service.token, clients=100, history=950)
    assert figures["replay_errors"] == []
    assert figures["replayed_per_client_min"] >= 950  # every client got the whole history
    assert figures["stop_ms"]["n"] >= 3
    # Generous, for a busy shared machine: the benchmark's target is p99 < 100 ms (the figure it prints).
    assert figures["stop_ms"]["p95"] < 1000 and figures["stop_ms"]["max"] < 3000, figures


def test_info_shows_no_file_system_paths(twin_service: ProcessService, twin_api: httpx.Client):
    info = twin_api.get("/api/info")
    assert info.status_code == 200
    assert str(twin_service.data_dir) not in info.text and "/tmp" not in info.text and ".sock" not in info.text
    assert info.json()["graph"] == "falkordb+unix (a socket on the robot's machine), graph instructo"
