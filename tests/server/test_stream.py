"""The WebSocket stream, fed by polling the graph: every client sees every task; a client that
disconnects resumes where it left off and loses nothing."""

from __future__ import annotations

import json
import time
from typing import Any

import httpx
import websockets.sync.client

from instructo.kg.records import TaskRequest

from .running import ThreadService


def connect(service: ThreadService, since: float | None = None) -> Any:
    url = service.url.replace("http", "ws") + "/api/stream"
    if since is not None:
        url += f"?since={since}"
    return websockets.sync.client.connect(url, additional_headers={"Authorization": f"Bearer {service.token}"})


def events_until(ws: Any, done, timeout: float = 10.0) -> list[dict]:
    events, deadline = [], time.monotonic() + timeout
    while time.monotonic() < deadline:
        event = json.loads(ws.recv(timeout=max(0.01, deadline - time.monotonic())))
        events.append(event)
        if done(events):
            return events
    raise AssertionError(f"the stream did not deliver in {timeout} s: {events}")


def tasks_in(events: list[dict]) -> list[dict]:
    """The tasks of live ``task`` messages and of the replay's ``tasks`` pages, in order."""
    return [
        t for e in events for t in ([e["task"]] if e["type"] == "task" else e["tasks"] if e["type"] == "tasks" else [])
    ]


def statuses(events: list[dict], seq: int) -> list[str]:
    return [t["status"] for t in tasks_in(events) if t["seq"] == seq]


def test_every_client_sees_every_status_change_in_order(fake_service: ThreadService, api: httpx.Client):
    with connect(fake_service) as first, connect(fake_service) as second:
        assert json.loads(first.recv(timeout=5))["type"] == "hello"
        assert json.loads(second.recv(timeout=5))["type"] == "hello"
        task = api.post("/api/commands/move_hand", json={"translation": [0, 0, 2]}).json()
        for ws in (first, second):
            events = events_until(ws, lambda ev: "succeeded" in statuses(ev, task["seq"]))
            seen = statuses(events, task["seq"])
            assert seen[-1] == "succeeded" and seen == sorted(seen, key=["queued", "running", "succeeded"].index)
            done = [e for e in events if e["type"] == "task" and e["task"]["status"] == "succeeded"][-1]["task"]
            assert done["frame_url"] == f"/api/tasks/{task['seq']}/frame"


def test_tasks_written_by_another_process_reach_the_stream_through_the_graph(fake_service: ThreadService):
    session = fake_service.session
    with connect(fake_service) as ws:
        ws.recv(timeout=5)
        record = session.local.store.insert_task(  # as any other graph client would: the graph is the only way in
            TaskRequest(
                "move_hand",
                "move_hand(translation=[0, 0, 1])",
                session.agent,
                {"orientation": [0, 0, 0], "translation": [0, 0, 0.01]},
                source="elsewhere",
            )
        )
        events = events_until(ws, lambda ev: "succeeded" in statuses(ev, record.seq))
        sources = {e["task"]["source"] for e in events if e["type"] == "task" and e["task"]["seq"] == record.seq}
        assert sources == {"elsewhere"}


def test_a_client_that_reconnects_with_its_cursor_gets_what_it_missed(fake_service: ThreadService, api: httpx.Client):
    with connect(fake_service) as ws:
        cursor = json.loads(ws.recv(timeout=5))["cursor"]
    missed = api.post("/api/commands/move_hand", params={"wait": 10}, json={"translation": [0, 0, 1]}).json()
    with connect(fake_service, since=cursor) as ws:
        events = events_until(ws, lambda ev: "succeeded" in statuses(ev, missed["seq"]))
        assert events[0]["type"] == "hello"
        assert statuses(events, missed["seq"]) == ["succeeded"]  # its state now, once


def test_observations_are_streamed_when_they_change(fake_service: ThreadService):
    from instructo.kg.records import ObservationRecord

    store = fake_service.session.local.store
    with connect(fake_service) as ws:
        ws.recv(timeout=5)
        store.observations.write(
            [ObservationRecord("red", time.time(), 1.0, (0.5, 0.1, 0.025), (0, 0, 0, 1), held=False)]
        )
        events = events_until(ws, lambda ev: any(e["type"] == "observation" for e in ev))
        observation = next(e["observation"] for e in events if e["type"] == "observation")
        assert observation["entity"] == "red" and observation["translation"] == [0.5, 0.1, 0.025]


