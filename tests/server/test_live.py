"""The live view: the camera streamed while the robot moves, one render shared by every viewer,
within a bandwidth budget (the page showing it in Chromium: test_page.py)."""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import httpx
import websockets.sync.client

from ..fakes import FakeRobot
from .running import ProcessService, ThreadService

MOVES = "; ".join(["move_hand(translation=[0, 0, 10])", "move_hand(translation=[0, 0, -10])"] * 2)


def watch(url: str, token: str, stop: threading.Event, frames: list[tuple[float, dict[str, Any], bytes]]) -> None:
    """Read the live view until ``stop`` is set: (arrival time, header, image) per frame."""
    ws_url = url.replace("http", "ws") + "/api/live"
    with websockets.sync.client.connect(ws_url, additional_headers={"Authorization": f"Bearer {token}"}) as ws:
        while not stop.is_set():
            try:
                header = json.loads(ws.recv(timeout=0.5))
            except TimeoutError:
                continue
            image = ws.recv(timeout=5)
            assert header["type"] == "frame" and isinstance(image, bytes) and len(image) == header["bytes"]
            frames.append((time.monotonic(), header, image))


def watchers(service: Any, count: int) -> tuple[threading.Event, list[threading.Thread], list[list[Any]]]:
    stop = threading.Event()
    seen: list[list[Any]] = [[] for _ in range(count)]
    threads = [
        threading.Thread(target=watch, args=(service.url, service.token, stop, seen[i]), daemon=True)
        for i in range(count)
    ]
    for thread in threads:
        thread.start()
    return stop, threads, seen


def test_the_camera_streams_while_the_twin_moves_one_render_for_all_viewers(
    twin_service: ProcessService, twin_api: httpx.Client
):
    stop, threads, seen = watchers(twin_service, 3)
    try:
        time.sleep(1.0)  # connected: each has the picture of the scene at rest
        answer = twin_api.post("/api/execute", json={"text": MOVES}, params={"wait": 120}, timeout=150)
        results = answer.json()["results"]
        time.sleep(2.0)  # the picture at rest, after the last move
    finally:
        stop.set()
        for thread in threads:
            thread.join(30)
    assert all(r["task"]["status"] == "succeeded" for r in results), results
    started = min(r["task"]["started"] for r in results)
    finished = max(r["task"]["finished"] for r in results)
    for frames in seen:
        assert frames and not frames[0][1]["moving"]  # the scene at once, before anything moves
        moving = [(t, h, image) for t, h, image in frames if h["moving"]]
        assert len(moving) >= 4
        span = moving[-1][0] - moving[0][0]
        assert (len(moving) - 1) / span >= 2.0, f"{len(moving)} frames in {span:.1f} s"  # >= 2 Hz while moving
        assert finished - started >= span * 0.5
        assert len({image for _, _, image in moving}) >= 3  # the picture changes: the arm moves
        assert all(image.startswith(b"\xff\xd8") for _, _, image in frames)  # JPEG
        assert not frames[-1][1]["moving"]  # and one more once it is at rest
        assert frames[-1][1]["robot_time"] > moving[0][1]["robot_time"]
    by_seq = [{h["seq"]: image for _, h, image in frames} for frames in seen]
    shared = set(by_seq[0]) & set(by_seq[1]) & set(by_seq[2])
    assert len(shared) >= 4 and all(by_seq[0][s] == by_seq[1][s] == by_seq[2][s] for s in shared)  # one render


def test_many_viewers_stay_within_the_bandwidth_budget(fake_service: ThreadService, fake_robot: FakeRobot):
    live = fake_service.app.state.service.live
    budget, live.budget = live.budget, 4_000  # bytes per second, all viewers together
    fake_robot.ticks = 10**9  # a move that runs until stopped
    renders, began = live.renders, time.monotonic()
    try:
        with fake_service.client() as api:
            task = api.post("/api/commands/move_hand", json={"translation": [0, 0, 5]}).json()
            stop, threads, seen = watchers(fake_service, 10)
            time.sleep(4.0)
            stop.set()
            for thread in threads:
                thread.join(30)
            rendered, elapsed = live.renders - renders, time.monotonic() - began
            api.post("/api/commands/stop", params={"wait": 10})
            api.get(f"/api/tasks/{task['seq']}", params={"wait": 10})
    finally:
        live.budget = budget
        fake_robot.ticks = 2
    sent = sum(len(image) for frames in seen for _, _, image in frames)
    size = max(len(image) for frames in seen for _, _, image in frames)
    assert all(frames for frames in seen)
    assert sent <= 4_000 * elapsed * 1.25 + 10 * size  # within the budget (plus each viewer's first frame)
    assert rendered <= elapsed * live.rate + 2  # renders do not multiply with viewers