def test_a_cursor_that_is_not_a_number_is_refused_with_the_reason(fake_service: ThreadService):
    from websockets.exceptions import InvalidStatus

    for bad in ["abc", "nan", "inf", ""]:
        url = fake_service.url.replace("http", "ws") + f"/api/stream?since={bad}"
        try:
            websockets.sync.client.connect(url, additional_headers={"Authorization": f"Bearer {fake_service.token}"})
        except InvalidStatus as refused:
            assert refused.response.status_code == 400
            assert "since must be a stream cursor: a number of epoch seconds" in refused.response.body.decode()
        else:
            raise AssertionError(f"since={bad!r} was accepted")


def test_many_clients_replaying_a_long_history_get_it_all_once_in_pages_read_once(
    fake_service: ThreadService, api: httpx.Client
):
    from concurrent.futures import ThreadPoolExecutor

    while api.get("/api/tasks", params={"n": 1}).json()[-1]["seq"] < 450:  # more than two pages
        api.post("/api/execute", json={"text": "; ".join(["show_last_n_tasks(1)"] * 50)}).raise_for_status()
    total = fake_service.session.local.store.count_tasks()
    replayer = fake_service.app.state.service.replayer
    reads = replayer.reads

    def replay(_: int) -> list[dict]:
        with connect(fake_service, since=0) as ws:
            return events_until(ws, lambda ev: ev[-1]["type"] == "replayed", timeout=60)

    with ThreadPoolExecutor(12) as pool:
        replays = list(pool.map(replay, range(12)))
    for events in replays:
        pages = [e for e in events if e["type"] == "tasks"]
        assert len(pages) >= 3 and all(len(p["tasks"]) <= 200 for p in pages)
        seqs = [t["seq"] for p in pages for t in p["tasks"]]
        assert len(seqs) == len(set(seqs)) >= total  # every task, none twice
        updated = [t["updated"] for p in pages for t in p["tasks"]]
        assert updated == sorted(updated)  # oldest first
        assert events[-1]["complete"] is True and events[-1]["tasks"] == len(seqs)
    assert replayer.reads - reads < 12 * 3  # clients asking at once share the reads


def nodes_of(events: list[dict], task: int) -> list[dict]:
    return [n for e in events if e["type"] == "nodes" and e["task"] == task for n in e["events"]]


def test_the_trees_status_changes_stream_live_and_a_new_client_gets_the_task_so_far(
    fake_service: ThreadService, api: httpx.Client
):
    """Each change the controller records reaches the stream as it is made ("nodes"), the same as the
    graph's recording of the task afterwards; a client that connects later first gets them at once."""
    with connect(fake_service) as ws:
        assert json.loads(ws.recv(timeout=5))["type"] in ("hello", "nodes")
        task = api.post("/api/commands/move_hand", json={"translation": [0, 0, 2]}).json()
        element = task["element_id"]
        events = events_until(ws, lambda ev: any(n["status"] == "ended" for n in nodes_of(ev, element)), 30)
        heard = nodes_of(events, element)
    done = api.get(f"/api/tasks/{task['seq']}", params={"wait": 10}).json()
    assert done["status"] == "succeeded"
    recorded = api.get(f"/api/tasks/{task['seq']}/recording").json()
    assert [n["index"] for n in heard] == list(range(len(heard)))  # every change once, in order
    assert heard == recorded  # what the page saw live is what a replay reads from the graph
    with connect(fake_service) as later:
        assert json.loads(later.recv(timeout=5))["type"] == "hello"
        snapshot = json.loads(later.recv(timeout=5))
    assert snapshot["type"] == "nodes" and snapshot["snapshot"] and snapshot["task"] == element
    assert snapshot["events"] == recorded


def test_a_tasks_replay_has_its_recording_observations_and_frames(fake_service: ThreadService, api: httpx.Client):
    first = api.post("/api/commands/move_hand", json={"translation": [0, 0, 2]}, params={"wait": 10}).json()
    second = api.post("/api/commands/move_hand", json={"translation": [0, 0, -2]}, params={"wait": 10}).json()
    replay = api.get(f"/api/tasks/{second['seq']}/replay").json()
    assert replay["events"] == api.get(f"/api/tasks/{second['seq']}/recording").json()
    assert replay["start"] <= replay["events"][0]["time"] <= replay["events"][-1]["time"] <= replay["end"]
    assert [(f["label"], f["seq"]) for f in replay["frames"]] == [("before", first["seq"]), ("after", second["seq"])]
    objects = {o for o in api.get("/api/state").json()["objects"]}
    assert set(replay["observations"]) == {replay["agent"], *objects}  # each with its poses then (the
    # fake robot here writes none; tests/server/test_page.py's replay on the twin shows the tip's path)
    for observations in replay["observations"].values():
        assert all(o["timestamp"] <= replay["end"] for o in observations)
